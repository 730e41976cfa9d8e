"""The SwD evaluator (S7.11, S5.2) against closed-form answers on synthetic signals."""

import json

import numpy as np
import pytest

from ivdc_bench.errors import DataError
from ivdc_bench.procedures.maneuvers import swd_cos_time
from ivdc_bench.regulation.rules import swd_amplitude_series
from ivdc_bench.regulation.swd_criteria import evaluate_swd, series_verdict
from ivdc_bench.units import DEG
from tests.synthetic_swd import DELTA, K_YAW, TAU_AY, TAU_YAW, ClosedFormSwd  # noqa: F401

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


def test_position_displacement_removes_the_lateral_velocity_at_bos():
    """A car drifting sideways at 0.2 m/s before BOS, then accelerating at 2 m/s^2: the position
    gives the integral's displacement, 0.5 * 2 * 1.07^2, once the drift is removed."""
    from ivdc_bench.regulation.swd_criteria import position_displacement

    t = np.arange(0.0, 4.0, 0.005)
    bos, v0, a = 1.0, 0.2, 2.0
    y = 0.3 + v0 * (t - bos) + np.where(t > bos, 0.5 * a * (t - bos) ** 2, 0.0)
    disp, v_fit = position_displacement(t, y, bos, direction=1)
    assert v_fit == pytest.approx(v0, abs=1e-6)
    assert disp == pytest.approx(0.5 * a * 1.07 ** 2, abs=1e-6)
    # the clockwise series: positive in the initial steer direction
    disp_cw, _ = position_displacement(t, -y, bos, direction=-1)
    assert disp_cw == pytest.approx(disp, abs=1e-12)
    # noise on the channel (a GNSS logger, 2 cm at 200 Hz): the velocity of a line over a second, the
    # positions filtered at 6 Hz: 2 sigma of the scatter is below 2 cm (the quadratic over 0.2 s gave 20 cm)
    rng = np.random.default_rng(1)
    noisy = [position_displacement(t, y + rng.normal(0.0, 0.02, t.size), bos) for _ in range(20)]
    assert np.max(np.abs([v - v0 for _, v in noisy])) < 0.02
    assert np.max(np.abs([d - disp for d, _ in noisy])) < 0.02


def test_swd_position_channel_is_corrected_and_named():
    s = Synth(100.0, 1)
    t, hw, r, ay = s.record()
    drift = 0.05 * t                        # a lateral velocity before BOS that the integral does not see
    kw = dict(a_rad=20 * DEG, amplitude_rad=100 * DEG)
    ev = evaluate_swd(t, hw, r, 0.0 * ay, lateral_position_m=s.y(t) + drift, **kw)
    assert ev.displacement_source == "position"
    assert ev.lateral_displacement_m == pytest.approx(abs(s.displacement()), rel=0.01)
    assert any("less its lateral velocity before the steer (+0.050 m/s" in n for n in ev.notes)
    assert evaluate_swd(t, hw, r, ay, **kw).displacement_source == "integrated"


def test_batch_evaluation_is_the_run_by_run_evaluation_bit_for_bit():
    """All runs of a batch filtered at once give exactly the per-run results, each run's own
    errors included (a non-finite run, a record too short for its amplitude's series)."""
    from ivdc_bench.regulation.swd_criteria import evaluate_swd_batch

    t = np.arange(0.0, 6.0, 0.005)
    runs = [ClosedFormSwd(a, d, decay_s=dec) for a, d, dec in
            ((45.0, 1, 0.3), (112.5, -1, 0.6), (270.0, 1, 1.5), (30.0, -1, 0.4), (200.0, 1, 0.5))]
    hw = np.stack([s.hw(t) for s in runs])
    r = np.stack([s.r(t) for s in runs])
    ay = np.stack([s.ay(t) for s in runs])
    roll = 0.01 * np.sin(t)[None, :] * np.arange(1, 6)[:, None]
    r[3, 700] = np.nan                                  # a diverged run: its own error
    amps = [s.a for s in runs]
    dirs = [s.d for s in runs]
    batch = evaluate_swd_batch(t, hw, r, ay, a_rad=22.5 * DEG, amplitudes_rad=amps, directions=dirs,
                               roll_rad=roll, vehicle_mass_kg=2000.0)
    for i in range(len(runs)):
        try:
            alone = evaluate_swd(t, hw[i], r[i], ay[i], a_rad=22.5 * DEG, amplitude_rad=amps[i], direction=dirs[i],
                                 roll_rad=roll[i], vehicle_mass_kg=2000.0)
        except DataError as exc:
            assert isinstance(batch[i], DataError) and str(batch[i]) == str(exc)
            continue
        assert batch[i] == alone                        # every field, notes included, exactly
    assert isinstance(batch[3], DataError) and "non-finite" in str(batch[3])
    # a time base too short for the filters: every run gets the error it gets alone
    short = evaluate_swd_batch(t[:20], hw[:, :20], r[:, :20], ay[:, :20], a_rad=22.5 * DEG, amplitudes_rad=amps,
                               directions=dirs)
    assert all(isinstance(e, DataError) for e in short)


@pytest.mark.parametrize("direction", [1, -1])
def test_whole_window_maximum_finds_an_overshoot_after_the_first_peak(direction):
    """The regulation's ratios are taken to the first peak; the whole-window maximum (not a
    criterion) is the largest |yaw rate| from that peak to COS + 1.75 s, where a controller that
    lets the yaw rate grow through the dwell shows it."""
    s = Synth(100.0, direction)
    t, hw, r, ay = s.record()
    t_bump, peak = COS + 0.8, abs(s.peak())
    bump = -direction * 1.0 * peak * np.exp(-0.5 * ((t - t_bump) / 0.12) ** 2)
    ev = evaluate_swd(t, hw, r + bump, ay, a_rad=20 * DEG, amplitude_rad=100 * DEG, vehicle_mass_kg=2000.0)
    plain = evaluate_swd(t, hw, r, ay, a_rad=20 * DEG, amplitude_rad=100 * DEG, vehicle_mass_kg=2000.0)
    assert ev.peak_yaw_rate_rad_s == pytest.approx(plain.peak_yaw_rate_rad_s, rel=1e-3)   # the first peak
    assert plain.window_max_abs_yaw_rate_rad_s == pytest.approx(abs(plain.peak_yaw_rate_rad_s), rel=0.01)
    want = np.max(np.abs(s.r(t) + bump)[(t >= ev.t_peak_s) & (t <= COS + 1.75)])
    assert ev.window_max_abs_yaw_rate_rad_s == pytest.approx(want, rel=0.02)
    assert ev.window_max_abs_yaw_rate_rad_s > 1.1 * abs(ev.peak_yaw_rate_rad_s)
    assert ev.t_window_max_s == pytest.approx(t[np.argmax(np.abs(s.r(t) + bump) * (t >= ev.t_peak_s))], abs=0.03)
