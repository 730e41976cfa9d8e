"""Wheel selection of Appendix C and torques of eqs. 4.30-4.33, all four cases."""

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
    t = np.array(brake_torques(0.1 * over, -800.0, delta, D / 2, LF, RW, 1e9))
    assert np.count_nonzero(t) == 1 and t[wheel] > 0
    if wheel in (LR_, RR_):
        assert t[wheel] == pytest.approx(2 * RW / D * 800.0)
    else:
        assert t[wheel] == pytest.approx(RW / (D / 2 * np.cos(delta) - LF * np.sin(delta)) * 800.0)


def test_torque_is_capped_at_the_command_limit():
    assert max(brake_torques(0.1, -1e6, 0.05, D / 2, LF, RW, 2000.0)) == 2000.0


def test_no_braking_when_neither_over_nor_understeer():
    assert not any(brake_torques(0.0, 500.0, 0.1, D / 2, LF, RW, 1e9))
