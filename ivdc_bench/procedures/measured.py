"""Judge measured data: SIS and SwD runs read from track logs, the results a simulated run writes.

``evaluate_logs`` is the lab procedure on recorded data:

1. read every file (:mod:`ivdc_bench.logs`: CSV through a mapping, ASAM MDF 3/4, the bench's own
   time series); a file that cannot be read is listed with the problem, the others go on;
2. classify each run, SIS or SwD, its initial steer direction and amplitude, from the handwheel
   signal (a one-sided ramp is a SIS, two opposite lobes of similar size a SwD; amplitude = the
   largest handwheel excursion, direction = the first large one), unless the mapping's ``runs``
   say so (``classify_run``);
3. SIS -> A: each run by the S7.6.1 regression at 0.3 g (fit window configurable), the final A
   as the mean of the runs' |A| rounded to 0.1 deg; or A given (``a_deg``);
4. each SwD run: its amplitude must be on the series of A (1.5A, 2.0A, ... to max(6.5A, 270 deg),
   the 300 deg cap; ``match_series``), else it is listed as "not in the series" and not judged;
   judged by :func:`ivdc_bench.regulation.swd.evaluate_swd` (S7.11 processing, roll
   correction where a roll angle is logged, S5.2 criteria of the chosen regulation);
5. the verdict per series (direction) and overall (every judged run passes), written in the
   layout of :func:`ivdc_bench.bench.run_bench`: ``manifest.json``, ``tables/sis.csv``,
   ``tables/swd.csv`` (the columns of :mod:`ivdc_bench.procedures.swd`, vehicle "measured"),
   ``tables/files.csv`` (every input file, its kind, status and message),
   ``timeseries/{sis,swd}/<run_id>.csv`` (the processed channels, bench SI names), then
   ``summary.json`` last and the report.

Nothing is dropped silently: every file given is a row of the files table with status
``judged``, ``error`` or ``not in the series`` and a message.

Decisions where the regulation is silent (documented, noted per run):

- Amplitude on the series: within ``max(AMPLITUDE_MATCH_ATOL_DEG, AMPLITUDE_MATCH_RTOL x
  amplitude)`` of a series amplitude and no farther than ``AMPLITUDE_MATCH_MAX_STEP_FRACTION``
  of the 0.5A step; the run is then judged at the series (commanded) amplitude, which decides
  whether the responsiveness criterion (>= 5A) applies.
- Sign convention: the handwheel angle and the yaw rate and lateral acceleration must correlate
  positively while steering (ISO 8855, left turn positive); a negative correlation is an error
  pointing to ``invert`` in the mapping, rather than a silently wrong verdict.
- The verdict covers the runs judged; a series that misses amplitudes is stated in the summary
  and the verdict text (a homologation needs the complete series), and so are files not judged.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.integrate import cumulative_trapezoid

from .. import results
from ..errors import ConfigError, DataError
from ..logs import LOG_SUFFIXES, LogDataError, LogMapping, expand_inputs, load_mapping, read_log
from ..provenance import Manifest
from ..regulation import rules
from ..regulation.processing import check_sample_rate, filter_channels, processed_signals, roll_correct_ay
from ..regulation.rules import regulation_rules, swd_amplitude_series
from ..regulation.sis import final_sis_amplitude, sis_amplitude_regression, sis_amplitude_threshold
from ..regulation.swd import evaluate_swd
from ..signal_processing import interp_at, is_uniform, resample_uniform, sample_rate
from ..tables import SisRow, SwdRow, table_verdict
from ..units import DEG, mps2kph

STATUS_JUDGED, STATUS_ERROR, STATUS_NOT_IN_SERIES = "judged", "error", "not in the series"
#: Absolute tolerance of a run's amplitude against the series [deg] (our choice).
AMPLITUDE_MATCH_ATOL_DEG = 1.0
#: Relative tolerance of a run's amplitude against the series [-] (our choice).
AMPLITUDE_MATCH_RTOL = 0.02
#: Largest distance to a series amplitude, as a fraction of the 0.5A step [-] (our choice).
AMPLITUDE_MATCH_MAX_STEP_FRACTION = 0.25
#: A second lobe at least this fraction of the first makes a record a SwD (our choice).
SWD_MIN_LOBE_RATIO = 0.5
#: Correlation below which a channel is taken as inverted against the handwheel [-].
SIGN_CORRELATION_LIMIT = -0.3
DEFAULT_OUT_DIR = Path("reports") / "measured"


@dataclass(frozen=True)
class Classification:
    """What a run is: ``kind`` "sis" | "swd", ``direction`` +1 (ccw) / -1 (cw) (``direction_given``
    when the mapping says it), the measured amplitude (largest handwheel excursion from the
    initial value) [rad], the commanded one when the mapping gives it, where the kind came
    from, the steer start [s], notes."""

    kind: str
    direction: int
    amplitude_measured_rad: float
    amplitude_given_rad: float | None
    source: str
    t_steer_start_s: float
    notes: tuple = ()
    direction_given: int | None = None


class NotInSeries(DataError):
    """A SwD run's amplitude is not one of the series of A."""


def _dir_name(d):
    return "ccw" if d > 0 else "cw"


def _uniform(t, *xs):
    """``(t, xs)`` on a uniform time base (resampled at 1 / median interval if irregular)."""
    if is_uniform(t):
        return t, xs
    t_u, stacked = resample_uniform(t, np.stack(xs), sample_rate(t))
    return t_u, tuple(stacked)


# --- classification ----------------------------------------------------------------------------
def classify_run(run, spec=None):
    """Classify a :class:`ivdc_bench.logs.LoggedRun` from its handwheel signal.

    The handwheel is filtered as S7.11.1 asks (10 Hz) and referred to its initial value (the
    median of the first ``PRE_STEER_REFERENCE_S``). Two opposite lobes, the smaller at least
    ``SWD_MIN_LOBE_RATIO`` of the larger: a SwD, else a SIS ramp. Direction: the sign of the
    first excursion beyond half the largest (SwD) or of the larger lobe (SIS). ``spec`` (a
    mapping ``runs`` entry) overrides kind, direction and the SwD amplitude; a disagreement with
    the signal is noted.
    """
    t, (hw,) = _uniform(run.t_s, run.handwheel_rad)
    fs = sample_rate(t)
    check_sample_rate(fs)
    hw_f = filter_channels(fs, hw)[0]
    n_ref = max(int(np.searchsorted(t, t[0] + rules.PRE_STEER_REFERENCE_S)), 1)
    dev = hw_f - float(np.median(hw_f[:n_ref]))
    pos, neg = float(np.max(dev)), float(-np.min(dev))
    big = max(pos, neg)
    if big < rules.BOS_HANDWHEEL_RAD:
        raise DataError(f"no steer in the record: the handwheel stays within {big / DEG:.2f} deg of its initial "
                        f"value (a SIS or SwD steers well beyond {rules.BOS_HANDWHEEL_RAD / DEG:g} deg)")
    kind = "swd" if min(pos, neg) >= SWD_MIN_LOBE_RATIO * big else "sis"
    if kind == "swd":
        i_big = int(np.argmax(np.abs(dev) >= 0.5 * big))
        direction = 1 if dev[i_big] > 0 else -1
    else:
        direction = 1 if pos >= neg else -1
    out = np.abs(dev) > rules.PRE_STEER_BAND_RAD
    t_start = float(t[int(np.argmax(out))])
    notes, source, given, d_given = [], "inferred from the handwheel signal", None, None
    if spec is not None:
        if spec.kind is not None:
            if spec.kind != kind:
                notes.append(f"the mapping says {spec.kind.upper()}, the handwheel signal looks like a "
                             f"{kind.upper()}: the mapping's kind is used")
            kind, source = spec.kind, f"mapping ({spec.file})"
        if spec.direction is not None:
            d = 1 if spec.direction == "ccw" else -1
            if d != direction:
                notes.append(f"the mapping says {spec.direction}, the handwheel's first steer is "
                             f"{_dir_name(direction)}: the mapping's direction is used")
            direction = d_given = d
        if spec.amplitude_deg is not None:
            given = spec.amplitude_deg * DEG
            if abs(given - big) > _tolerance(given, None):
                notes.append(f"commanded amplitude {spec.amplitude_deg:g} deg (mapping); the record's largest "
                             f"handwheel excursion is {big / DEG:.1f} deg")
    return Classification(kind=kind, direction=direction, amplitude_measured_rad=big, amplitude_given_rad=given,
                          source=source, t_steer_start_s=t_start, notes=tuple(notes), direction_given=d_given)


def _tolerance(amplitude_rad, a_rad):
    tol = max(AMPLITUDE_MATCH_ATOL_DEG * DEG, AMPLITUDE_MATCH_RTOL * abs(amplitude_rad))
    if a_rad is not None:
        tol = min(tol, AMPLITUDE_MATCH_MAX_STEP_FRACTION * rules.SWD_AMPLITUDE_STEP_FACTOR * a_rad)
    return tol


def match_series(amplitude_rad, a_rad):
    """The series amplitude [rad] and its 1-based index a SwD run belongs to (S7.9.3, S7.9.4).

    Raises
    ------
    NotInSeries
        If the amplitude is not within tolerance of one of ``swd_amplitude_series(a_rad)``
        (module docstring), e.g. above the 300 deg cap.
    """
    series = swd_amplitude_series(a_rad)
    amp = abs(float(amplitude_rad))
    i = int(np.argmin(np.abs(series - amp)))
    nearest = float(series[i])
    tol = _tolerance(nearest, a_rad)
    if abs(amp - nearest) <= tol:
        return nearest, i + 1
    a_deg = a_rad / DEG
    if amp > rules.SWD_AMPLITUDE_CAP_RAD + tol:
        raise NotInSeries(f"amplitude {amp / DEG:.1f} deg exceeds the {rules.SWD_AMPLITUDE_CAP_RAD / DEG:g} deg cap "
                          "of the series (S7.9.4): not in the series, not judged")
    raise NotInSeries(
        f"amplitude {amp / DEG:.1f} deg is not in the series of A = {a_deg:.1f} deg (1.5A = {series[0] / DEG:.1f}, "
        f"2.0A, ... {series[-1] / DEG:.1f} deg; S7.9.3, S7.9.4): the nearest is {nearest / DEG:.1f} deg "
        f"({nearest / a_rad:.3g}A), {abs(amp - nearest) / DEG:.1f} deg away (tolerance {tol / DEG:.2g} deg); not judged")


def _sign_check(run, kind, direction, t_start):
    """LogDataError if yaw rate or lateral acceleration is inverted against the handwheel."""
    t = run.t_s
    n_ref = max(int(np.searchsorted(t, t[0] + rules.PRE_STEER_REFERENCE_S)), 1)
    hw = run.handwheel_rad - np.median(run.handwheel_rad[:n_ref])
    i0 = int(np.searchsorted(t, t_start))
    end = t.size
    if kind == "swd":
        back = np.flatnonzero(direction * hw[i0:] < -rules.BOS_HANDWHEEL_RAD)
        end = i0 + int(back[0]) if back.size else t.size
    if end - i0 < 10:
        return
    h = hw[i0:end]
    for name, x, key in (("yaw rate", run.yaw_rate_rad_s, "yaw_rate"),
                         ("lateral acceleration", run.ay_mps2, "lateral_acceleration")):
        y = x[i0:end] - np.median(x[:n_ref])
        den = float(np.sqrt(np.sum(h * h) * np.sum(y * y)))
        if den <= 0.0:
            continue
        c = float(np.sum(h * y) / den)
        if c < SIGN_CORRELATION_LIMIT:
            raise LogDataError(run.source, f"the {name} is opposite in sign to the handwheel angle while steering "
                                           f"(correlation {c:.2f}): the bench uses ISO 8855 axes (left turn "
                                           f"positive); set channels.{key}.invert: true if the logger uses SAE axes")


# --- per-run evaluation ----------------------------------------------------------------------------
def _roll_for(run):
    return run.roll_rad if (run.roll_rad is not None and not run.ay_roll_corrected) else None


def _timeseries(run, zeroing_s):
    """The processed channels (as judged) on the uniform time base, plus the raw ones in SI."""
    proc = processed_signals(run.t_s, run.handwheel_rad, run.yaw_rate_rad_s, run.ay_mps2,
                                zeroing_s=zeroing_s, roll_rad=_roll_for(run))
    t = proc["time_s"]
    cols = dict(proc)
    for name, x in (("roll_rad", run.roll_rad), ("vx_mps", run.speed_mps), ("y_m", run.lateral_position_m),
                    ("handwheel_raw_rad", run.handwheel_rad), ("yaw_rate_raw_rad_s", run.yaw_rate_rad_s),
                    ("ay_raw_mps2", run.ay_mps2)):
        if x is not None:
            cols[name] = np.interp(t, run.t_s, x)
    return pd.DataFrame(cols)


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


def _evaluate_sis(run, cls, window_g):
    roll = _roll_for(run)
    reg = sis_amplitude_regression(run.t_s, run.handwheel_rad, run.ay_mps2, window_g=tuple(window_g),
                                      roll_rad=roll)
    ay_c = run.ay_mps2 if roll is None else roll_correct_ay(run.ay_mps2, roll)
    thr = sis_amplitude_threshold(run.t_s, run.handwheel_rad, ay_c)
    notes = list(cls.notes) + list(reg.notes) + list(run.notes)
    ts = _timeseries(run, (reg.zeroing_start_s, reg.zeroing_end_s))
    t, hw = ts["time_s"].to_numpy(), np.abs(ts["handwheel_rad"].to_numpy())
    ramp = (t >= cls.t_steer_start_s + 0.2) & (t <= t[int(np.argmax(hw))])
    rate = float(np.polyfit(t[ramp], hw[ramp], 1)[0]) if ramp.sum() >= 10 else float("nan")
    v = None
    if run.speed_mps is not None:
        v = float(np.mean(run.speed_mps[int(np.searchsorted(run.t_s, cls.t_steer_start_s)):]))
        if abs(v - rules.SIS_SPEED_MPS) > rules.SIS_SPEED_TOLERANCE_MPS:
            notes.append(f"mean speed during the ramp {mps2kph(v):.1f} km/h is outside {_speed_band(rules.SIS_SPEED_MPS, rules.SIS_SPEED_TOLERANCE_MPS)} (S7.6)")
    if reg.direction != cls.direction:
        notes.append(f"the regression's steer direction ({_dir_name(reg.direction)}) differs from the "
                     f"classification ({_dir_name(cls.direction)})")
    row = SisRow(run_id=None, direction=reg.direction, outcome="ok", max_abs_ay_mps2=float(np.max(np.abs(ay_c))),
                 regression=reg, threshold=thr, t_threshold_s=thr.t_target_s - cls.t_steer_start_s,
                 notes=tuple(notes), steer_rate_rad_s=rate, mean_speed_mps=v, file=run.source)
    return reg, row, ts


def _evaluate_swd(run, cls, a_rad, nominal_rad, vehicle_mass_kg, regulation, direction_given):
    ev = evaluate_swd(run.t_s, run.handwheel_rad, run.yaw_rate_rad_s, run.ay_mps2, a_rad=a_rad,
                         amplitude_rad=nominal_rad, lateral_position_m=run.lateral_position_m,
                         vehicle_mass_kg=vehicle_mass_kg, direction=direction_given, roll_rad=_roll_for(run),
                         regulation=regulation)
    ts = _timeseries(run, (ev.zeroing_start_s, ev.zeroing_end_s))
    notes = list(cls.notes) + list(ev.notes) + list(run.notes)
    entry = _entry_speed(run, ev.bos_s, notes)
    t = ts["time_s"].to_numpy()
    heading = cumulative_trapezoid(ts["yaw_rate_rad_s"].to_numpy(), t, initial=0.0)
    after = t >= ev.bos_s
    spin = bool(np.max(np.abs(heading[after] - interp_at(t, heading, ev.bos_s))) > rules.SPINOUT_HEADING_CHANGE_RAD)
    disp_true = None
    if run.lateral_position_m is not None:
        y = run.lateral_position_m
        disp_true = float(ev.direction * (interp_at(run.t_s, y, ev.bos_s + rules.LATERAL_DISPLACEMENT_TIME_S)
                                          - interp_at(run.t_s, y, ev.bos_s)))
    row = SwdRow(run_id=None, vehicle="measured", direction=ev.direction, run=None, amplitude_rad=nominal_rad,
                 a_rad=a_rad, controller_actuates=None, outcome="spin-out" if spin else "ok", event_time_s=None,
                 evaluation=ev, displacement_true_m=disp_true, final_heading_rad=float(heading[-1]),
                 notes=tuple(notes), mean_speed_mps=None if run.speed_mps is None else float(np.mean(run.speed_mps)),
                 file=run.source, amplitude_measured_rad=cls.amplitude_measured_rad, entry_speed_mps=entry)
    return ev, row, ts


# --- the whole evaluation -----------------------------------------------------------------------
def _run_id(path, taken):
    base = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(path).stem).strip("_") or "run"
    rid, k = base, 2
    while rid in taken:
        rid, k = f"{base}_{k}", k + 1
    taken.add(rid)
    return rid


def _check_args(regulation, fit_window_g, a_deg, vehicle_mass_kg):
    problems = []
    if regulation not in rules.REGULATIONS:
        problems.append(("--regulation", "", f"unknown regulation {regulation!r}: one of {', '.join(rules.REGULATIONS)}"))
    lo, hi = (float(v) for v in fit_window_g)
    if not (0.0 <= lo < rules.SIS_TARGET_G < hi):
        problems.append(("--fit-window-g", "", f"the fit window [{lo:g}, {hi:g}] g must satisfy 0 <= low < "
                                               f"{rules.SIS_TARGET_G:g} < high"))
    if a_deg is not None and not (np.isfinite(a_deg) and 0.0 < a_deg):
        problems.append(("--a-deg", "", f"A must be a positive angle, got {a_deg!r}"))
    if vehicle_mass_kg is not None and not (np.isfinite(vehicle_mass_kg) and vehicle_mass_kg > 0.0):
        problems.append(("--mass-kg", "", f"the vehicle mass must be > 0 kg, got {vehicle_mass_kg!r}"))
    if problems:
        raise ConfigError(problems)


def evaluate_logs(paths, mapping=None, regulation="fmvss126", vehicle_mass_kg=None,
                  fit_window_g=rules.SIS_REGRESSION_WINDOW_G, out_dir=DEFAULT_OUT_DIR, *, a_deg=None,
                  render_report=True, progress=None):
    """Evaluate measured SIS and SwD runs and write the results like a simulated run.

    Parameters
    ----------
    paths : iterable of path-like
        Log files (CSV, MDF 3/4, the bench's time series) or directories of them.
    mapping : LogMapping, path-like or None
        The column mapping (a YAML file or a validated :class:`ivdc_bench.logs.LogMapping`);
        None reads the bench's own time series only.
    regulation : {"fmvss126", "unece-r13h"}
        The criteria judged against (``ivdc_bench.regulation.rules.REGULATIONS``).
    vehicle_mass_kg : float, optional
        GVWR (FMVSS 126) or maximum mass (UN R13-H) [kg]; default the mapping's
        ``vehicle_mass_kg``; neither: the 1.83 m limit, noted.
    fit_window_g : (float, float)
        SIS regression window on |lateral acceleration| [g].
    out_dir : path-like
        Results directory (the layout of ``bench.run_bench``).
    a_deg : float, optional
        A [deg] to use instead of the SIS runs' (which are still evaluated and reported).
    render_report : bool
        Render ``report.html`` (``ivdc_bench.report.render.write_report``).
    progress : callable(name, fraction), optional
        Progress callback, as in ``bench.run_bench``.

    Returns
    -------
    dict
        The summary (also ``out_dir/summary.json``).

    Raises
    ------
    ConfigError
        An invalid mapping or argument, or no input files; nothing is written.
    """
    if isinstance(paths, (str, Path)):
        paths = [paths]
    mapping_source = None
    if mapping is not None and not isinstance(mapping, LogMapping):
        mapping_source = str(mapping)
        mapping = load_mapping(mapping)
    if vehicle_mass_kg is None and mapping is not None:
        vehicle_mass_kg = mapping.vehicle_mass_kg
    _check_args(regulation, fit_window_g, a_deg, vehicle_mass_kg)
    criteria = regulation_rules(regulation)
    files = expand_inputs(paths)
    if not files:
        raise ConfigError([(", ".join(str(p) for p in paths) or "DATA", "",
                            f"no log files to evaluate ({', '.join(LOG_SUFFIXES)})")])

    run_dir = Path(out_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / results.SUMMARY).unlink(missing_ok=True)
    manifest = Manifest(run_dir, {
        "source": "measured", "inputs": [str(f) for f in files],
        "mapping_source": mapping_source, "mapping": None if mapping is None else mapping.model_dump(),
        "regulation": criteria.key, "vehicle_mass_kg": vehicle_mass_kg, "a_deg_given": a_deg,
        "fit_window_g": [float(v) for v in fit_window_g], "dt_s": None, "output_rate_hz": None,
    }, optional_packages=("asammdf",))

    def tick(name, f):
        if progress:
            progress(name, f)

    # 1-2. read and classify
    entries, runs, taken = [], {}, set()
    for i, path in enumerate(files):
        tick("read", i / len(files))
        e = {"file": str(path), "format": None, "kind": None, "kind_source": None, "direction": None,
             "amplitude_measured_deg": None, "amplitude_deg": None, "run_id": None, "status": STATUS_ERROR,
             "passed": None, "a_deg": None, "message": "", "notes": ""}
        entries.append(e)
        try:
            run = read_log(path, mapping)
            e["format"] = run.format
            spec = mapping.run_spec(path) if mapping is not None else None
            cls = classify_run(run, spec)
            e.update(kind=cls.kind, kind_source=cls.source, direction=_dir_name(cls.direction),
                     amplitude_measured_deg=cls.amplitude_measured_rad / DEG,
                     amplitude_deg=None if cls.amplitude_given_rad is None else cls.amplitude_given_rad / DEG)
            _sign_check(run, cls.kind, cls.direction, cls.t_steer_start_s)
        except LogDataError as exc:
            e["message"] = exc.problem
            continue
        except DataError as exc:
            e["message"] = str(exc)
            continue
        e["run_id"] = _run_id(path, taken)
        runs[e["file"]] = (run, cls)
    tick("read", 1.0)

    # 3. SIS -> A
    t0 = time.perf_counter()
    sis_rows, sis_results, notes = [], [], []
    for e in entries:
        if e["file"] not in runs or e["kind"] != "sis":
            continue
        run, cls = runs[e["file"]]
        try:
            reg, typed, ts = _evaluate_sis(run, cls, fit_window_g)
        except DataError as exc:
            hint = "".join(f" ({n})" for n in cls.notes)
            e.update(status=STATUS_ERROR, message=f"SIS not evaluable: {exc}{hint}", run_id=None)
            continue
        row = replace(typed, run_id=e["run_id"], file=e["file"]).table_row()
        sis_rows.append(row)
        sis_results.append(reg)
        results.write_timeseries(run_dir, "sis", e["run_id"], ts)
        e.update(status=STATUS_JUDGED, a_deg=reg.a_abs_rad / DEG, direction=row["direction"],
                 message=f"SIS: A = {reg.a_abs_rad / DEG:.1f} deg at {rules.SIS_TARGET_G:g} g", notes=row["notes"])
    summary_sis = None
    a_from_sis = final_sis_amplitude(sis_results) / DEG if sis_results else None
    if sis_rows:
        n_ccw = sum(r["direction"] == "ccw" for r in sis_rows)
        n_cw = len(sis_rows) - n_ccw
        if (n_ccw, n_cw) != (rules.SIS_RUNS_PER_DIRECTION, rules.SIS_RUNS_PER_DIRECTION):
            notes.append(f"S7.6.1 averages six SIS runs (three per direction); A is from {len(sis_rows)} "
                         f"({n_ccw} ccw, {n_cw} cw)")
        thr = [r["a_threshold_deg"] for r in sis_rows]
        speeds = [r["mean_speed_kph"] for r in sis_rows if r["mean_speed_kph"] is not None]
        rates = [r["steer_rate_deg_s"] for r in sis_rows if np.isfinite(r["steer_rate_deg_s"])]
        summary_sis = {"a_deg": a_from_sis, "method": "regression", "a_regression_deg": a_from_sis,
                       "a_threshold_deg": float(np.mean(thr)), "a_threshold_first_run_deg": thr[0],
                       "speed_kph": float(np.mean(speeds)) if speeds else None,
                       "steer_rate_deg_s": float(np.mean(rates)) if rates else None, "controller": "as tested",
                       "runs": len(sis_rows), "runs_ccw": n_ccw, "runs_cw": n_cw,
                       "fit_window_g": [float(v) for v in fit_window_g], "source": "measured"}
        results.write_table(run_dir, "sis", sis_rows)
        manifest.procedure_done("sis", t0)
    if a_deg is not None:
        a_used, a_source = float(a_deg), "given"
        if a_from_sis is not None and abs(a_from_sis - a_used) > 0.05:
            notes.append(f"A = {a_used:g} deg as given (--a-deg); the SIS runs give {a_from_sis:.1f} deg")
    elif a_from_sis is not None:
        a_used, a_source = a_from_sis, "sis"
    else:
        a_used, a_source = None, None

    # 4. SwD runs
    t0 = time.perf_counter()
    swd_rows = []
    for e in entries:
        if e["file"] not in runs or e["kind"] != "swd":
            continue
        run, cls = runs[e["file"]]
        if a_used is None:
            e.update(status=STATUS_ERROR, run_id=None,
                     message="not judged: A is unknown (no SIS run could be evaluated and --a-deg was not given)")
            continue
        a_rad = a_used * DEG
        amp = cls.amplitude_given_rad if cls.amplitude_given_rad is not None else cls.amplitude_measured_rad
        try:
            nominal, k = match_series(amp, a_rad)
        except NotInSeries as exc:
            e.update(status=STATUS_NOT_IN_SERIES, message=str(exc), run_id=None)
            continue
        e["amplitude_deg"] = nominal / DEG
        try:
            ev, typed, ts = _evaluate_swd(run, cls, a_rad, nominal, vehicle_mass_kg, criteria.key, cls.direction_given)
        except DataError as exc:
            hint = "".join(f" ({n})" for n in cls.notes)
            e.update(status=STATUS_ERROR, message=f"SwD not evaluable: {exc}{hint}", run_id=None)
            continue
        typed = replace(typed, run_id=e["run_id"], run=k)
        row = typed.table_row()
        swd_rows.append((typed, row))
        results.write_timeseries(run_dir, "swd", e["run_id"], ts)
        e.update(status=STATUS_JUDGED, passed=ev.passed, direction=row["series"],
                 message=(f"SwD {row['series']} {nominal / DEG:.1f} deg ({nominal / a_rad:.3g}A): "
                          f"{'PASS' if ev.passed else 'FAIL'} (ratios {row['ratio_1_pct']:.1f} % / "
                          f"{row['ratio_175_pct']:.1f} %, displacement {ev.lateral_displacement_m:.2f} m)"),
                 notes=row["notes"])
    order = {e["file"]: i for i, e in enumerate(entries)}
    swd_rows.sort(key=lambda tr: (0 if tr[1]["series"] == "ccw" else 1, tr[1]["amplitude_deg"], order[tr[1]["file"]]))
    swd_typed, swd_rows = [t for t, _ in swd_rows], [r for _, r in swd_rows]

    summary = {"name": (mapping.name if mapping is not None and mapping.name else "Measured data"),
               "description": (mapping.description if mapping is not None and mapping.description else
                               f"{criteria.title} evaluation of {len(files)} measured file(s)"),
               "regulation": criteria.key, "source": "measured", "criteria": criteria.to_dict(),
               "vehicle": {"mass_kg": vehicle_mass_kg, "mass_basis": criteria.mass_basis}, "tables": {}, "notes": notes}
    if summary_sis is not None:
        summary["sis"] = summary_sis
        summary["tables"]["sis"] = sis_rows
    if swd_rows:
        results.write_table(run_dir, "swd", swd_rows)
        summary["swd"] = _swd_summary(swd_typed, swd_rows, a_used, a_source, notes)
        summary["tables"]["swd"] = swd_rows
        manifest.procedure_done("swd", t0)
    summary["files"] = entries
    summary["tables"]["files"] = entries
    results.write_table(run_dir, "files", entries)
    summary["verdict"] = _verdict(summary, entries, criteria)
    results.finish(run_dir, manifest.close(), summary)
    if render_report:
        from ..report.render import write_report  # matplotlib and jinja2 only when a report is wanted

        write_report(run_dir)
    return summary


def _swd_summary(typed, rows, a_deg, a_source, notes):
    """Verdicts per series and overall from the typed rows, coverage from the table rows [deg]."""
    series = [float(a) for a in swd_amplitude_series(a_deg * DEG) / DEG]
    by_dir, coverage = {}, {}
    for d in ("ccw", "cw"):
        sel = [r for r in rows if r["series"] == d]
        done = {round(r["amplitude_deg"], 6) for r in sel}
        missing = [a for a in series if round(a, 6) not in done]
        coverage[d] = {"judged_amplitudes_deg": sorted(done), "missing_amplitudes_deg": missing,
                       "complete": not missing}
        if sel:
            by_dir[d] = table_verdict([t for t in typed if t.direction == (1 if d == "ccw" else -1)])
    incomplete = [d for d in ("ccw", "cw") if not coverage[d]["complete"]]
    if incomplete:
        notes.append("incomplete series (a homologation runs every amplitude in both directions, S7.9.2-S7.9.4): "
                     + "; ".join(f"{d} misses {len(coverage[d]['missing_amplitudes_deg'])} of {len(series)}"
                                 for d in incomplete))
    return {"a_deg": a_deg, "a_source": a_source, "amplitudes_deg": series, "verdicts": {"measured": table_verdict(typed)},
            "series_verdicts": by_dir, "coverage": coverage}


def _verdict(summary, entries, criteria):
    n_files = len(entries)
    not_judged = [e for e in entries if e["status"] != STATUS_JUDGED]
    n_sis = sum(e["status"] == STATUS_JUDGED and e["kind"] == "sis" for e in entries)
    extra = f"; {len(not_judged)} of {n_files} files not judged (tables/files.csv)" if not_judged else ""
    swd = summary.get("swd")
    if swd is None:
        usable = n_sis > 0 and not not_judged
        if usable:
            text = (f"no sine-with-dwell run given: A = {summary['sis']['a_deg']:.1f} deg from {n_sis} SIS run(s) "
                    f"({criteria.key})")
        else:
            text = f"NO VERDICT: no sine-with-dwell run could be judged ({criteria.key}){extra}"
        return {"gated": False, "passed": None, "judged_vehicle": "measured", "text": text, "usable": usable,
                "files_not_judged": len(not_judged)}
    v = swd["verdicts"]["measured"]
    passed = bool(v["passed"])
    incomplete = [d for d, c in swd["coverage"].items() if not c["complete"]]
    text = (f"{'PASS' if passed else 'FAIL'}: the measured vehicle {'passes' if passed else 'fails'} "
            f"{v['n_passed']} of {v['n_runs']} sine-with-dwell runs ({criteria.key}){extra}"
            + ("; incomplete series: " + ", ".join(incomplete) if incomplete else ""))
    return {"gated": True, "passed": passed, "judged_vehicle": "measured", "text": text, "usable": True,
            "files_not_judged": len(not_judged)}
