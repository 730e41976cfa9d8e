"""Judge one measured run: a SIS run's A, a SwD run's S5.2 criteria, and its channels as judged.

The evaluators are the simulated runs' (:mod:`ivdc_bench.regulation`): S7.11 processing, roll
correction where a roll angle is logged (and the lateral acceleration is not already corrected),
the S7.6.1 regression; each row is the typed row of :mod:`ivdc_bench.results.tables` that ``run`` builds
too, with the measured-only facts (file, fitted steer rate, mean and entry speed, measured
amplitude). The written time series has the bench's column names (the signal table), plus the
raw logged channels in SI. Every run passes the plausibility checks of
:mod:`ivdc_bench.measured.plausibility` first: data no car made is never judged.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd

from ..regulation import rules
from ..regulation.processing import processed_signals, roll_correct_ay
from ..regulation.signal_processing import cumulative_trapezoid, interp_at
from ..regulation.sis_amplitude import sis_amplitude_regression, sis_amplitude_threshold
from ..regulation.swd_criteria import evaluate_swd, position_displacement
from ..results.tables import SisRow, SwdRow, direction_name
from ..units import DEG, mps2kph
from .mapping import CHANNEL_SIGNALS, OPTIONAL_CHANNELS
from .plausibility import check_run, check_speed, check_swd_result


def _roll_for(run):
    return run.roll_rad if (run.roll_rad is not None and not run.ay_roll_corrected) else None


def _timeseries(run, zeroing_s):
    """The processed channels (as judged) on the uniform time base, plus the raw ones in SI."""
    proc = processed_signals(run.t_s, run.handwheel_rad, run.yaw_rate_rad_s, run.ay_mps2,
                             zeroing_s=zeroing_s, roll_rad=_roll_for(run))
    t = proc[CHANNEL_SIGNALS["time"]]
    cols = dict(proc)
    logged = run.channels()
    for name, x in [(CHANNEL_SIGNALS[c], logged.get(c)) for c in OPTIONAL_CHANNELS] + [
            ("handwheel_raw_rad", run.handwheel_rad), ("yaw_rate_raw_rad_s", run.yaw_rate_rad_s),
            ("ay_raw_mps2", run.ay_mps2)]:
        if x is not None:
            cols[name] = np.interp(t, run.t_s, x)
    return pd.DataFrame(cols)


def _column(ts, channel):
    """Channel ``channel`` of a processed time series (its signal-table column) as an array."""
    return ts[CHANNEL_SIGNALS[channel]].to_numpy()


def _speed_band(speed_mps, tolerance_mps):
    """The regulation's speed band as text, e.g. "80 +/- 2 km/h"."""
    return f"{mps2kph(speed_mps):g} +/- {mps2kph(tolerance_mps):g} km/h"


def _entry_speed(run, bos_s, notes):
    """Speed at BOS [m/s] (None without a speed channel); noted outside 80 +/- 2 km/h (S7.9.1)."""
    if run.speed_mps is None:
        return None
    v = float(interp_at(run.t_s, run.speed_mps, bos_s))
    if abs(v - rules.SWD_SPEED_MPS) > rules.SWD_SPEED_TOLERANCE_MPS:
        notes.append(f"speed at BOS {mps2kph(v):.1f} km/h is outside "
                     f"{_speed_band(rules.SWD_SPEED_MPS, rules.SWD_SPEED_TOLERANCE_MPS)} "
                     f"(S7.9.1: coasting from {mps2kph(rules.SWD_SPEED_MPS):g} km/h)")
    return v


#: The part of a SIS ramp its steer rate is fitted over: from this fraction of the largest
#: handwheel angle to the first time the angle reaches the second (the filter rounds the ramp's
#: start, and a hold at the top would flatten a fit that ran to the largest sample).
RAMP_FIT_FRACTIONS = (0.1, 0.9)


def ramp_rate(t_s, handwheel_rad):
    """The handwheel rate of a SIS ramp [rad/s]: the slope of a least-squares line through |angle|
    between :data:`RAMP_FIT_FRACTIONS` of its largest value, up to the first time it reaches the
    upper one; nan with fewer than 10 samples there."""
    t = np.asarray(t_s, dtype=float)
    a = np.abs(np.asarray(handwheel_rad, dtype=float))
    peak = float(np.max(a))
    lo, hi = (f * peak for f in RAMP_FIT_FRACTIONS)
    i_hi = int(np.argmax(a >= hi))
    below = np.flatnonzero(a[:i_hi] < lo)
    i_lo = int(below[-1]) + 1 if below.size else 0   # the last rise through the lower level
    sel = np.zeros(a.shape, bool)
    sel[i_lo:i_hi + 1] = True
    if np.count_nonzero(sel) < 10:
        return float("nan")
    return float(np.polyfit(t[sel], a[sel], 1)[0])


def judge_sis_run(run, cls, window_g):
    """A of one SIS run by the regression at 0.3 g (``window_g`` [g]) and by the first crossing.

    Returns ``(regression, row, timeseries)``: the :class:`~ivdc_bench.regulation.sis_amplitude.SisResult`,
    the :class:`~ivdc_bench.results.tables.SisRow` (no run id yet) and the processed channels as judged.
    Raises :class:`~ivdc_bench.errors.DataError` when the run cannot be evaluated
    (:class:`~ivdc_bench.measured.plausibility.ImplausibleData` when its channels are not a car's).
    """
    check_run(run)
    roll = _roll_for(run)
    reg = sis_amplitude_regression(run.t_s, run.handwheel_rad, run.ay_mps2, window_g=tuple(window_g),
                                   roll_rad=roll)
    ay_c = run.ay_mps2 if roll is None else roll_correct_ay(run.ay_mps2, roll)
    thr = sis_amplitude_threshold(run.t_s, run.handwheel_rad, ay_c)
    notes = list(cls.notes) + list(reg.notes) + list(run.notes)
    ts = _timeseries(run, (reg.zeroing_start_s, reg.zeroing_end_s))
    rate = ramp_rate(_column(ts, "time"), _column(ts, "handwheel"))
    v = None
    if run.speed_mps is not None:
        check_speed(float(interp_at(run.t_s, run.speed_mps, cls.t_steer_start_s)), "at the start of the ramp")
        v = float(np.mean(run.speed_mps[int(np.searchsorted(run.t_s, cls.t_steer_start_s)):]))
        if abs(v - rules.SIS_SPEED_MPS) > rules.SIS_SPEED_TOLERANCE_MPS:
            notes.append(f"mean speed during the ramp {mps2kph(v):.1f} km/h is outside "
                         f"{_speed_band(rules.SIS_SPEED_MPS, rules.SIS_SPEED_TOLERANCE_MPS)} (S7.6)")
    if reg.direction != cls.direction:
        notes.append(f"the regression's steer direction ({direction_name(reg.direction)}) differs from the "
                     f"classification ({direction_name(cls.direction)})")
    row = SisRow(run_id=None, direction=reg.direction, outcome="ok", max_abs_ay_mps2=float(np.max(np.abs(ay_c))),
                 regression=reg, threshold=thr, t_threshold_s=thr.t_target_s - cls.t_steer_start_s,
                 notes=tuple(notes), steer_rate_rad_s=rate, mean_speed_mps=v, file=run.source)
    return reg, row, ts


#: How ``evaluate`` takes a SwD run's lateral displacement: the regulation's double integral of the
#: lateral acceleration (S7.11.9, as ``run`` does), or the logged lateral-position channel.
DISPLACEMENT_SOURCES = ("integrated", "position")


def judge_swd_run(run, cls, a_rad, nominal_rad, vehicle_mass_kg, regulation, displacement="integrated",
                  commanded_rad=None):
    """One SwD run judged at its amplitude with A = ``a_rad`` [rad].

    ``nominal_rad`` is the series amplitude the run belongs to (:func:`~.classify.match_series`);
    ``commanded_rad`` the amplitude the mapping says was commanded (None: the series amplitude
    is taken as commanded). The run is judged at the commanded amplitude as the multiple of A it
    is on the series (``nominal_rad / a_rad``: whether the responsiveness criterion applies); a
    commanded amplitude other than the series' is noted with the difference.

    ``displacement`` (:data:`DISPLACEMENT_SOURCES`): "integrated" judges the double integral of
    the lateral acceleration (S7.11.9), and a logged lateral position is reported beside it (the
    row's ``displacement_position_m``, corrected for its lateral velocity before the steer, the
    difference noted); "position" judges the position channel (so corrected), or the integral,
    noted, when the run has none.

    A run that spins (heading change after BOS beyond 90 deg, NHTSA's spin-out) is judged FAIL
    with a spin note, also in the rare case that its yaw-rate ratios would pass.

    Returns ``(evaluation, row, timeseries)``: the
    :class:`~ivdc_bench.regulation.swd_criteria.SwdEvaluation`, the :class:`~ivdc_bench.results.tables.SwdRow` (no
    run id or index yet) and the processed channels as judged. Raises
    :class:`~ivdc_bench.errors.DataError` when the run cannot be evaluated
    (:class:`~ivdc_bench.measured.plausibility.ImplausibleData` when its channels, its speed or
    its displacement are not a car's).
    """
    if displacement not in DISPLACEMENT_SOURCES:
        raise ValueError(f"displacement must be one of {DISPLACEMENT_SOURCES}, got {displacement!r}")
    check_run(run)
    use_position = displacement == "position" and run.lateral_position_m is not None
    amplitude = nominal_rad if commanded_rad is None else float(commanded_rad)
    a_judged = a_rad * amplitude / nominal_rad          # the commanded amplitude is the multiple nominal / A
    ev = evaluate_swd(run.t_s, run.handwheel_rad, run.yaw_rate_rad_s, run.ay_mps2, a_rad=a_judged,
                      amplitude_rad=amplitude, lateral_position_m=run.lateral_position_m if use_position else None,
                      vehicle_mass_kg=vehicle_mass_kg, direction=cls.direction_given, roll_rad=_roll_for(run),
                      regulation=regulation)
    check_swd_result(ev)
    ts = _timeseries(run, (ev.zeroing_start_s, ev.zeroing_end_s))
    notes = list(cls.notes) + list(ev.notes) + list(run.notes)
    if commanded_rad is not None and abs(amplitude - nominal_rad) > 1e-9 * nominal_rad:
        notes.append(f"judged at the commanded {amplitude / DEG:.1f} deg as {nominal_rad / a_rad:.3g}A; the series of "
                     f"A = {a_rad / DEG:.1f} deg has {nominal_rad / DEG:.1f} deg there "
                     f"({(amplitude - nominal_rad) / DEG:+.1f} deg)")
    if displacement == "position" and not use_position:
        notes.append("no lateral-position channel: the displacement is the double integral of the lateral "
                     "acceleration (S7.11.9)")
    entry = _entry_speed(run, ev.bos_s, notes)
    check_speed(entry, "at BOS")
    t = _column(ts, "time")
    heading = cumulative_trapezoid(_column(ts, "yaw_rate"), t)
    after = t >= ev.bos_s
    turned = np.abs(heading[after] - interp_at(t, heading, ev.bos_s))
    spin = bool(np.max(turned) > rules.SPINOUT_HEADING_CHANGE_RAD)
    if spin:
        r_max = float(np.max(np.abs(_column(ts, "yaw_rate")[after])))
        notes.append(f"spin-out: the heading turns {np.max(turned) / DEG:.0f} deg after BOS (beyond "
                     f"{rules.SPINOUT_HEADING_CHANGE_RAD / DEG:g} deg, NHTSA's spin-out), |yaw rate| up to "
                     f"{r_max / DEG:.0f} deg/s: judged FAIL")
        if ev.passed:
            ev = replace(ev, passed=False)
    disp_position = None
    if run.lateral_position_m is not None:
        disp_position, v0 = position_displacement(run.t_s, run.lateral_position_m, ev.bos_s, ev.direction,
                                                  (ev.zeroing_start_s, ev.zeroing_end_s))
        if not use_position:
            notes.append(f"displacement by double integration of the lateral acceleration (S7.11.9); the "
                         f"lateral-position channel gives {disp_position:.3f} m (less its lateral velocity before "
                         f"the steer, {v0:+.3f} m/s, times {rules.LATERAL_DISPLACEMENT_TIME_S:g} s), "
                         f"{100 * (disp_position - ev.lateral_displacement_m):+.1f} cm")
    row = SwdRow(run_id=None, vehicle="measured", direction=ev.direction, run=None, amplitude_rad=amplitude,
                 a_rad=a_rad, controller_actuates=None, outcome="spin-out" if spin else "ok", event_time_s=None,
                 evaluation=ev, displacement_position_m=disp_position, final_heading_rad=float(heading[-1]),
                 notes=tuple(notes), mean_speed_mps=None if run.speed_mps is None else float(np.mean(run.speed_mps)),
                 file=run.source, amplitude_measured_rad=cls.amplitude_measured_rad, entry_speed_mps=entry)
    return ev, row, ts
