"""SIS amplitude A (S7.6, S7.6.1) against closed-form answers on synthetic signals."""

import json

import numpy as np
import pytest

from ivdc_bench.errors import DataError
from ivdc_bench.procedures.maneuvers import sis_handwheel
from ivdc_bench.regulation.sis_amplitude import final_sis_amplitude, sis_amplitude_regression, sis_amplitude_threshold
from ivdc_bench.units import DEG, G


# --- SIS (S7.6, S7.6.1) ------------------------------------------------------------------------
def _sis(a_true_deg, direction=1, fs=200.0, t_end=6.0, hw_off=0.0, ay_off=0.0, noise=True, seed=0,
         lag_s=0.0):
    t = np.arange(0.0, t_end, 1.0 / fs)
    hw = sis_handwheel(t, 13.5 * DEG, direction, t_start_s=1.5)
    k = 0.3 * G / (a_true_deg * DEG)  # ay per rad of handwheel
    ay = k * sis_handwheel(t - lag_s, 13.5 * DEG, direction, t_start_s=1.5)
    rng = np.random.default_rng(seed)
    if noise:
        hw = hw + 0.05 * DEG * rng.standard_normal(t.size)
        ay = ay + 0.02 * rng.standard_normal(t.size)
    return t, hw + hw_off, ay + ay_off


@pytest.mark.parametrize("direction", [1, -1])
def test_sis_regression_recovers_a_with_offsets_and_noise(direction):
    t, hw, ay = _sis(30.04, direction, hw_off=2.0 * DEG, ay_off=0.3)
    res = sis_amplitude_regression(t, hw, ay)
    assert res.method == "regression" and res.direction == direction
    assert abs(res.a_abs_rad / DEG - 30.04) <= 0.1
    assert abs(res.a_unrounded_rad / DEG - direction * 30.04) < 0.06
    assert np.sign(res.a_rad) == direction
    assert res.a_abs_rad / DEG * 10 == pytest.approx(round(res.a_abs_rad / DEG * 10), abs=1e-6)
    assert res.n_points > 100
    assert res.zeroing_end_s < 1.5 and res.zeroing_end_s - res.zeroing_start_s == pytest.approx(1.0)
    json.dumps(res.to_dict())


def test_sis_regression_uses_only_the_ramp_before_leaving_the_window():
    t, hw, ay = _sis(30.0, noise=False, t_end=8.0)
    # above 0.45 g the car "plows": ay falls back through the window while the handwheel rises
    i = np.argmax(ay > 0.45 * G)
    ay = ay.copy()
    ay[i:] = 0.45 * G - 2.0 * (t[i:] - t[i])
    res = sis_amplitude_regression(t, hw, ay)
    assert res.a_abs_rad / DEG == pytest.approx(30.0, abs=0.05)


def test_sis_regression_errors():
    t, hw, ay = _sis(30.0, noise=False)
    with pytest.raises(DataError, match="never reaches 0.3 g"):
        sis_amplitude_regression(t, hw, 0.5 * np.clip(ay, None, 0.5 * G))
    with pytest.raises(DataError, match="holds .* samples"):
        sis_amplitude_regression(t, hw, ay, window_g=(0.3, 0.3001))


def test_sis_threshold_method_is_the_raw_angle_at_first_0_3g():
    t, hw, ay = _sis(30.0, noise=False, lag_s=0.1)
    res = sis_amplitude_threshold(t, hw, ay)
    # ay lags the ramp by 0.1 s, so the angle at 0.3 g is A + 13.5 deg/s * 0.1 s, not rounded
    assert res.a_rad / DEG == pytest.approx(30.0 + 1.35, abs=1e-6)
    assert res.method == "threshold" and np.isnan(res.slope_rad_per_mps2)
    t, hw, ay = _sis(30.0, direction=-1, noise=False)
    res = sis_amplitude_threshold(t, hw, ay)
    assert res.a_rad / DEG == pytest.approx(-30.0, abs=1e-6) and res.direction == -1


def test_final_sis_amplitude_mean_of_abs_rounded():
    vals = np.array([30.1, -30.2, 30.0, -29.9, 30.1, -30.2]) * DEG  # mean |A| = 30.0833
    assert final_sis_amplitude(vals) / DEG == pytest.approx(30.1)
    with pytest.raises(DataError):
        final_sis_amplitude([])
