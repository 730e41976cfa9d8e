"""FMVSS 126 rules: the regulation's numbers and the SwD amplitude series (S7.9.3, S7.9.4)."""

import numpy as np
import pytest

from ivdc_bench.errors import DataError
from ivdc_bench.regulation import rules
from ivdc_bench.regulation.rules import swd_amplitude_series
from ivdc_bench.units import DEG


# --- constants --------------------------------------------------------------------------------
def test_regulation_constants():
    assert rules.YAW_RATIO_1_LIMIT == 0.35 and rules.YAW_RATIO_1_DELAY_S == 1.0
    assert rules.YAW_RATIO_175_LIMIT == 0.20 and rules.YAW_RATIO_175_DELAY_S == 1.75
    assert rules.LATERAL_DISPLACEMENT_LIMIT_LIGHT_M == 1.83 and rules.LATERAL_DISPLACEMENT_LIMIT_HEAVY_M == 1.52
    assert rules.LATERAL_DISPLACEMENT_TIME_S == 1.07 and rules.GVWR_LIMIT_KG == 3500.0
    assert rules.SIS_STEER_RATE_RAD_S == pytest.approx(13.5 * DEG)
    assert rules.SIS_SPEED_MPS == pytest.approx(80 / 3.6)
    assert rules.ZEROING_RATE_THRESHOLD_RAD_S == pytest.approx(75 * DEG)
    assert rules.BOS_HANDWHEEL_RAD == pytest.approx(5 * DEG)
    assert (rules.HANDWHEEL_CUTOFF_HZ, rules.YAW_RATE_CUTOFF_HZ, rules.LATERAL_ACCEL_CUTOFF_HZ) == (10.0, 6.0, 6.0)


# --- amplitude series (S7.9.3, S7.9.4) -------------------------------------------------------
def _check_series(a_deg, final_deg):
    amps = swd_amplitude_series(a_deg * DEG) / DEG
    assert amps[0] == pytest.approx(1.5 * a_deg)
    assert amps[-1] == pytest.approx(final_deg)
    assert np.all(amps <= final_deg + 1e-9)
    steps = np.diff(amps)
    np.testing.assert_allclose(steps[:-1], 0.5 * a_deg)
    assert 0.0 < steps[-1] <= 0.5 * a_deg + 1e-9
    return amps


def test_series_thesis_a_appends_270():
    amps = _check_series(30.18, 270.0)
    assert len(amps) == 16
    assert amps[-2] == pytest.approx(8.5 * 30.18)  # 256.53, then 270 appended


def test_series_grid_landing_on_270_is_not_duplicated():
    amps = _check_series(20.0, 270.0)
    assert len(amps) == 25 and np.count_nonzero(np.isclose(amps, 270.0)) == 1


def test_series_capped_at_300_when_6_5a_exceeds_300():
    amps = _check_series(50.0, 300.0)  # 6.5A = 325 deg
    assert len(amps) == 10 and amps[-2] == pytest.approx(275.0)


def test_series_6_5a_below_270_ends_at_270():
    amps = _check_series(40.0, 270.0)  # 6.5A = 260 deg
    assert amps[-2] == pytest.approx(260.0)


def test_series_6_5a_between_270_and_300_ends_at_6_5a():
    amps = _check_series(44.0, 286.0)
    assert len(amps) == 11


def test_series_huge_a_is_a_single_300_run_and_bad_a_raises():
    np.testing.assert_allclose(swd_amplitude_series(250 * DEG), [300 * DEG])
    with pytest.raises(DataError):
        swd_amplitude_series(0.0)
