"""``ivdc-bench validate-model``: is the simulation model the physically tested vehicle?

UN R140's virtual-testing path extends an ESC approval to variants by simulation once the
simulation is shown to match the tested vehicle; ISO 19364 (steady state, slowly increasing
steer) and ISO 19365 (sine with dwell) describe how. :func:`validate_model` does it:

1. the measured logs are read and judged as ``evaluate`` judges them
   (:func:`~ivdc_bench.measured.evaluate.judge_set`: SIS runs -> A, SwD runs by S7.11 / S5.2);
2. every judged run is **replayed** on the configured model (:mod:`~ivdc_bench.measured.replay`):
   its measured handwheel angle (S7.11.1 filtered, zeroed) is the input, from its measured entry
   speed, the speed held (SIS) or coasting (SwD), the controller acting as the run was driven;
   all runs in one batch;
3. the model's run is processed as the measured one (the same S7.11 filters, the measured run's
   zeroing range, roll correction of the body-fixed accelerometer) and compared
   (:mod:`~ivdc_bench.measured.corridors`):

   * SIS (ISO 19364): cross plots against the lateral acceleration, in the steer direction's
     frame, on the ramp up to its largest lateral acceleration: handwheel angle, yaw rate,
     side-slip angle and roll angle (these two where the log has them); the run's A;
   * SwD (ISO 19365): time histories from BOS to COS + 1.75 s of yaw rate, lateral acceleration
     and handwheel angle; the S7.11 metrics (first yaw-rate peak, the ratios at COS + 1.00 s and
     COS + 1.75 s, the lateral displacement at BOS + 1.07 s), the model's judged at the same A and
     amplitude as the measured run;

   each against a corridor around the model's curve, or a tolerance around its figure, from the
   tolerance file (:mod:`ivdc_bench.config.schema_model_validation`; the bench's defaults when
   none is given, and the verdict says so);
4. verdicts: per variable (inside, or outside: where and by how much), per run (every variable
   inside), per manoeuvre (the runs of one kind, direction, amplitude and controller
   configuration: every run inside, and at least ``min_runs`` of them, three by the standards),
   and overall: **model validated for these manoeuvres** (every manoeuvre validated), **not
   validated** (a manoeuvre with a run outside), or **too few runs to decide** (none outside,
   but a manoeuvre with fewer runs than the standards ask);
5. results in the layout of ``evaluate`` (the measured runs' tables and time series, the files
   table) plus ``tables/validation.csv`` (a row per run and variable),
   ``tables/validation_runs.csv``, ``tables/validation_manoeuvres.csv``,
   ``timeseries/validation_swd.parquet`` / ``validation_sis.parquet`` (each run's measured and
   model curve and its corridor), ``timeseries/replay.parquet`` (the model's runs, every signal)
   and the report with every measured run overlaid on its corridor.

Exit codes (:data:`EXIT_CODES`): 0 validated, 1 not validated, 2 bad input, 4 too few runs to decide.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from .. import results
from ..config.schema_model_validation import ModelValidationTolerances
from ..errors import ConfigError
from ..regulation import rules
from ..regulation.rules import regulation_rules
from ..units import DEG, mps2kph
from .corridors import SIS_VARIABLES, SWD_VARIABLES
from .evaluate import STATUS_JUDGED, check_args, input_files, judge_set
from .mapping import LogMapping, load_mapping
from .model_comparison import (
    compare_sis,
    compare_swd,
)
from .replay import replay_input, simulate_replay

DEFAULT_OUT_DIR = Path("reports") / "validate-model"
#: The shipped tolerance file (the schema's defaults, documented), relative to the repository.
DEFAULT_TOLERANCES_FILE = "configs/validation/tolerances.yaml"
#: Overall verdicts and their exit codes (README's table; 4 as ``run``'s NOT COMPLIANT: the set is
#: not the standards' procedure, so the bench does not decide).
VALIDATED, NOT_VALIDATED, TOO_FEW_RUNS, NO_VERDICT = "validated", "not-validated", "too-few-runs", "no-verdict"
EXIT_CODES = {VALIDATED: 0, NOT_VALIDATED: 1, NO_VERDICT: 2, TOO_FEW_RUNS: 4}


def load_tolerances(path=None) -> ModelValidationTolerances:
    """The tolerances of ``path`` (YAML, validated by the schema), or the bench's defaults.

    Raises :class:`~ivdc_bench.errors.ConfigError` naming the file and the key path of every problem.
    """
    if path is None:
        return ModelValidationTolerances(name="the bench's default tolerances", defaults=True,
                                         description=f"the schema's defaults, as in {DEFAULT_TOLERANCES_FILE}")
    import yaml

    from ..config.safe_yaml import parse_yaml, read_bounded

    try:
        data = parse_yaml(read_bounded(Path(path)))
    except (OSError, ValueError, yaml.YAMLError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else " ".join(str(exc).split())
        raise ConfigError([(str(path), "", f"cannot read the tolerances: {why[:300]}")]) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError([(str(path), "", f"a tolerance file must be a YAML mapping, got {type(data).__name__}")])
    try:
        return ModelValidationTolerances.model_validate(data)
    except ValidationError as exc:
        problems = []
        for e in exc.errors():
            loc = ".".join(str(p) for p in e["loc"])
            msg = "unknown key" if e["type"] == "extra_forbidden" else e["msg"].removeprefix("Value error, ")
            problems.append((str(path), loc, msg))
        raise ConfigError(problems) from None


def _manoeuvre(entry, kind, amplitude_deg, multiple=None):
    """The manoeuvre a run belongs to: kind, direction, amplitude (SwD; ``multiple`` of A), vehicle
    configuration. Returns ``(key, label)``."""
    vehicle = entry.get("vehicle") or "measured"
    name = "SIS" if kind == "sis" else f"SwD {amplitude_deg:.1f} deg" + (f" ({multiple:.3g}A)" if multiple else "")
    key = (vehicle, kind, entry["direction"], None if kind == "sis" else round(amplitude_deg, 1))
    label = f"{name} {entry['direction']}" + ("" if vehicle == "measured" else f" ({vehicle})")
    return key, label


def _replay_inputs(entries, judged):
    """The replay of every judged run, in the files' order: ``[(entry, item, ReplayInput)]``."""
    out = []
    for e in entries:
        item = judged.get(e["file"])
        if item is None or e["status"] != STATUS_JUDGED:
            continue
        ev = item["evaluation"]
        zeroing = (ev.zeroing_start_s, ev.zeroing_end_s)
        inp = replay_input(item["run"], e["run_id"], zeroing_s=zeroing, kind=item["kind"],
                           longitudinal="hold" if item["kind"] == "sis" else "coast",
                           controller=e.get("vehicle") != "uncontrolled")
        out.append((e, item, inp))
    return out


def validate_model(config, logs, mapping, *, tolerances=None, overrides=(), a_deg=None,
                   fit_window_g=rules.SIS_REGRESSION_WINDOW_G, out_dir=DEFAULT_OUT_DIR, render_report=True,
                   progress=None, executor=None, allow_outside=False):
    """Validate the model of ``config`` against the measured ``logs`` (module docstring).

    Parameters
    ----------
    config : path-like
        The bench config of the model (plant, controller, road, simulation; its procedures are
        not run).
    logs : iterable of path-like
        Measured logs (CSV, MDF, the bench's time series) or directories of them.
    mapping : path-like or LogMapping
        The logs' mapping (as ``evaluate``'s).
    tolerances : path-like, optional
        The tolerance file (:func:`load_tolerances`; default the bench's defaults).
    overrides : iterable of str
        ``--set`` overrides of the config.
    a_deg : float, optional
        A [deg] instead of the SIS runs'.
    out_dir : path-like
        Results directory.

    Returns
    -------
    dict
        The summary (also ``out_dir/summary.json``); its ``model_validation`` holds the verdicts
        and ``verdict.exit_code`` the exit code.

    Raises
    ------
    ConfigError
        A bad config, mapping, tolerance file or argument, or no log files; nothing is written.
    """
    from ..config import load_config
    from ..procedures.context import context_from_config

    tol = load_tolerances(tolerances)
    loaded = load_config(config, overrides, allow_outside=allow_outside)
    cfg = loaded.config
    mapping_source = None if mapping is None or isinstance(mapping, LogMapping) else str(mapping)
    if mapping_source is not None:
        mapping = load_mapping(mapping)
    mass = mapping.vehicle_mass_kg if mapping is not None and mapping.vehicle_mass_kg is not None \
        else cfg.vehicle.gvwr_kg
    check_args(cfg.regulation, fit_window_g, a_deg, mass)
    criteria = regulation_rules(cfg.regulation)
    files = input_files(logs)
    ctx = context_from_config(cfg, executor=executor)
    target = Path(out_dir)
    with results.StagedRun(target) as stage:
        summary = _validate_staged(loaded, ctx, tol, files, mapping, mapping_source, criteria, mass, fit_window_g,
                                   a_deg, tolerances, stage, progress)
        if render_report:
            from ..report.render import write_report

            write_report(stage, shown_as=target)
    return summary


def _validate_staged(loaded, ctx, tol, files, mapping, mapping_source, criteria, mass, fit_window_g, a_deg,
                     tolerances_source, run_dir, progress):
    judged = {}
    manifest, summary, entries = judge_set(
        files, mapping, mapping_source, criteria, mass, fit_window_g, a_deg, run_dir, progress, judged=judged,
        source="model-validation", facts={"config_source": str(loaded.source),
                                          "config_files": [str(f) for f in loaded.files], "config": loaded.resolved,
                                          "tolerances_source": None if tolerances_source is None
                                          else str(tolerances_source), "tolerances": tol.model_dump()})
    summary.update(source="measured", name=f"Model validation: {loaded.config.name}",
                   description=(f"ISO 19364 / ISO 19365 validation of the model of {loaded.source} against "
                                f"{len(files)} measured file(s)"))
    plan = _replay_inputs(entries, judged)
    t0 = time.perf_counter()
    runs = []
    if plan:
        if progress:
            progress("replay", 0.0)
        _, runs = simulate_replay(ctx, [inp for _, _, inp in plan],
                                  progress=(lambda f: progress("replay", f)) if progress else None)
        manifest.procedure_done("replay", t0)
    rows, run_rows, curves = [], [], {"swd": {}, "sis": {}}
    replay_rows, replay_series = [], {}
    for (e, item, inp), sim in zip(plan, runs):
        if item["kind"] == "swd":
            checks, curve, _ = compare_swd(item, sim, tol.swd, criteria.key)
            amp = item["evaluation"].amplitude_rad / DEG
            multiple = item["evaluation"].amplitude_rad / item["a_judged_rad"]
        else:
            checks, curve, _ = compare_sis(item, sim, tol.sis, fit_window_g)
            amp = multiple = None
        key, label = _manoeuvre(e, item["kind"], amp, multiple)
        curves[item["kind"]][e["run_id"]] = curve
        replay_series[e["run_id"]] = sim
        replay_rows.append({"run_id": e["run_id"], "file": e["file"], "kind": item["kind"], "direction": e["direction"],
                            "amplitude_deg": amp, "entry_speed_kph": float(mps2kph(inp.speed_mps)),
                            "longitudinal": "hold" if inp.hold_speed else "coast",
                            "controller": "on" if inp.controller else "off", "notes": "; ".join(inp.notes)})
        outside = [c for c in checks if not c.inside]
        worst = max(checks, key=lambda c: c.use) if checks else None
        run_rows.append({"run_id": e["run_id"], "file": e["file"], "manoeuvre": label, "vehicle": e.get("vehicle"),
                         "kind": item["kind"], "direction": e["direction"], "amplitude_deg": amp,
                         "inside": not outside and bool(checks), "n_variables": len(checks),
                         "n_outside": len(outside), "worst": worst.what if worst else None,
                         "worst_use_pct": None if worst is None else _pct(worst.use),
                         "outside": "; ".join(c.text() for c in outside), "_key": key})
        for c in checks:
            rows.append({"run_id": e["run_id"], "manoeuvre": label, "kind": item["kind"], "direction": e["direction"],
                         "amplitude_deg": amp, "variable": c.key, "what": c.what, "comparison": c.kind,
                         "unit": c.unit, "inside": c.inside, "use_pct": _pct(c.use),
                         "excursion": None if c.inside else c.excursion, "at": c.at, "measured": c.measured,
                         "model": c.model, "tolerance": c.tolerance, "text": c.text(), "note": c.note})
    groups = _groups(run_rows, tol.min_runs)
    for r in run_rows:
        r.pop("_key")
    for kind, series in curves.items():
        if series:
            results.write_procedure_timeseries(run_dir, f"validation_{kind}", series, units=_curve_units(series))
    if replay_series:
        results.write_procedure_timeseries(run_dir, "replay", replay_series)
    results.write_table(run_dir, "validation", rows)
    results.write_table(run_dir, "validation_runs", run_rows)
    results.write_table(run_dir, "validation_manoeuvres", groups)
    results.write_table(run_dir, "replay", replay_rows)
    summary["tables"].update(validation=rows, validation_runs=run_rows, validation_manoeuvres=groups,
                             replay=replay_rows)
    mv = _overall(groups, run_rows, entries, tol, tolerances_source)
    summary["model_validation"] = mv
    summary["verdict"] = _verdict(mv, criteria)
    cfg = loaded.config
    plant = "built-in 8-DOF model" if cfg.plant.type == "builtin" else f"FMU {cfg.plant.fmu.get('path')}"
    summary["vehicle"] = {"model": cfg.vehicle.name, "config": str(loaded.source), "plant": plant,
                          "controller": cfg.controller.name if cfg.controller.enabled else "off",
                          "road mu": cfg.road.mu, "mass_kg": cfg.vehicle.mass_kg}
    # the S7.11 judging's series notes are a homologation's: a validation set is not a series
    summary["notes"] = [n for n in summary["notes"] if not n.startswith("incomplete series")]
    results.finish(run_dir, manifest.close(), summary)
    return summary


def _pct(use):
    return None if use is None or not np.isfinite(use) else round(100.0 * float(use), 1)


def _curve_units(series):
    units = {}
    for curve in series.values():
        for name in curve:
            unit = {"time_s": "s", "ay_g": "g"}.get(name)
            if unit is None:
                for key, *_, shown, _k in SWD_VARIABLES + SIS_VARIABLES:
                    if name.startswith(key + "_"):
                        unit = shown
            units[name] = unit or ""
    return units


def _groups(run_rows, min_runs):
    """Per manoeuvre (kind, direction, amplitude, configuration): its runs and verdict."""
    by = {}
    for r in run_rows:
        by.setdefault(r["_key"], []).append(r)
    order = sorted(by, key=lambda k: (k[0], 0 if k[1] == "sis" else 1, k[3] or 0.0, 0 if k[2] == "ccw" else 1))
    out = []
    for key in order:
        rs = by[key]
        n_in = sum(r["inside"] for r in rs)
        if n_in < len(rs):
            state = NOT_VALIDATED
        elif len(rs) < min_runs:
            state = TOO_FEW_RUNS
        else:
            state = VALIDATED
        worst = max(rs, key=lambda r: r["worst_use_pct"] if r["worst_use_pct"] is not None else float("inf"))
        out.append({"manoeuvre": rs[0]["manoeuvre"], "vehicle": key[0], "kind": key[1], "direction": key[2],
                    "amplitude_deg": key[3], "runs": len(rs), "runs_inside": n_in, "min_runs": min_runs,
                    "state": state, "worst_run": worst["run_id"], "worst_use_pct": worst["worst_use_pct"],
                    "outside": "; ".join(f"{r['run_id']}: {r['outside']}" for r in rs if not r["inside"])})
    return out


def manoeuvre_line(g) -> str:
    """One manoeuvre's console line: ``ok SwD 63.2 deg (2A) ccw: validated, 3 of 3 runs inside (worst 45 %)``."""
    mark = "ok" if g["state"] == VALIDATED else "!!"
    worst = "" if g["worst_use_pct"] is None else f", the worst run uses {g['worst_use_pct']:.0f} % of a tolerance"
    what = {VALIDATED: "validated", NOT_VALIDATED: "NOT validated", TOO_FEW_RUNS: "too few runs"}[g["state"]]
    line = f"{mark} {g['manoeuvre']}: {what}, {g['runs_inside']} of {g['runs']} run(s) inside{worst}"
    if g["state"] == TOO_FEW_RUNS:
        line += f" ({g['runs']} of the {g['min_runs']} runs the standards ask)"
    if g["outside"]:
        line += f": {g['outside']}"
    return line[:600]


def _overall(groups, run_rows, entries, tol, tolerances_source):
    n_bad = sum(g["state"] == NOT_VALIDATED for g in groups)
    n_few = sum(g["state"] == TOO_FEW_RUNS for g in groups)
    if not groups:
        state = NO_VERDICT
    elif n_bad:
        state = NOT_VALIDATED
    elif n_few:
        state = TOO_FEW_RUNS
    else:
        state = VALIDATED
    unused = [e for e in entries if e["status"] != STATUS_JUDGED]
    return {"state": state, "exit_code": EXIT_CODES[state], "manoeuvres": len(groups),
            "manoeuvres_validated": sum(g["state"] == VALIDATED for g in groups), "manoeuvres_not_validated": n_bad,
            "manoeuvres_too_few_runs": n_few, "runs": len(run_rows), "runs_inside": sum(r["inside"] for r in run_rows),
            "min_runs": tol.min_runs, "files_not_used": len(unused),
            "tolerances": {"name": tol.name, "description": tol.description, "defaults": tol.defaults,
                           "source": None if tolerances_source is None else str(tolerances_source),
                           "values": tol.model_dump()}}


def _verdict(mv, criteria):
    """The summary's verdict (the banner, the exit code) of the model validation ``mv``."""
    tol = mv["tolerances"]
    basis = ("the bench's default tolerances (not values agreed between the parties)" if tol["defaults"]
             else f"the tolerances of {tol['source'] or tol['name']}")
    counts = (f"{mv['manoeuvres_validated']} of {mv['manoeuvres']} manoeuvres validated, {mv['runs_inside']} of "
              f"{mv['runs']} runs inside every corridor")
    unused = f"; {mv['files_not_used']} file(s) not used (tables/files.csv)" if mv["files_not_used"] else ""
    state = mv["state"]
    text = {
        VALIDATED: f"MODEL VALIDATED for these manoeuvres: {counts}, on {basis}{unused}",
        NOT_VALIDATED: f"MODEL NOT VALIDATED: {mv['manoeuvres_not_validated']} manoeuvre(s) with a run outside its "
                       f"corridors; {counts}, on {basis}{unused}",
        TOO_FEW_RUNS: f"TOO FEW RUNS TO DECIDE: {mv['manoeuvres_too_few_runs']} manoeuvre(s) with fewer than "
                      f"{mv['min_runs']} runs per direction (ISO 19364 / 19365); every run given is inside its "
                      f"corridors; {counts}, on {basis}{unused}",
        NO_VERDICT: f"NO VERDICT: no measured run could be judged and replayed{unused}",
    }[state]
    banner = {VALIDATED: ("pass", "VALIDATED"), NOT_VALIDATED: ("fail", "NOT VALIDATED"),
              TOO_FEW_RUNS: ("not-compliant", "TOO FEW RUNS"), NO_VERDICT: ("not-gated", "NO VERDICT")}[state]
    return {"gated": state != NO_VERDICT, "passed": {VALIDATED: True, NOT_VALIDATED: False}.get(state),
            "compliant": state != TOO_FEW_RUNS, "state": banner[0], "label": banner[1], "text": text,
            "reasons": [], "usable": state != NO_VERDICT, "exit_code": mv["exit_code"],
            "judged_vehicle": None, "assumptions": [] if not tol["defaults"] else [
                "the corridors use the bench's default tolerances (configs/validation/tolerances.yaml); ISO 19364 "
                "and ISO 19365 leave the values to the parties"]}

