"""Differential braking: which wheel gets the DYC's yaw moment and how much torque.

Thesis section 4.4.2, eqs. 4.30-4.33 and the MATLAB function ``dfbrk`` of Appendix C: with
oversteer (``|r| > |r_desired|``, Appendix C's ``u1 > 0``) a front wheel is braked, with
understeer a rear wheel; the torque makes the requested yaw moment through the wheel's lever
arm, ``T = R_w M / arm`` (front) and ``T = 2 R_w M / d`` (rear, eqs. 4.30-4.31). Wheel order
LF, RF, LR, RR as :mod:`ivdc_bench.plant.vehicle`. Two errata, each with the thesis's form selectable:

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

And one guard, not in the thesis, whatever the two settings: **the brakes never make a moment
against the request.** A steered front wheel's physical arm (the corrected one) changes sign
beyond ``|delta| = atan(d / (2 l_f))`` (30.4 deg on the default car) for the wheel on the inside
of the steer: braking it there turns the car the other way. With :data:`SELECT_MOMENT_SIGN` a
front wheel whose physical arm is below :data:`MIN_FRONT_ARM_SHARE` of the rear wheels' ``d/2``
(it would need more than ten times the rear wheel's torque for the same moment, and at the
torque cap it makes a tenth of what the rear wheel makes) gives its moment to the rear wheel of
the same side (:data:`TO_REAR`; arm ``d/2``, eqs. 4.30-4.31). With :data:`SELECT_APPENDIX_C`,
whose side is the steer's, a chosen wheel whose braking would make a moment of the other sign
than the request is not braked (:data:`CLIPPED`; nothing is braked at ``delta = 0``, as
``dfbrk``, and that counts as clipped too): this mode therefore differs from the thesis exactly
where the thesis's wheel would turn the car against the request. The torque's size is the
configured lever's (``front_lever``), the guard's sign the physical arm's.
"""

import math

from .._kernels.jit import kernel

SELECT_MOMENT_SIGN, SELECT_APPENDIX_C = 0, 1
WHEEL_SELECTIONS = {"moment_sign": SELECT_MOMENT_SIGN, "appendix_c": SELECT_APPENDIX_C}
LEVER_CORRECTED, LEVER_THESIS = 0, 1
FRONT_LEVERS = {"corrected": LEVER_CORRECTED, "thesis": LEVER_THESIS}
#: What the guard did (the fifth value of :func:`brake_torques`): the selection's wheel makes the
#: moment; the moment went to the rear wheel of the same side; nothing is braked.
AS_CHOSEN, TO_REAR, CLIPPED = 0, 1, 2
#: Smallest physical arm of a braked front wheel, as a share of the rear wheels' arm d/2 [-]
#: (:data:`SELECT_MOMENT_SIGN`; below it the rear wheel of the same side is braked). Our choice:
#: 0.1, reached at |delta| = 27.5 deg by the wheel on the inside of the steer of the default car.
MIN_FRONT_ARM_SHARE = 0.1


@kernel
def front_lever_arm(road_wheel_angle_rad, left, half_track_m, lf_m, lever):
    """Yaw-moment arm of a braking force on a steered front wheel [m] (eqs. 4.32-4.33 and their
    erratum): ``d/2 cos(delta) -+ l_f sin(delta)`` for the left / right wheel, or the thesis's
    ``d/2 cos(delta) - l_f sin(delta)`` for both (``lever`` = :data:`LEVER_THESIS`). The
    corrected arm is the physical one: a braking force F on that wheel makes the yaw moment
    ``+-F * arm`` (left wheel +, right wheel -)."""
    along = lf_m * math.sin(road_wheel_angle_rad)
    across = half_track_m * math.cos(road_wheel_angle_rad)
    return across - along if (left or lever == LEVER_THESIS) else across + along


@kernel
def brake_torques(oversteer_measure, yaw_moment_nm, road_wheel_angle_rad, half_track_m, lf_m,
                  wheel_radius_m, max_torque_nm, selection, lever):
    """Brake torque command of each wheel [N m] and what the allocation did:
    ``(lf, rf, lr, rr, guard, capped)``, each torque at most ``max_torque_nm``.

    ``guard`` is :data:`AS_CHOSEN`, :data:`TO_REAR` or :data:`CLIPPED` (module docstring);
    ``capped`` is 1.0 when the torque the request needs exceeds ``max_torque_nm`` (the moment is
    not delivered), else 0.0.

    Parameters
    ----------
    oversteer_measure : ``|r| - |r_desired|`` [rad/s] (> 0 oversteer, < 0 understeer)
    yaw_moment_nm : corrective yaw moment M_DYC* [N m] (positive counter-clockwise)
    road_wheel_angle_rad : mean front road-wheel angle delta_w [rad] (left turn positive)
    half_track_m, lf_m, wheel_radius_m : the controller model's d/2, l_f and R_w [m]
    selection, lever : :data:`WHEEL_SELECTIONS` and :data:`FRONT_LEVERS` codes
    """
    if oversteer_measure == 0.0 or yaw_moment_nm == 0.0:
        return 0.0, 0.0, 0.0, 0.0, AS_CHOSEN, 0.0
    front = oversteer_measure > 0.0
    if selection == SELECT_APPENDIX_C:   # outer front wheel (oversteer), inner rear (understeer)
        if road_wheel_angle_rad == 0.0:
            return 0.0, 0.0, 0.0, 0.0, CLIPPED, 0.0
        left = (road_wheel_angle_rad < 0.0) if front else (road_wheel_angle_rad > 0.0)
    else:
        left = yaw_moment_nm > 0.0
    # The sign of the moment this side's braking makes through a positive arm, times the request's.
    agrees = left == (yaw_moment_nm > 0.0)
    guard = AS_CHOSEN
    if front:
        arm = front_lever_arm(road_wheel_angle_rad, left, half_track_m, lf_m, LEVER_CORRECTED)
        if selection == SELECT_APPENDIX_C:
            if (arm > 0.0) != agrees or arm == 0.0:
                return 0.0, 0.0, 0.0, 0.0, CLIPPED, 0.0
        elif arm < MIN_FRONT_ARM_SHARE * half_track_m:
            front = False
            guard = TO_REAR
    elif not agrees:                     # Appendix C's inner rear wheel against the request
        return 0.0, 0.0, 0.0, 0.0, CLIPPED, 0.0
    if front:
        need = abs(wheel_radius_m / front_lever_arm(road_wheel_angle_rad, left, half_track_m, lf_m, lever)
                   * yaw_moment_nm)                                                   # eqs. 4.32-4.33
    else:
        need = abs(wheel_radius_m / half_track_m * yaw_moment_nm)                    # eqs. 4.30-4.31
    torque = min(need, max_torque_nm)
    capped = 1.0 if need > max_torque_nm else 0.0
    if front:
        return (torque, 0.0, 0.0, 0.0, guard, capped) if left else (0.0, torque, 0.0, 0.0, guard, capped)
    return (0.0, 0.0, torque, 0.0, guard, capped) if left else (0.0, 0.0, 0.0, torque, guard, capped)
