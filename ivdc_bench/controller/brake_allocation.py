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

import numpy as np


def brake_torques(oversteer_measure, steer_direction, yaw_moment_nm, road_wheel_angle_rad,
                  track_m, lf_m, wheel_radius_m):
    """Brake torque command of each wheel [N*m], shaped (n, 4).

    Parameters
    ----------
    oversteer_measure : (n,) ``|r| - |r_desired|`` [rad/s] (> 0 oversteer, < 0 understeer)
    steer_direction : (n,) mean front road-wheel angle or its sign (> 0 left turn)
    yaw_moment_nm : (n,) corrective yaw moment M_DYC* [N*m]
    road_wheel_angle_rad : (n,) mean front road-wheel angle delta_w [rad] (eqs. 4.32-4.33)
    """
    # Eqs. 4.32-4.33: front-wheel lever arm of a braking force on a steered wheel.
    lever_front = 0.5 * track_m * np.cos(road_wheel_angle_rad) - lf_m * np.sin(road_wheel_angle_rad)
    t_over = np.abs(wheel_radius_m / lever_front * yaw_moment_nm)
    t_under = np.abs(2.0 * wheel_radius_m / track_m * yaw_moment_nm)  # eqs. 4.30-4.31
    over = oversteer_measure > 0
    under = oversteer_measure < 0
    left = steer_direction > 0
    right = steer_direction < 0
    out = np.zeros(np.shape(yaw_moment_nm) + (4,))
    out[:, 0] = np.where(over & right, t_over, 0.0)   # LF: oversteer, right turn (eq. 4.33)
    out[:, 1] = np.where(over & left, t_over, 0.0)    # RF: oversteer, left turn (eq. 4.32)
    out[:, 2] = np.where(under & left, t_under, 0.0)  # LR: understeer, left turn (eq. 4.30)
    out[:, 3] = np.where(under & right, t_under, 0.0)  # RR: understeer, right turn (eq. 4.31)
    return out
