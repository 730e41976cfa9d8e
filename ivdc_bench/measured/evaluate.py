"""Judge measured data: SIS and SwD runs read from track logs, the results a simulated run writes.

``evaluate_logs`` is the lab procedure on recorded data:

1. read every file (:mod:`ivdc_bench.measured.readers`: CSV through a mapping, ASAM MDF 3/4, the
   bench's own time series); a file that cannot be read is listed with the problem, the others
   go on;
2. classify each run, SIS or SwD, its initial steer direction and amplitude, from the handwheel
   signal unless the mapping's ``runs`` say so (:mod:`ivdc_bench.measured.classify`);
3. SIS -> A: each run by the S7.6.1 regression at 0.3 g (fit window configurable), the final A
   as the mean of the runs' |A| rounded to 0.1 deg; or A given (``a_deg``);
4. each SwD run: its amplitude must be on the series of A (1.5A, 2.0A, ... to max(6.5A, 270 deg),
   the 300 deg cap), else it is listed as "not in the series" and not judged; judged by
   :func:`ivdc_bench.regulation.swd_criteria.evaluate_swd` (:mod:`ivdc_bench.measured.judge`);
5. the verdict per series (direction) and overall (every judged run passes), written in the
   layout of :func:`ivdc_bench.bench.run_bench`: ``manifest.json``, ``tables/sis.csv``,
   ``tables/swd.csv`` (the columns of :mod:`ivdc_bench.results.tables`, vehicle "measured"),
   ``tables/files.csv`` (every input file, its kind, status and message),
   ``timeseries/{sis,swd}.parquet`` (the processed channels of every run, bench SI names), then
   ``summary.json`` last and the report.

Nothing is dropped silently: every file given is a row of the files table with status
``judged``, ``error`` or ``not in the series`` and a message. The verdict covers the runs
judged; a series that misses amplitudes is stated in the summary and the verdict text (a
homologation needs the complete series), and so are files not judged.
"""

from __future__ import annotations

import re
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import results
from ..errors import ConfigError, DataError
from ..regulation import rules
from ..regulation.rules import regulation_rules
from ..results.provenance import Manifest
from ..results.tables import AMPLITUDE_DECIMALS_DEG, sis_summary
from ..units import DEG
from .classify import NotInSeries, check_signs, classify_run, direction_name, match_series
from .judge import DISPLACEMENT_SOURCES, judge_sis_run, judge_swd_run
from .log_run import LogDataError
from .mapping import LogMapping, load_mapping
from .plausibility import ImplausibleData, check_alive
from .readers import LOG_SUFFIXES, expand_inputs, read_log
from .set_verdict import (
    DISPLACEMENT_WORDS,
    STATUS_ERROR,
    STATUS_IMPLAUSIBLE,
    STATUS_JUDGED,
    STATUS_NOT_IN_SERIES,
    VEHICLE_ORDER,
    series_summary,
    vehicle_words,
    verdict_of_set,
)

DEFAULT_OUT_DIR = Path("reports") / "measured"
#: The A [deg] ``--a-deg`` accepts: below a degree of handwheel no car reaches 0.3 g (a neutral
#: car at 80 km/h needs about 1 deg of road-wheel angle, some 15 deg of handwheel), and above
#: 200 deg the series' first amplitude, 1.5A, is past the 300 deg cap (S7.9.4). Checked before the
#: series is planned: A = 1e-9 deg would ask for 10^11 amplitudes.
A_DEG_RANGE = (1.0, 200.0)


def _run_id(path, taken):
    base = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(path).stem).strip("_") or "run"
    rid, k = base, 2
    while rid in taken:
        rid, k = f"{base}_{k}", k + 1
    taken.add(rid)
    return rid


def check_args(regulation, fit_window_g, a_deg, vehicle_mass_kg):
    problems = []
    if regulation not in rules.REGULATION_NAMES:
        problems.append(("--regulation", "",
                         f"unknown regulation {regulation!r}: one of {', '.join(rules.REGULATION_NAMES)}"))
    lo, hi = (float(v) for v in fit_window_g)
    if not (0.0 <= lo < rules.SIS_TARGET_G < hi):
        problems.append(("--fit-window-g", "", f"the fit window [{lo:g}, {hi:g}] g must satisfy 0 <= low < "
                                               f"{rules.SIS_TARGET_G:g} < high"))
    if a_deg is not None and not (np.isfinite(a_deg) and A_DEG_RANGE[0] <= a_deg <= A_DEG_RANGE[1]):
        problems.append(("--a-deg", "", f"A must be between {A_DEG_RANGE[0]:g} and {A_DEG_RANGE[1]:g} deg (no car "
                                        f"reaches 0.3 g below; 1.5A above is past the 300 deg cap), got {a_deg!r}"))
    if vehicle_mass_kg is not None and not (np.isfinite(vehicle_mass_kg) and vehicle_mass_kg > 0.0):
        problems.append(("--mass-kg", "", f"the vehicle mass must be > 0 kg, got {vehicle_mass_kg!r}"))
    if problems:
        raise ConfigError(problems)


def evaluate_logs(paths, mapping=None, regulation="fmvss126", vehicle_mass_kg=None,
                  fit_window_g=rules.SIS_REGRESSION_WINDOW_G, out_dir=DEFAULT_OUT_DIR, *, a_deg=None,
                  render_report=True, progress=None, displacement="integrated"):
    """Evaluate measured SIS and SwD runs and write the results like a simulated run.

    Parameters
    ----------
    paths : iterable of path-like
        Log files (CSV, MDF 3/4, the bench's time series) or directories of them.
    mapping : LogMapping, path-like or None
        The column mapping (a YAML file or a validated
        :class:`ivdc_bench.measured.mapping.LogMapping`); None reads the bench's own time series
        only.
    regulation : {"fmvss126", "unece-r140"} ("unece-r13h" an alias of "unece-r140")
        The criteria judged against (``ivdc_bench.regulation.rules.REGULATIONS``).
    vehicle_mass_kg : float, optional
        GVWR (FMVSS 126) or maximum mass (UN R140) [kg]; default the mapping's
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
    displacement : {"integrated", "position"}
        The SwD displacement judged: the double integral of the lateral acceleration (S7.11.9,
        as ``run`` judges), or a logged lateral-position channel (corrected for its lateral
        velocity at BOS); the other is reported beside it (``judge.judge_swd_run``).

    Returns
    -------
    dict
        The summary (also ``out_dir/summary.json``).

    Raises
    ------
    ConfigError
        An invalid mapping or argument, or no input files; nothing is written.
    """
    mapping_source = None if mapping is None or isinstance(mapping, LogMapping) else str(mapping)
    if mapping_source is not None:
        mapping = load_mapping(mapping)
    if vehicle_mass_kg is None and mapping is not None:
        vehicle_mass_kg = mapping.vehicle_mass_kg
    check_args(regulation, fit_window_g, a_deg, vehicle_mass_kg)
    if displacement not in DISPLACEMENT_SOURCES:
        raise ConfigError([("--displacement", "", f"must be one of {', '.join(DISPLACEMENT_SOURCES)}, "
                                                  f"got {displacement!r}")])
    criteria = regulation_rules(regulation)
    files = input_files(paths)
    target = Path(out_dir)
    with results.StagedRun(target) as stage:
        summary = _evaluate_staged(files, mapping, mapping_source, criteria, vehicle_mass_kg, fit_window_g, a_deg,
                                   stage, progress, displacement)
        if render_report:
            from ..report.render import write_report  # matplotlib and jinja2 only when a report is wanted

            write_report(stage, shown_as=target)
    return summary


def _evaluate_staged(files, mapping, mapping_source, criteria, vehicle_mass_kg, fit_window_g, a_deg, run_dir,
                     progress, displacement="integrated"):
    """Steps 1-5 of :func:`evaluate_logs`, written into the staging directory ``run_dir``."""
    manifest, summary, entries = judge_set(files, mapping, mapping_source, criteria, vehicle_mass_kg, fit_window_g,
                                           a_deg, run_dir, progress, displacement)
    summary["verdict"] = verdict_of_set(summary, entries, criteria)
    results.finish(run_dir, manifest.close(), summary)
    return summary


def judge_set(files, mapping, mapping_source, criteria, vehicle_mass_kg, fit_window_g, a_deg, run_dir, progress,
              displacement="integrated", judged=None, source="measured", facts=None):
    """Steps 1-4 of :func:`evaluate_logs` into ``run_dir``: every file read and classified, the SIS
    runs judged and A chosen, the SwD runs judged; their tables and time series written. Returns
    ``(manifest, summary, entries)``: the open manifest, the summary without a verdict, the files
    table's rows. ``judged`` (a dict, optional) receives per file judged ``{"run", "cls", "kind",
    "ts", "evaluation", "a_judged_rad"}`` (the logged run, its classification, the processed
    channels, the SIS regression or SwD evaluation, the A a SwD run was judged with);
    ``source`` and ``facts`` go into the manifest (``ivdc-bench validate-model``)."""
    manifest = _start(run_dir, {
        "source": source, "inputs": [str(f) for f in files],
        "mapping_source": mapping_source, "mapping": None if mapping is None else mapping.model_dump(),
        "regulation": criteria.key, "vehicle_mass_kg": vehicle_mass_kg, "a_deg_given": a_deg,
        "fit_window_g": [float(v) for v in fit_window_g], "displacement": displacement, "dt_s": None,
        "output_rate_hz": None, **(facts or {}),
    })
    entries, runs = _read_files(files, mapping, progress)
    notes = []
    t0 = time.perf_counter()
    summary_sis, sis_rows = _judge_sis(entries, runs, fit_window_g, run_dir, notes, judged)
    if summary_sis is not None:
        manifest.procedure_done("sis", t0)
    a_used, a_source = _choose_a(a_deg, None if summary_sis is None else summary_sis["a_deg"], notes)
    t0 = time.perf_counter()
    swd_typed, swd_rows = _judge_swd(entries, runs, a_used, vehicle_mass_kg, criteria, run_dir, displacement, judged)

    summary = _summary_head(mapping, criteria, len(files), vehicle_mass_kg, notes)
    if summary_sis is not None:
        summary["sis"] = summary_sis
        summary["tables"]["sis"] = sis_rows
    if swd_rows:
        results.write_table(run_dir, "swd", swd_rows)
        summary["swd"] = series_summary(swd_typed, swd_rows, a_used, a_source, notes)
        summary["tables"]["swd"] = swd_rows
        manifest.procedure_done("swd", t0)
    summary["files"] = entries
    summary["tables"]["files"] = entries
    results.write_table(run_dir, "files", entries)
    return manifest, summary, entries


def input_files(paths):
    """The log files of ``paths`` (:func:`~ivdc_bench.measured.readers.expand_inputs`); ConfigError if none."""
    paths = [paths] if isinstance(paths, (str, Path)) else list(paths)
    files = expand_inputs(paths)
    if not files:
        raise ConfigError([(", ".join(str(p) for p in paths) or "DATA", "",
                            f"no log files to evaluate ({', '.join(LOG_SUFFIXES)})")])
    return files


def _start(run_dir, facts):
    """Open the manifest (status running) of the fresh staging directory ``run_dir``."""
    return Manifest(run_dir, facts, optional_packages=("asammdf",))


def _summary_head(mapping, criteria, n_files, vehicle_mass_kg, notes):
    """The summary's name, description, regulation and vehicle; tables and notes to be filled."""
    return {"name": (mapping.name if mapping is not None and mapping.name else "Measured data"),
            "description": (mapping.description if mapping is not None and mapping.description else
                            f"{criteria.title} evaluation of {n_files} measured file(s)"),
            "regulation": criteria.key, "source": "measured", "criteria": criteria.to_dict(),
            "vehicle": {"mass_kg": vehicle_mass_kg, "mass_basis": criteria.mass_basis}, "tables": {},
            "notes": notes}


def _read_files(files, mapping, progress):
    """Read and classify every file: one entry per file (the files table) and, per file read,
    ``(run, classification)``."""
    entries, runs, taken = [], {}, set()
    for i, path in enumerate(files):
        if progress:
            progress("read", i / len(files))
        e = {"file": str(path), "format": None, "layout": None, "vehicle": None, "vehicle_mass_kg": None,
             "kind": None, "kind_source": None, "direction": None,
             "amplitude_measured_deg": None, "amplitude_deg": None, "run_id": None, "status": STATUS_ERROR,
             "passed": None, "a_deg": None, "message": "", "notes": ""}
        entries.append(e)
        try:
            spec = mapping.run_spec(path) if mapping is not None else None
            if spec is not None:
                e.update(vehicle=spec.vehicle, vehicle_mass_kg=spec.vehicle_mass_kg)
            else:
                e["vehicle"] = "measured"
            run, e["layout"] = _read_with_layouts(path, mapping)
            e["format"] = run.format
            check_alive(run)
            cls = classify_run(run, spec)
            e.update(kind=cls.kind, kind_source=cls.source, direction=direction_name(cls.direction),
                     amplitude_measured_deg=_deg(cls.amplitude_measured_rad),
                     amplitude_deg=_deg(cls.amplitude_given_rad))
            check_signs(run, cls.kind, cls.direction, cls.t_steer_start_s)
        except LogDataError as exc:
            e["message"] = exc.problem
            continue
        except ImplausibleData as exc:
            e.update(status=STATUS_IMPLAUSIBLE, message=str(exc))      # the status says "implausible"
            continue
        except DataError as exc:
            e["message"] = str(exc)
            continue
        except Exception as exc:  # noqa: BLE001 - one file's failure never stops the others
            e["message"] = f"cannot be evaluated: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
            continue
        e["run_id"] = _run_id(path, taken)
        runs[e["file"]] = (run, cls)
    if progress:
        progress("read", 1.0)
    return entries, runs


def _read_with_layouts(path, mapping):
    """Read ``path`` with the first of the mapping's layouts that fits it
    (:meth:`~ivdc_bench.measured.mapping.LogMapping.candidates`): ``(run, layout name)``. When
    none fits, the LogDataError names every layout tried and why it did not fit."""
    if mapping is None:
        return read_log(path, None), None
    candidates = mapping.candidates(path)
    if not candidates:
        raise LogDataError(path, "no layout of the mapping is for this file (its file patterns do not match)")
    fitted, missed = [], []
    for name, single in candidates:
        try:
            return read_log(path, single), name
        except LogDataError as exc:
            if len(candidates) == 1 and name is None:
                raise                                   # the single-layout mapping: its own message
            (missed if exc.missing_column else fitted).append(f"{name or 'channels'}: {exc.problem}")
    if fitted:      # a layout whose columns all matched: its problem is the file's, the others' misses after it
        others = f" (other layouts: {'; '.join(missed)})" if missed else ""
        raise LogDataError(path, f"read with layout {'; '.join(fitted)}{others}")
    raise LogDataError(path, "no layout of the mapping fits: " + "; ".join(missed))


def _not_evaluable(e, kind, exc, cls):
    hint = "".join(f" ({n})" for n in cls.notes)
    if isinstance(exc, ImplausibleData):
        e.update(status=STATUS_IMPLAUSIBLE, message=f"{kind}: {exc}", run_id=None)
        return
    what = str(exc) if isinstance(exc, DataError) else f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
    e.update(status=STATUS_ERROR, message=f"{kind} not evaluable: {what}{hint}", run_id=None)


def _judge_sis(entries, runs, fit_window_g, run_dir, notes, judged=None):
    """Judge the SIS runs and write their table and time series. Returns ``(summary, rows)``:
    the SIS summary (None without a judged SIS run) and the table rows."""
    rows, regression, threshold, series = [], [], [], {}
    for e in entries:
        if e["file"] not in runs or e["kind"] != "sis":
            continue
        run, cls = runs[e["file"]]
        try:
            reg, typed, ts = judge_sis_run(run, cls, fit_window_g)
        except Exception as exc:  # noqa: BLE001 - DataError, or one file's failure that must not stop the others
            _not_evaluable(e, "SIS", exc, cls)
            continue
        row = replace(typed, run_id=e["run_id"], file=e["file"]).table_row()
        rows.append(row)
        regression.append(reg)
        threshold.append(typed.threshold)
        series[e["run_id"]] = ts
        if judged is not None:
            judged[e["file"]] = {"run": run, "cls": cls, "kind": "sis", "ts": ts, "evaluation": reg,
                                 "a_judged_rad": None}
        e.update(status=STATUS_JUDGED, a_deg=_deg(reg.a_abs_rad), direction=row["direction"],
                 message=f"SIS: A = {reg.a_abs_rad / DEG:.1f} deg at {rules.SIS_TARGET_G:g} g", notes=row["notes"])
    if series:
        results.write_procedure_timeseries(run_dir, "sis", series)
    if not rows:
        return None, rows
    n_ccw = sum(r["direction"] == "ccw" for r in rows)
    n_cw = len(rows) - n_ccw
    if (n_ccw, n_cw) != (rules.SIS_RUNS_PER_DIRECTION, rules.SIS_RUNS_PER_DIRECTION):
        notes.append(f"S7.6.1 averages six SIS runs (three per direction); A is from {len(rows)} "
                     f"({n_ccw} ccw, {n_cw} cw)")
    speeds = [r["mean_speed_kph"] for r in rows if r["mean_speed_kph"] is not None]
    rates = [r["steer_rate_deg_s"] for r in rows if np.isfinite(r["steer_rate_deg_s"])]
    summary = sis_summary(regression, threshold, "regression",
                          speed_kph=float(np.mean(speeds)) if speeds else None,
                          steer_rate_deg_s=float(np.mean(rates)) if rates else None, controller="as tested",
                          runs=len(rows), runs_ccw=n_ccw, runs_cw=n_cw,
                          fit_window_g=[float(v) for v in fit_window_g], source="measured")
    results.write_table(run_dir, "sis", rows)
    return summary, rows


def _choose_a(a_deg, a_from_sis, notes):
    """A [deg] the SwD runs are judged with and where it comes from: given, else the SIS runs'."""
    if a_deg is not None:
        if a_from_sis is not None and abs(a_from_sis - float(a_deg)) > 0.05:
            notes.append(f"A = {float(a_deg):g} deg as given (--a-deg); the SIS runs give {a_from_sis:.1f} deg")
        return float(a_deg), "given"
    if a_from_sis is not None:
        return a_from_sis, "sis"
    return None, None


def _judge_swd(entries, runs, a_deg, vehicle_mass_kg, criteria, run_dir, displacement="integrated", keep=None):
    """Judge the SwD runs on the series of A and write their time series. Returns the typed rows
    and the table rows, ccw series first, by amplitude, then in the order of the files."""
    judged, series = [], {}
    for e in entries:
        if e["file"] not in runs or e["kind"] != "swd":
            continue
        run, cls = runs[e["file"]]
        if a_deg is None:
            e.update(status=STATUS_ERROR, run_id=None,
                     message="not judged: A is unknown (no SIS run could be evaluated and --a-deg was not given)")
            continue
        a_rad = a_deg * DEG
        amp = cls.amplitude_given_rad if cls.amplitude_given_rad is not None else cls.amplitude_measured_rad
        try:
            nominal, k = match_series(amp, a_rad)
        except NotInSeries as exc:
            e.update(status=STATUS_NOT_IN_SERIES, message=str(exc), run_id=None)
            continue
        commanded = cls.amplitude_given_rad
        e["amplitude_deg"] = _deg(nominal if commanded is None else commanded)
        mass = e.get("vehicle_mass_kg") or vehicle_mass_kg
        try:
            ev, typed, ts = judge_swd_run(run, cls, a_rad, nominal, mass, criteria.key, displacement, commanded)
        except Exception as exc:  # noqa: BLE001 - DataError, or one file's failure that must not stop the others
            _not_evaluable(e, "SwD", exc, cls)
            continue
        typed = replace(typed, run_id=e["run_id"], run=k, vehicle=e.get("vehicle") or "measured")
        row = typed.table_row()
        judged.append((typed, row))
        series[e["run_id"]] = ts
        if keep is not None:
            keep[e["file"]] = {"run": run, "cls": cls, "kind": "swd", "ts": ts, "evaluation": ev,
                               "a_judged_rad": a_rad * ev.amplitude_rad / nominal, "vehicle_mass_kg": mass}
        e.update(status=STATUS_JUDGED, passed=ev.passed, direction=row["series"],
                 message=(f"SwD {vehicle_words(row['vehicle'])}{row['series']} {ev.amplitude_rad / DEG:.1f} deg "
                          f"({nominal / a_rad:.3g}A{_commanded_words(commanded, nominal)}): "
                          f"{'PASS' if ev.passed else 'FAIL'} (ratios {row['ratio_1_pct']:.1f} % / "
                          f"{row['ratio_175_pct']:.1f} %, displacement {ev.lateral_displacement_m:.2f} m, "
                          f"{DISPLACEMENT_WORDS[ev.displacement_source]})"),
                 notes=row["notes"])
    if series:
        results.write_procedure_timeseries(run_dir, "swd", series)
    order = {e["file"]: i for i, e in enumerate(entries)}
    judged.sort(key=lambda tr: (VEHICLE_ORDER.index(tr[1]["vehicle"]), 0 if tr[1]["series"] == "ccw" else 1,
                                tr[1]["amplitude_deg"], order[tr[1]["file"]]))
    return [t for t, _ in judged], [r for _, r in judged]


def _deg(x_rad):
    """An angle [rad] in degrees for the files table, rounded like the SwD table's amplitudes
    (:data:`~ivdc_bench.results.tables.AMPLITUDE_DECIMALS_DEG`: 108.0, not 108.00000000000001); None stays None."""
    return None if x_rad is None else round(float(x_rad) / DEG, AMPLITUDE_DECIMALS_DEG)


def _commanded_words(commanded_rad, nominal_rad):
    """``", commanded; the series has 108.5 deg"`` when the commanded amplitude is not the series'."""
    if commanded_rad is None or abs(commanded_rad - nominal_rad) <= 1e-9 * nominal_rad:
        return ""
    return f", commanded; the series has {nominal_rad / DEG:.1f} deg"


