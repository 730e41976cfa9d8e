"""S7.11 processing: roll correction (S7.11.3)."""

import numpy as np
import pytest

from ivdc_bench.regulation.processing import roll_correct_ay
from ivdc_bench.units import DEG, G


def test_roll_correction_removes_gravity_leak():
    ay_true, roll = 4.0, 5.0 * DEG  # left turn, ISO 8855 roll positive (left side up)
    measured = ay_true * np.cos(roll) + G * np.sin(roll)
    assert measured > ay_true
    assert roll_correct_ay(measured, roll) == pytest.approx(ay_true)
    np.testing.assert_allclose(roll_correct_ay([1.0, 2.0], 0.0), [1.0, 2.0])
