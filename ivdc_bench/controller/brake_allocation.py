"""Differential braking: which wheel gets the DYC's yaw moment and how much torque.

Thesis section 4.4.2, eqs. 4.30-4.33 and the MATLAB function ``dfbrk`` of Appendix C: with
oversteer (``|r| > |r_desired|``, Appendix C's ``u1 > 0``) a front wheel is braked, with
understeer a rear wheel; the torque makes the requested yaw moment through the wheel's lever
arm, ``T = R_w M / arm`` (front) and ``T = 2 R_w M / d`` (rear, eqs. 4.30-4.31). Wheel order
LF, RF, LR, RR as :mod:`ivdc_bench.vehicle`. Two errata, each with the thesis's form selectable:

* **Which side** (:data:`SELECT_MOMENT_SIGN`, the default): braking a left wheel turns the car
  counter-clockwise, a right wheel clockwise, so the side follows the sign of the requested
  moment. Appendix C (:data:`SELECT_APPENDIX_C`) takes the side from the sign of the steer
  alone (oversteer: the outer front wheel; understeer: the inner rear), and at the SwD
  reversal, where steer and yaw disagree, it brakes the side that adds to the yaw.
* **Front lever arm** (:data:`LEVER_CORRECTED`, the default): a braking force on the left front
  wheel acts on the arm ``d/2 cos(delta) - l_f sin(delta)``, on the right front wheel
  ``d/2 cos(delta) + l_f sin(delta)`` (signed delta, left turn positive). Eqs. 4.32-4.33
  (:data:`LEVER_THESIS`) use the left wheel's arm for both: right for the outer wheel of a
  right turn, wrong for that of a left turn, where it falls to zero near 30 deg of steer and
  sends the torque to its cap (so the thesis's two SwD series differ).
"""

import math

from .._jit import kernel

SELECT_MOMENT_SIGN, SELECT_APPENDIX_C = 0, 1
WHEEL_SELECTIONS = {"moment_sign": SELECT_MOMENT_SIGN, "appendix_c": SELECT_APPENDIX_C}
LEVER_CORRECTED, LEVER_THESIS = 0, 1
FRONT_LEVERS = {"corrected": LEVER_CORRECTED, "thesis": LEVER_THESIS}


@kernel
def front_lever_arm(road_wheel_angle_rad, left, half_track_m, lf_m, lever):
    """Yaw-moment arm of a braking force on a steered front wheel [m] (eqs. 4.32-4.33 and their
    erratum): ``d/2 cos(delta) -+ l_f sin(delta)`` for the left / right wheel, or the thesis's
    ``d/2 cos(delta) - l_f sin(delta)`` for both (``lever`` = :data:`LEVER_THESIS`)."""
    along = lf_m * math.sin(road_wheel_angle_rad)
    across = half_track_m * math.cos(road_wheel_angle_rad)
    return across - along if (left or lever == LEVER_THESIS) else across + along


@kernel
def brake_torques(oversteer_measure, yaw_moment_nm, road_wheel_angle_rad, half_track_m, lf_m,
                  wheel_radius_m, max_torque_nm, selection, lever):
    """Brake torque command of each wheel [N m]: ``(lf, rf, lr, rr)``, each at most ``max_torque_nm``.

    Parameters
    ----------
    oversteer_measure : ``|r| - |r_desired|`` [rad/s] (> 0 oversteer, < 0 understeer)
    yaw_moment_nm : corrective yaw moment M_DYC* [N m] (positive counter-clockwise)
    road_wheel_angle_rad : mean front road-wheel angle delta_w [rad] (left turn positive)
    half_track_m, lf_m, wheel_radius_m : the controller model's d/2, l_f and R_w [m]
    selection, lever : :data:`WHEEL_SELECTIONS` and :data:`FRONT_LEVERS` codes
    """
    front = oversteer_measure > 0.0
    if oversteer_measure == 0.0 or yaw_moment_nm == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    if selection == SELECT_APPENDIX_C:   # outer front wheel (oversteer), inner rear (understeer)
        if road_wheel_angle_rad == 0.0:
            return 0.0, 0.0, 0.0, 0.0
        left = (road_wheel_angle_rad < 0.0) if front else (road_wheel_angle_rad > 0.0)
    else:
        left = yaw_moment_nm > 0.0
    if front:
        arm = front_lever_arm(road_wheel_angle_rad, left, half_track_m, lf_m, lever)
        torque = min(abs(wheel_radius_m / arm * yaw_moment_nm), max_torque_nm)     # eqs. 4.32-4.33
        return (torque, 0.0, 0.0, 0.0) if left else (0.0, torque, 0.0, 0.0)
    torque = min(abs(wheel_radius_m / half_track_m * yaw_moment_nm), max_torque_nm)  # eqs. 4.30-4.31
    return (0.0, 0.0, torque, 0.0) if left else (0.0, 0.0, 0.0, torque)
