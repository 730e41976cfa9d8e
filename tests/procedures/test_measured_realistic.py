"""Measured logs as they come off a real car (ivdc_bench.measured.synthetic's logger over closed-form
runs): noisy position channels, a spin, jitter and dropouts, flipped channels, wrong speed units,
several layouts, SIS ramps with a hold, commanded amplitudes off the bench's own A.

Stated tolerances: the displacement from a 1 cm position channel within 2.5 cm of the closed form
at 100 Hz and 1 cm at 1 kHz on every one of 12 seeds (the quadratic fit before BOS scattered it by
+/- 30 cm and +/- 9 cm); the jittered and the gapped logs within the tolerances of
tests/procedures/test_measured.py's closed-form recovery.
"""

import re

import numpy as np
import pandas as pd
import pytest

from ivdc_bench.measured.evaluate import evaluate_logs
from ivdc_bench.measured.judge import ramp_rate
from ivdc_bench.measured.mapping import mapping_from_dict
from ivdc_bench.measured.synthetic import Logger, logger_frame, mapping_for
from ivdc_bench.procedures.maneuvers import sis_handwheel
from ivdc_bench.units import DEG, KPH, G
from tests.synthetic_swd import K_YAW, TAU_YAW, ClosedFormSwd

T0 = 2.0
A_DEG = 20.0
LOGGER = Logger()
ALL = ("handwheel", "yaw_rate", "lateral_acceleration", "roll", "speed", "lateral_position")


def swd(amp_deg, direction=1, **kw):
    return ClosedFormSwd(amp_deg, direction, t0=T0, **kw)


def write(tmp_path, name, s, logger=LOGGER, seed=0, edit=None, t_end=None):
    t, true = s.true(s.cos + 3.0 if t_end is None else t_end)
    frame = logger_frame(t, true, logger, np.random.default_rng(seed))
    if edit is not None:
        frame = edit(frame)
    path = tmp_path / name
    frame.to_csv(path, index=False)
    return path


def evaluate(paths, tmp_path, logger=LOGGER, mapping=None, **kw):
    kw.setdefault("a_deg", A_DEG)
    m = mapping if mapping is not None else mapping_from_dict(mapping_for(logger))
    return evaluate_logs(paths, m, out_dir=tmp_path / "out", render_report=False, **kw)


def by_file(summary):
    return {e["file"].split("/")[-1]: e for e in summary["files"]}


# --- the displacement from a noisy position channel ------------------------------------------
@pytest.mark.parametrize("rate_hz, tolerance_m", [(100.0, 0.025), (1000.0, 0.01)])
def test_displacement_from_a_noisy_position_channel(tmp_path, rate_hz, tolerance_m):
    logger = Logger(rate_hz=rate_hz, channels=ALL)           # 1 cm RTK-GPS noise, 5 cm/s lateral drift
    s = swd(5 * A_DEG)
    paths = [write(tmp_path, f"r{seed}.csv", s, logger, seed) for seed in range(12)]
    summary = evaluate(paths, tmp_path, logger, displacement="position")
    rows = summary["tables"]["swd"]
    assert len(rows) == 12 and {r["displacement_source"] for r in rows} == {"position"}
    err = [r["displacement_m"] - s.displacement(r["bos_s"]) for r in rows]
    assert np.max(np.abs(err)) < tolerance_m, err
    # judged by integration, the position's figure beside it agrees: the note's difference is the
    # noise's, not a bias of the estimate (before: "-9 cm" on a clean channel's drift)
    integrated = evaluate(paths[:3], tmp_path / "i", logger)["tables"]["swd"]
    for r in integrated:
        assert r["displacement_source"] == "integrated" and "displacement_true_m" not in r
        assert r["displacement_position_m"] == pytest.approx(r["displacement_m"], abs=tolerance_m + 0.02)
        assert re.search(r"less its lateral velocity before the steer, \+0\.0[45]\d m/s", r["notes"]), r["notes"]


# --- a spin is judged, FAIL, not refused as a unit error ---------------------------------------
class Spin(ClosedFormSwd):
    """The closed-form run whose yaw rate, after the steering reversal, runs away to 186 deg/s
    (the car spins: the heading turns several hundred degrees) and settles only late."""

    R_SPIN = 186.0 * DEG

    def r(self, t):
        calm = K_YAW * self.hw(t - TAU_YAW)
        t_rev = self.t0 + 0.5 / 0.7 + TAU_YAW
        grow = np.clip((t - t_rev) / 0.6, 0.0, 1.0)
        fade = np.clip((t - self.cos - 2.2) / 0.6, 0.0, 1.0)
        return np.where(t < t_rev, calm, -self.d * self.R_SPIN * grow * (1.0 - fade))


def test_a_spinning_car_is_judged_fail_with_a_spin_note(tmp_path):
    logger = Logger()
    paths = [write(tmp_path, "spin.csv", Spin(6 * A_DEG), logger), write(tmp_path, "ok.csv", swd(3 * A_DEG), logger)]
    files = by_file(evaluate(paths, tmp_path, logger))
    spin = files["spin.csv"]
    assert spin["status"] == "judged" and spin["passed"] is False, spin["message"]
    row = next(r for r in evaluate(paths, tmp_path / "b", logger)["tables"]["swd"] if r["run_id"] == "spin")
    assert row["outcome"] == "spin-out" and row["passed"] is False
    assert re.search(r"spin-out: the heading turns \d+ deg after BOS .*\|yaw rate\| up to 18\d deg/s", row["notes"])
    assert files["ok.csv"]["passed"] is True
    # a unit error is still refused: deg/s logged, mapped as rad/s (57x on the first steer)
    wrong = mapping_from_dict({**mapping_for(logger), "runs": [{"file": "ok.csv", "units": {"yaw_rate": "rad/s"}}]})
    bad = by_file(evaluate([paths[1]], tmp_path / "c", logger, mapping=wrong))["ok.csv"]
    assert bad["status"] == "implausible" and "on the first steer" in bad["message"]


# --- jitter and a dropout: resampled, judged, and said ---------------------------------------
def _recovered(row, s):
    assert row["bos_s"] == pytest.approx(s.bos(), abs=0.006)
    assert row["peak_yaw_rate_deg_s"] == pytest.approx(s.peak() / DEG, rel=0.01)
    assert row["ratio_1_pct"] == pytest.approx(100 * s.ratio(row["cos_s"] + 1.0), abs=0.5)
    assert row["displacement_m"] == pytest.approx(s.displacement(row["bos_s"]), rel=0.02)


@pytest.mark.parametrize("logger, words", [
    (Logger(rate_hz=100.0, jitter_pp_s=0.020), "irregular"),                  # 20 ms peak-to-peak at 100 Hz
    (Logger(rate_hz=1000.0, dropouts=((3.0, 0.020),)), "the longest 2.99"),  # one 20 ms dropout at 1 kHz
])
def test_jitter_and_a_short_dropout_are_resampled_and_judged(tmp_path, logger, words):
    s = swd(5 * A_DEG)
    summary = evaluate([write(tmp_path, "r.csv", s, logger, seed=3)], tmp_path, logger)
    (e,) = summary["files"]
    assert e["status"] == "judged", e["message"]
    (row,) = summary["tables"]["swd"]
    _recovered(row, s)
    assert words in row["notes"] and "resampled to a uniform" in row["notes"]


def test_a_gap_beyond_the_limit_is_refused_and_the_limit_is_the_mappings(tmp_path):
    logger = Logger(rate_hz=1000.0, dropouts=((3.0, 0.080),))
    path = write(tmp_path, "r.csv", swd(5 * A_DEG), logger)
    (e,) = evaluate([path], tmp_path, logger)["files"]
    assert e["status"] == "error"
    assert re.search(r"gap in the time stamps .* longer than 0.05 s \(max_gap_s", e["message"]), e["message"]
    wide = mapping_from_dict({**mapping_for(logger), "max_gap_s": 0.1})
    (e,) = evaluate([path], tmp_path / "w", logger, mapping=wide)["files"]
    assert e["status"] == "judged", e["message"]
    with pytest.raises(Exception, match="max_gap_s"):
        mapping_from_dict({**mapping_for(logger), "max_gap_s": 0.5})        # beyond the 200 ms of S7.11.5.1


# --- a flipped channel: both fixes named --------------------------------------------------------
def _flip(column):
    return lambda f: f.assign(**{column: -f[column]})


def test_a_flipped_handwheel_names_the_handwheel_first(tmp_path):
    logger = Logger()
    path = write(tmp_path, "r.csv", swd(3 * A_DEG), logger, edit=_flip(logger.column("handwheel")))
    (e,) = evaluate([path], tmp_path, logger)["files"]
    assert e["status"] == "error"
    assert "both opposite in sign to the handwheel" in e["message"]
    assert "most likely the handwheel channel is inverted (set channels.handwheel.invert: true)" in e["message"]
    assert "channels.yaw_rate.invert: true and channels.lateral_acceleration.invert: true" in e["message"]
    # a flipped yaw rate alone: that channel first, the other reading named too
    path = write(tmp_path, "y.csv", swd(3 * A_DEG), logger, edit=_flip(logger.column("yaw_rate")))
    (e,) = evaluate([path], tmp_path / "y", logger)["files"]
    assert re.search(r"the yaw rate is opposite in sign to the handwheel angle .* and to the lateral acceleration "
                     r".*set channels.yaw_rate.invert: true .*if instead the handwheel", e["message"]), e["message"]


# --- a speed in km/h mapped as m/s ----------------------------------------------------------------
def test_a_speed_in_kph_mapped_as_mps_is_implausible(tmp_path):
    logger = Logger()
    paths = [write(tmp_path, "swd.csv", swd(3 * A_DEG), logger)]
    wrong = {**mapping_for(logger)}
    wrong["channels"] = {**wrong["channels"], "speed": {"column": logger.column("speed"), "unit": "m/s"}}
    (e,) = evaluate(paths, tmp_path, logger, mapping=mapping_from_dict(wrong))["files"]
    assert e["status"] == "implausible"
    assert re.search(r"speed at BOS 28\d\.\d km/h, outside .*40-160 km/h.* km/h and mapped as m/s", e["message"])
    # the SIS ramp's speed is checked at its start
    sis = tmp_path / "sis.csv"
    _sis_frame(logger).to_csv(sis, index=False)
    (e,) = evaluate([sis], tmp_path / "s", logger, mapping=mapping_from_dict(wrong))["files"]
    assert e["status"] == "implausible" and "speed at the start of the ramp" in e["message"]


# --- the SIS steer rate: a ramp with a hold at the top ----------------------------------------------
def _sis_frame(logger, hold_s=3.0, seed=1):
    t = np.arange(0.0, T0 + 4.0 + hold_s, 1e-3)
    hw = sis_handwheel(t, 13.5 * DEG, 1, t_start_s=T0, max_angle_rad=13.5 * 4.0 * DEG)   # 4 s ramp, then held
    ay = 0.3 * G * hw / (A_DEG * DEG)
    true = {"handwheel": hw, "yaw_rate": ay / (80 * KPH), "lateral_acceleration": ay, "roll": 0.4 * DEG * ay,
            "speed": np.full_like(t, 80 * KPH)}
    return logger_frame(t, true, logger, np.random.default_rng(seed))


def test_sis_steer_rate_of_a_ramp_with_a_hold(tmp_path):
    logger = Logger()
    sis = tmp_path / "sis.csv"
    _sis_frame(logger).to_csv(sis, index=False)
    summary = evaluate([sis], tmp_path, logger, a_deg=None)
    (row,) = summary["tables"]["sis"]
    assert row["steer_rate_deg_s"] == pytest.approx(13.5, abs=0.1)      # was 12.7: the hold flattened the fit
    t = np.arange(0.0, 6.0, 0.005)
    assert ramp_rate(t, sis_handwheel(t, 13.5 * DEG, -1, t_start_s=1.0, max_angle_rad=40 * DEG)) / DEG == (
        pytest.approx(13.5, rel=1e-6))


# --- the commanded amplitude, and the files table's figures ---------------------------------------
def test_judged_at_the_commanded_amplitude_with_the_difference_said(tmp_path):
    logger = Logger()
    path = write(tmp_path, "swd_5A.csv", swd(99.5), logger)              # the track's 5A: 99.5 deg
    m = mapping_from_dict({**mapping_for(logger), "runs": [{"file": "swd_5A.csv", "amplitude_deg": 99.5}]})
    summary = evaluate([path], tmp_path, logger, mapping=m)               # the bench's A: 20.0, 5A = 100.0
    (e,) = summary["files"]
    (row,) = summary["tables"]["swd"]
    assert e["amplitude_deg"] == 99.5 and row["amplitude_deg"] == 99.5
    assert row["responsiveness_applies"] is True                           # the 5A run of the series
    assert "judged at the commanded 99.5 deg as 5A; the series of A = 20.0 deg has 100.0 deg there (-0.5 deg)" in (
        row["notes"])
    assert "commanded; the series has 100.0 deg" in e["message"]
    assert summary["swd"]["coverage"]["ccw"]["judged_amplitudes_deg"] == [100.0]
    # no float noise in the files table: 108.00000000000001 was written for 108
    text = (tmp_path / "out" / "tables" / "files.csv").read_text()
    assert not re.search(r"\d\.\d*0000000000\d", text), text
    table = pd.read_csv(tmp_path / "out" / "tables" / "swd.csv")
    assert "displacement_position_m" in table.columns and "displacement_true_m" not in table.columns


# --- several layouts: the one whose columns matched comes first ------------------------------------
def test_layouts_report_the_layout_that_fits_first(tmp_path):
    logger = Logger()

    def nan_gap(f):
        f.loc[400:409, logger.column("yaw_rate")] = np.nan
        return f

    path = write(tmp_path, "r.csv", swd(3 * A_DEG), logger, edit=nan_gap)
    other = {"time": {"column": "t", "unit": "s"}, "handwheel": {"column": "steer", "unit": "deg"},
             "yaw_rate": {"column": "r", "unit": "deg/s"}, "lateral_acceleration": {"column": "ay", "unit": "g"}}
    m = mapping_from_dict({"layouts": [{"name": "logger B", "channels": other},
                                       {"name": "logger A", "channels": mapping_for(logger)["channels"]}]})
    (e,) = evaluate([path], tmp_path, logger, mapping=m)["files"]
    assert e["status"] == "error"
    assert e["message"].startswith("read with layout logger A: channel yaw_rate"), e["message"]
    assert "NaN" in e["message"] and "(other layouts: logger B: column 't'" in e["message"]

