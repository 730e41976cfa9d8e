"""Judge one measured run: a SIS run's A, a SwD run's S5.2 criteria, and its channels as judged.

The evaluators are the simulated runs' (:mod:`ivdc_bench.regulation`): S7.11 processing, roll
correction where a roll angle is logged (and the lateral acceleration is not already corrected),
the S7.6.1 regression; each row is the typed row of :mod:`ivdc_bench.tables` that ``run`` builds
too, with the measured-only facts (file, fitted steer rate, mean and entry speed, measured
amplitude). The written time series has the bench's column names (the signal table), plus the
raw logged channels in SI. Every run passes the plausibility checks of
:mod:`ivdc_bench.measured.plausibility` first: data no car made is never judged.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..regulation import rules
from ..regulation.processing import processed_signals, roll_correct_ay
from ..regulation.sis import sis_amplitude_regression, sis_amplitude_threshold
from ..regulation.swd import evaluate_swd, position_displacement
from ..signal_processing import cumulative_trapezoid, interp_at
from ..tables import SisRow, SwdRow, direction_name
from ..units import mps2kph
from .mapping import CHANNEL_SIGNALS, OPTIONAL_CHANNELS
from .plausibility import check_run, check_swd_result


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


def judge_sis_run(run, cls, window_g):
    """A of one SIS run by the regression at 0.3 g (``window_g`` [g]) and by the first crossing.

    Returns ``(regression, row, timeseries)``: the :class:`~ivdc_bench.regulation.sis.SisResult`,
    the :class:`~ivdc_bench.tables.SisRow` (no run id yet) and the processed channels as judged.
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
    t, hw = _column(ts, "time"), np.abs(_column(ts, "handwheel"))
    ramp = (t >= cls.t_steer_start_s + 0.2) & (t <= t[int(np.argmax(hw))])
    rate = float(np.polyfit(t[ramp], hw[ramp], 1)[0]) if ramp.sum() >= 10 else float("nan")
    v = None
    if run.speed_mps is not None:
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


def judge_swd_run(run, cls, a_rad, nominal_rad, vehicle_mass_kg, regulation, displacement="integrated"):
    """One SwD run judged at the series amplitude ``nominal_rad`` with A = ``a_rad`` [rad].

    ``displacement`` (:data:`DISPLACEMENT_SOURCES`): "integrated" judges the double integral of
    the lateral acceleration (S7.11.9), and a logged lateral position is reported beside it (the
    row's ``displacement_true_m``, corrected for its lateral velocity at BOS, the difference
    noted); "position" judges the position channel (so corrected), or the integral, noted, when
    the run has none.

    Returns ``(evaluation, row, timeseries)``: the
    :class:`~ivdc_bench.regulation.swd.SwdEvaluation`, the :class:`~ivdc_bench.tables.SwdRow` (no
    run id or index yet) and the processed channels as judged. Raises
    :class:`~ivdc_bench.errors.DataError` when the run cannot be evaluated
    (:class:`~ivdc_bench.measured.plausibility.ImplausibleData` when its channels or its
    displacement are not a car's).
    """
    if displacement not in DISPLACEMENT_SOURCES:
        raise ValueError(f"displacement must be one of {DISPLACEMENT_SOURCES}, got {displacement!r}")
    check_run(run)
    use_position = displacement == "position" and run.lateral_position_m is not None
    ev = evaluate_swd(run.t_s, run.handwheel_rad, run.yaw_rate_rad_s, run.ay_mps2, a_rad=a_rad,
                      amplitude_rad=nominal_rad, lateral_position_m=run.lateral_position_m if use_position else None,
                      vehicle_mass_kg=vehicle_mass_kg, direction=cls.direction_given, roll_rad=_roll_for(run),
                      regulation=regulation)
    check_swd_result(ev)
    ts = _timeseries(run, (ev.zeroing_start_s, ev.zeroing_end_s))
    notes = list(cls.notes) + list(ev.notes) + list(run.notes)
    if displacement == "position" and not use_position:
        notes.append("no lateral-position channel: the displacement is the double integral of the lateral "
                     "acceleration (S7.11.9)")
    entry = _entry_speed(run, ev.bos_s, notes)
    t = _column(ts, "time")
    heading = cumulative_trapezoid(_column(ts, "yaw_rate"), t)
    after = t >= ev.bos_s
    spin = bool(np.max(np.abs(heading[after] - interp_at(t, heading, ev.bos_s))) > rules.SPINOUT_HEADING_CHANGE_RAD)
    disp_true = None
    if run.lateral_position_m is not None:
        disp_true, v0 = position_displacement(run.t_s, run.lateral_position_m, ev.bos_s, ev.direction)
        if not use_position:
            notes.append(f"displacement by double integration of the lateral acceleration (S7.11.9); the "
                         f"lateral-position channel gives {disp_true:.3f} m (less its lateral velocity at BOS, "
                         f"{v0:+.3f} m/s, times {rules.LATERAL_DISPLACEMENT_TIME_S:g} s), "
                         f"{100 * (disp_true - ev.lateral_displacement_m):+.1f} cm")
    row = SwdRow(run_id=None, vehicle="measured", direction=ev.direction, run=None, amplitude_rad=nominal_rad,
                 a_rad=a_rad, controller_actuates=None, outcome="spin-out" if spin else "ok", event_time_s=None,
                 evaluation=ev, displacement_true_m=disp_true, final_heading_rad=float(heading[-1]),
                 notes=tuple(notes), mean_speed_mps=None if run.speed_mps is None else float(np.mean(run.speed_mps)),
                 file=run.source, amplitude_measured_rad=cls.amplitude_measured_rad, entry_speed_mps=entry)
    return ev, row, ts
