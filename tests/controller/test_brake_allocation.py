"""Wheel selection and torques of eqs. 4.30-4.33: Appendix C's four cases (the thesis's forms,
codes 1, 1), and the two errata the bench corrects."""

import numpy as np
import pytest

from ivdc_bench.controller.brake_allocation import brake_torques

D, LF, RW = 1.4376, 1.2247, 0.285
LF_, RF_, LR_, RR_ = range(4)


@pytest.mark.parametrize("over, steer, wheel", [
    (+1, +1, RF_),  # oversteer, left turn -> right front (eq. 4.32)
    (+1, -1, LF_),  # oversteer, right turn -> left front (eq. 4.33)
    (-1, +1, LR_),  # understeer, left turn -> left rear (eq. 4.30)
    (-1, -1, RR_),  # understeer, right turn -> right rear (eq. 4.31)
])
def test_one_wheel_per_case(over, steer, wheel):
    delta = 0.05 * steer
    t = np.array(brake_torques(0.1 * over, -800.0 * over * steer, delta, D / 2, LF, RW, 1e9, 1, 1))
    assert np.count_nonzero(t) == 1 and t[wheel] > 0
    if wheel in (LR_, RR_):
        assert t[wheel] == pytest.approx(2 * RW / D * 800.0)
    else:
        assert t[wheel] == pytest.approx(RW / (D / 2 * np.cos(delta) - LF * np.sin(delta)) * 800.0)


def test_torque_is_capped_at_the_command_limit():
    assert max(brake_torques(0.1, -1e6, 0.05, D / 2, LF, RW, 2000.0, 0, 0)) == 2000.0


def test_no_braking_when_neither_over_nor_understeer():
    assert not any(brake_torques(0.0, 500.0, 0.1, D / 2, LF, RW, 1e9, 0, 0))


# --- The two errata, on constructed states -------------------------------------------------
from ivdc_bench.controller.brake_allocation import (  # noqa: E402
    LEVER_CORRECTED,
    LEVER_THESIS,
    SELECT_APPENDIX_C,
    SELECT_MOMENT_SIGN,
    front_lever_arm,
)


def test_wheel_selection_at_the_swd_reversal():
    """Steer already right (delta < 0), the car still yawing left too fast (oversteer), the
    controller asks for a clockwise moment (M < 0): the right front wheel makes it. Appendix C
    takes the side from the steer alone and brakes the left front, adding to the yaw."""
    delta, m = -0.05, -800.0
    by_sign = np.array(brake_torques(0.1, m, delta, D / 2, LF, RW, 1e9, SELECT_MOMENT_SIGN, LEVER_CORRECTED))
    thesis = np.array(brake_torques(0.1, m, delta, D / 2, LF, RW, 1e9, SELECT_APPENDIX_C, LEVER_THESIS))
    assert by_sign[RF_] > 0 and np.count_nonzero(by_sign) == 1
    assert thesis[LF_] > 0 and np.count_nonzero(thesis) == 1


def test_front_lever_arm_of_each_wheel_in_a_left_and_a_right_turn():
    """A braking force F on a front wheel at (l_f, +-d/2), along the wheel steered by delta,
    makes the yaw moment F (d/2 cos delta -+ l_f sin delta) (left / right wheel)."""
    for delta in (0.3, -0.3):
        for left in (True, False):
            y = D / 2 if left else -D / 2
            f = (-np.cos(delta), -np.sin(delta))            # braking force direction, unit
            moment = LF * f[1] - y * f[0]                     # M_z = x F_y - y F_x
            arm = front_lever_arm(delta, left, D / 2, LF, LEVER_CORRECTED)
            assert abs(moment) == pytest.approx(arm)
    # the thesis's form is the left wheel's: right for the outer wheel of a right turn,
    # wrong for the outer (right) wheel of a left turn
    assert front_lever_arm(-0.3, True, D / 2, LF, LEVER_THESIS) == pytest.approx(
        front_lever_arm(-0.3, True, D / 2, LF, LEVER_CORRECTED))
    assert front_lever_arm(0.3, False, D / 2, LF, LEVER_THESIS) < 0.5 * front_lever_arm(0.3, False, D / 2, LF,
                                                                                         LEVER_CORRECTED)
