"""FMVSS 126 planning and judging against closed-form answers on synthetic signals."""

import json

import numpy as np
import pytest

from ivdc_bench.errors import DataError
from ivdc_bench.maneuvers import sis_handwheel, swd_cos_time
from ivdc_bench.procedures import fmvss126 as fm
from ivdc_bench.procedures.fmvss126 import (
    evaluate_swd,
    final_sis_amplitude,
    roll_correct_ay,
    series_verdict,
    sis_amplitude_regression,
    sis_amplitude_threshold,
    swd_amplitude_series,
)
from ivdc_bench.units import DEG, G
from tests.synthetic_swd import DELTA, K_YAW, TAU_AY, TAU_YAW, ClosedFormSwd  # noqa: F401

OMEGA = 2.0 * np.pi * 0.7


# --- constants --------------------------------------------------------------------------------
def test_regulation_constants():
    assert fm.YAW_RATIO_1_LIMIT == 0.35 and fm.YAW_RATIO_1_DELAY_S == 1.0
    assert fm.YAW_RATIO_175_LIMIT == 0.20 and fm.YAW_RATIO_175_DELAY_S == 1.75
    assert fm.LATERAL_DISPLACEMENT_LIMIT_LIGHT_M == 1.83 and fm.LATERAL_DISPLACEMENT_LIMIT_HEAVY_M == 1.52
    assert fm.LATERAL_DISPLACEMENT_TIME_S == 1.07 and fm.GVWR_LIMIT_KG == 3500.0
    assert fm.SIS_STEER_RATE_RAD_S == pytest.approx(13.5 * DEG)
    assert fm.SIS_SPEED_MPS == pytest.approx(80 / 3.6)
    assert fm.ZEROING_RATE_THRESHOLD_RAD_S == pytest.approx(75 * DEG)
    assert fm.BOS_HANDWHEEL_RAD == pytest.approx(5 * DEG)
    assert (fm.HANDWHEEL_CUTOFF_HZ, fm.YAW_RATE_CUTOFF_HZ, fm.LATERAL_ACCEL_CUTOFF_HZ) == (10.0, 6.0, 6.0)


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


# --- SwD evaluator (S7.11, S5.2) ------------------------------------------------------------
T0 = 1.5
COS = float(swd_cos_time(T0))


class Synth(ClosedFormSwd):
    """Closed-form SwD run (tests/synthetic_swd.py) recorded as a logger would, from T0."""

    def __init__(self, amp_deg, direction=1, decay_s=0.6, ay_peak_g=0.8):
        super().__init__(amp_deg, direction, decay_s, ay_peak_g, t0=T0)

    def record(self, fs=200.0, t_end=COS + 3.0, offsets=(0.0, 0.0, 0.0), noise=False, jitter=False, seed=0):
        rng = np.random.default_rng(seed)
        t = np.arange(0.0, t_end, 1.0 / fs)
        if jitter:
            t = t + rng.uniform(-0.2, 0.2, t.size) / fs
        hw, r, ay = self.hw(t) + offsets[0], self.r(t) + offsets[1], self.ay(t) + offsets[2]
        if noise:
            hw = hw + 0.2 * DEG * rng.standard_normal(t.size)
            r = r + 0.1 * DEG * rng.standard_normal(t.size)
            ay = ay + 0.05 * rng.standard_normal(t.size)
        return t, hw, r, ay


def _check_against_closed_form(ev, s, bos_tol=0.006):
    # BOS: the phaseless filter also rounds the kink at the start of the steer; at large
    # amplitudes the 5 deg crossing lies within a few ms of it and comes up to ~5 ms early
    assert ev.bos_s == pytest.approx(s.bos(), abs=bos_tol)
    # the 10 Hz filter rounds the kink at the commanded COS: the filtered handwheel is back at
    # zero about 15 ms later (the regulation's processing, S7.11.7)
    assert 0.0 <= ev.cos_s - COS < 0.02
    plateau = (T0 + 0.75 / 0.7 + TAU_YAW, T0 + 0.75 / 0.7 + 0.5 + TAU_YAW)
    assert plateau[0] - 0.05 <= ev.t_peak_s <= plateau[1]
    assert ev.peak_yaw_rate_rad_s == pytest.approx(s.peak(), rel=0.01)
    assert abs(ev.ratio_1 - s.ratio(ev.cos_s + 1.0)) < 0.005
    assert abs(ev.ratio_175 - s.ratio(ev.cos_s + 1.75)) < 0.005
    assert ev.yaw_rate_cos_1_rad_s == pytest.approx(float(s.r(ev.cos_s + 1.0)), rel=0.02)
    assert ev.lateral_displacement_m == pytest.approx(abs(s.displacement(ev.bos_s)), rel=0.02)
    assert ev.lateral_displacement_m == pytest.approx(abs(s.displacement()), rel=0.02)


@pytest.mark.parametrize("direction", [1, -1])
def test_swd_ideal_200hz(direction):
    s = Synth(100.0, direction)
    ev = evaluate_swd(*s.record(), a_rad=20 * DEG, amplitude_rad=100 * DEG, vehicle_mass_kg=2000.0)
    _check_against_closed_form(ev, s)
    assert ev.direction == direction and np.sign(ev.peak_yaw_rate_rad_s) == -direction
    assert ev.ratio_1 == pytest.approx(0.154, abs=0.005) and ev.ratio_175 == pytest.approx(0.044, abs=0.005)
    assert ev.lateral_displacement_m == pytest.approx(1.99, abs=0.02)
    assert not ev.zeroing_fallback
    assert ev.zeroing_end_s == pytest.approx(T0, abs=0.06)
    assert ev.zeroing_end_s - ev.zeroing_start_s == pytest.approx(1.0)
    assert ev.responsiveness_applies and ev.pass_responsiveness is True
    assert ev.pass_ratio_1 and ev.pass_ratio_175 and ev.passed
    d = ev.to_dict()
    assert isinstance(d["bos_s"], float) and isinstance(d["passed"], bool)
    json.dumps(d)


def test_swd_offsets_noise_100hz_jittered_stamps():
    s = Synth(120.0, -1)
    rec = s.record(fs=100.0, offsets=(3.0 * DEG, 0.5 * DEG, 0.2), noise=True, jitter=True, seed=3)
    assert not np.allclose(np.diff(rec[0]), 0.01)
    ev = evaluate_swd(*rec, a_rad=24 * DEG, amplitude_rad=120 * DEG)
    _check_against_closed_form(ev, s)
    assert any("resampled" in n for n in ev.notes)
    assert ev.passed


def test_swd_failing_slow_decay():
    s = Synth(200.0, 1, decay_s=3.0)
    ev = evaluate_swd(*s.record(), a_rad=40 * DEG, amplitude_rad=200 * DEG)
    _check_against_closed_form(ev, s)
    assert ev.ratio_1 == pytest.approx(0.56, abs=0.01)
    assert not ev.pass_ratio_1 and not ev.pass_ratio_175 and not ev.passed


def test_swd_lateral_position_channel_is_used():
    s = Synth(100.0, -1)
    t, hw, r, ay = s.record()
    y = s.y(t) + 7.0
    ev = evaluate_swd(t, hw, r, 0.0 * ay, a_rad=20 * DEG, amplitude_rad=100 * DEG, lateral_position_m=y)
    assert ev.lateral_displacement_m == pytest.approx(abs(s.displacement()), rel=0.01)
    assert any("lateral-position" in n for n in ev.notes)


def test_responsiveness_applies_from_5a_on_the_series_grid():
    a = 23.3 * DEG
    amps = swd_amplitude_series(a)
    assert amps[7] / a == pytest.approx(5.0)
    s5 = Synth(amps[7] / DEG)
    ev5 = evaluate_swd(*s5.record(), a_rad=a, amplitude_rad=amps[7])
    assert ev5.responsiveness_applies and ev5.pass_responsiveness is True
    s45 = Synth(amps[6] / DEG)
    ev45 = evaluate_swd(*s45.record(), a_rad=a, amplitude_rad=amps[6])
    assert not ev45.responsiveness_applies and ev45.pass_responsiveness is None and ev45.passed
    assert ev45.to_dict()["pass_responsiveness"] is None


def test_heavy_vehicle_displacement_limit():
    s = Synth(150.0, 1, ay_peak_g=0.7)  # about 1.75 m: between the two limits
    rec = s.record()
    light = evaluate_swd(*rec, a_rad=30 * DEG, amplitude_rad=150 * DEG, vehicle_mass_kg=3500.0)
    heavy = evaluate_swd(*rec, a_rad=30 * DEG, amplitude_rad=150 * DEG, vehicle_mass_kg=3600.0)
    assert 1.52 < light.lateral_displacement_m < 1.83
    assert light.displacement_limit_m == 1.83 and light.pass_responsiveness is False and not light.passed
    assert heavy.displacement_limit_m == 1.52 and heavy.pass_responsiveness is True and heavy.passed


def test_small_amplitude_uses_zeroing_fallback_with_note():
    s = Synth(20.0, 1)
    rec = s.record(offsets=(2.0 * DEG, -0.4 * DEG, 0.15))
    ev = evaluate_swd(*rec, a_rad=13.3 * DEG, amplitude_rad=20 * DEG)
    assert ev.zeroing_fallback
    assert any("zeroing fallback" in n for n in ev.notes)
    assert ev.zeroing_end_s < T0 and ev.zeroing_end_s - ev.zeroing_start_s == pytest.approx(1.0)
    _check_against_closed_form(ev, s)
    # above about 28 deg the literal S7.11.5 rule finds its instant
    big = evaluate_swd(*Synth(30.0).record(), a_rad=13.3 * DEG, amplitude_rad=30 * DEG)
    assert not big.zeroing_fallback


def test_too_short_record_raises():
    s = Synth(100.0)
    with pytest.raises(DataError, match=r"COS \+ 1.75 s"):
        evaluate_swd(*s.record(t_end=COS + 1.5), a_rad=20 * DEG, amplitude_rad=100 * DEG)


def test_missing_zeroing_data_raises():
    s = Synth(100.0)
    t, hw, r, ay = s.record()
    keep = t >= T0 - 0.3  # steer starts 0.3 s into the record
    with pytest.raises(DataError, match="zeroing"):
        evaluate_swd(t[keep] - t[keep][0], hw[keep], r[keep], ay[keep], a_rad=20 * DEG, amplitude_rad=100 * DEG)


def test_spinning_yaw_rate_without_local_peak_is_noted_and_fails():
    s = Synth(250.0, 1)
    t, hw, r, ay = s.record()
    t_rev = T0 + 0.5 / 0.7
    # after the reversal the yaw rate keeps growing to the right: a spin
    r = np.where(t > t_rev + TAU_YAW, -0.5 * (t - t_rev - TAU_YAW) * 1.5, r)
    ev = evaluate_swd(t, hw, r, ay, a_rad=50 * DEG, amplitude_rad=250 * DEG)
    assert any("no local peak" in n for n in ev.notes)
    assert any("spin-out" in n for n in ev.notes)
    assert ev.t_peak_s == pytest.approx(t[-1])
    assert not ev.passed


def test_direction_argument_overrides_and_notes_disagreement():
    s = Synth(100.0, 1)
    ev = evaluate_swd(*s.record(), a_rad=20 * DEG, amplitude_rad=100 * DEG, direction=1)
    assert ev.direction == 1 and not any("disagrees" in n for n in ev.notes)
    with pytest.raises(DataError):
        evaluate_swd(*s.record(), a_rad=20 * DEG, amplitude_rad=100 * DEG, direction=2)


def test_series_verdict():
    good = evaluate_swd(*Synth(100.0).record(), a_rad=20 * DEG, amplitude_rad=100 * DEG)
    bad = evaluate_swd(*Synth(200.0, decay_s=3.0).record(), a_rad=20 * DEG, amplitude_rad=200 * DEG)
    v = series_verdict([good, good, bad, good.to_dict()])
    assert v["passed"] is False and v["n_runs"] == 4 and v["n_failed"] == 1
    assert v["first_failing_run"] == 2 and v["first_failing_amplitude_rad"] == pytest.approx(200 * DEG)
    assert v["n_failed_ratio_1"] == 1 and v["first_failing_direction"] == 1
    ok = series_verdict([good, good.to_dict()])
    assert ok["passed"] is True and ok["first_failing_run"] is None
    with pytest.raises(DataError):
        series_verdict([])


def test_roll_correction_removes_gravity_leak():
    ay_true, roll = 4.0, 5.0 * DEG  # left turn, ISO 8855 roll positive (left side up)
    measured = ay_true * np.cos(roll) + G * np.sin(roll)
    assert measured > ay_true
    assert roll_correct_ay(measured, roll) == pytest.approx(ay_true)
    np.testing.assert_allclose(roll_correct_ay([1.0, 2.0], 0.0), [1.0, 2.0])
