"""Differential braking: which wheel gets the DYC's yaw moment and how much torque.

Thesis section 4.4.2, eqs. 4.30-4.33 and the MATLAB function ``dfbrk`` of Appendix C:

=================  ==================  ===========================================
condition          turning left (+)    turning right (-)
=================  ==================  ===========================================
oversteer |r|>|r*|  right front (RF)    left front (LF)   T = R_w M / (d/2 cos d - l_f sin d)
understeer          left rear (LR)      right rear (RR)   T = 2 R_w M / d
=================  ==================  ===========================================

Oversteer means ``|r| > |r_desired|`` (Appendix C's ``u1 > 0``); the direction is the sign of
the mean front road-wheel angle (``u2``). Torque magnitudes are ``|.|`` as in ``dfbrk``.
Wheel order LF, RF, LR, RR as :mod:`ivdc_bench.vehicle`.
"""

import math

from .._jit import kernel


@kernel
def brake_torques(oversteer_measure, yaw_moment_nm, road_wheel_angle_rad, half_track_m, lf_m,
                  wheel_radius_m, max_torque_nm):
    """Brake torque command of each wheel [N m]: ``(lf, rf, lr, rr)``, each at most ``max_torque_nm``.

    Parameters
    ----------
    oversteer_measure : ``|r| - |r_desired|`` [rad/s] (> 0 oversteer, < 0 understeer)
    yaw_moment_nm : corrective yaw moment M_DYC* [N m]
    road_wheel_angle_rad : mean front road-wheel angle delta_w [rad]; its sign is the turn
        direction (Appendix C) and it sets the front lever arm (eqs. 4.32-4.33)
    half_track_m, lf_m, wheel_radius_m : the controller model's d/2, l_f and R_w [m]
    """
    lever_front = half_track_m * math.cos(road_wheel_angle_rad) - lf_m * math.sin(road_wheel_angle_rad)
    t_over = min(abs(wheel_radius_m / lever_front * yaw_moment_nm), max_torque_nm)   # eqs. 4.32-4.33
    t_under = min(abs(wheel_radius_m / half_track_m * yaw_moment_nm), max_torque_nm)  # eqs. 4.30-4.31
    left = road_wheel_angle_rad > 0.0
    right = road_wheel_angle_rad < 0.0
    if oversteer_measure > 0.0:
        return (t_over if right else 0.0), (t_over if left else 0.0), 0.0, 0.0     # LF (4.33), RF (4.32)
    if oversteer_measure < 0.0:
        return 0.0, 0.0, (t_under if left else 0.0), (t_under if right else 0.0)   # LR (4.30), RR (4.31)
    return 0.0, 0.0, 0.0, 0.0
