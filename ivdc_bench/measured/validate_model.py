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
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from .. import results
from ..config.schema_model_validation import ModelValidationTolerances
from ..errors import ConfigError, DataError
from ..regulation import rules
from ..regulation.processing import filter_channels, processed_signals, window_mean
from ..regulation.rules import regulation_rules
from ..regulation.sis_amplitude import sis_amplitude_regression
from ..regulation.swd_criteria import evaluate_swd
from ..units import DEG, G, mps2kph
from . import corridors
from .corridors import SIS_VARIABLES, SWD_VARIABLES
from .evaluate import STATUS_JUDGED, _check_args, _input_files, judge_set
from .mapping import LogMapping, load_mapping
from .replay import replay_input, simulate_replay

DEFAULT_OUT_DIR = Path("reports") / "validate-model"
#: The shipped tolerance file (the schema's defaults, documented), relative to the repository.
DEFAULT_TOLERANCES_FILE = "configs/validation/tolerances.yaml"
#: Overall verdicts and their exit codes (README's table; 4 as ``run``'s NOT COMPLIANT: the set is
#: not the standards' procedure, so the bench does not decide).
VALIDATED, NOT_VALIDATED, TOO_FEW_RUNS, NO_VERDICT = "validated", "not-validated", "too-few-runs", "no-verdict"
EXIT_CODES = {VALIDATED: 0, NOT_VALIDATED: 1, NO_VERDICT: 2, TOO_FEW_RUNS: 4}
#: Width of the lateral-acceleration bins of a cross plot [g].
CROSS_BIN_G = 0.01
#: A cross plot's top is this far below the lower of the measured and modelled largest |a_y| [g].
CROSS_TOP_MARGIN_G = 0.02

# (key, what, measured row field / evaluation attribute, unit, scale)
SWD_METRICS = (
    ("peak_yaw_rate_deg_s", "first yaw-rate peak", "peak_yaw_rate_rad_s", "deg/s", 1.0 / DEG),
    ("ratio_1_pct", "yaw-rate ratio at COS + 1.00 s", "ratio_1", "%", 100.0),
    ("ratio_175_pct", "yaw-rate ratio at COS + 1.75 s", "ratio_175", "%", 100.0),
    ("lateral_displacement_m", "lateral displacement at BOS + 1.07 s", "lateral_displacement_m", "m", 1.0),
)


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


@dataclass(frozen=True)
class Compared:
    """One variable of one run judged: its key and what it is, "time history" / "cross plot" /
    "metric", the unit shown, inside or not, the corridor's use, the excursion (shown unit) and
    where (s or g), the measured and model figures (metrics), the tolerance and a note."""

    key: str
    what: str
    kind: str
    unit: str
    inside: bool
    use: float
    excursion: float = 0.0
    at: float | None = None
    measured: float | None = None
    model: float | None = None
    tolerance: float | None = None
    note: str = ""
    at_ref: str = ""

    def text(self) -> str:
        if self.inside:
            return f"{self.what}: inside ({100 * self.use:.0f} % of the tolerance used)"
        where = "" if self.at is None else (f" at {self.at:.2f} s{self.at_ref}" if self.kind == "time history"
                                            else f" at {self.at:.2f} g")
        if self.kind == "metric":
            return (f"{self.what}: outside, {self.measured:.3g} {self.unit} measured against {self.model:.3g} "
                    f"{self.unit} +/- {self.tolerance:.3g} {self.unit}")
        if self.note and not np.isfinite(self.use):
            return f"{self.what}: outside ({self.note})"
        return f"{self.what}: outside{where} by {abs(self.excursion):.3g} {self.unit}"


def _curve_checks(key, what, kind, unit, x, measured, model, tol, shift, rel_of_each):
    """A measured curve against the corridor of the model's (``tol`` the corridor's config, in the
    shown unit; ``shift`` in x's unit). Returns ``(Compared, (low, high))``."""
    scale = np.nanmax(np.abs(model)) if np.any(np.isfinite(model)) else np.nan
    width = tol.abs + tol.rel * (np.abs(model) if rel_of_each else scale)
    low, high, env_lo, env_hi = corridors.corridor(x, model, width, shift)
    try:
        c = corridors.judge_curve(x, measured, env_lo, env_hi, width)
    except ValueError:
        return Compared(key, what, kind, unit, False, float("inf"), note="the model's run has no sample there"), (
            low, high)
    return Compared(key, what, kind, unit, c.inside, c.use, c.excursion, c.x_excursion), (low, high)


def _window(t, start, end):
    return (t >= start - 1e-12) & (t <= end + 1e-12)


def _processed_model(sim, zeroing):
    """The model's run processed as the measured one: S7.11 filters, the measured zeroing range,
    the body-fixed accelerometer roll corrected; on the model's own (uniform) time base."""
    proc = processed_signals(sim["time_s"], sim["handwheel_rad"], sim["yaw_rate_rad_s"], sim["ay_sensor_mps2"],
                             zeroing_s=zeroing, roll_rad=sim["roll_rad"])
    fs = 1.0 / (proc["time_s"][1] - proc["time_s"][0])
    for name in ("roll_rad", "side_slip_rad"):
        proc[name] = _filtered_zeroed(proc["time_s"], np.interp(proc["time_s"], sim["time_s"], sim[name]), fs, zeroing)
    return proc


def _filtered_zeroed(t, x, fs, zeroing):
    """A roll or side-slip channel filtered at 6 Hz (as the lateral acceleration, S7.11.3: our
    choice, the regulation names no filter for them) and zeroed on ``zeroing``."""
    y = filter_channels(fs, None, None, x)[2]
    return y - window_mean(t, y, *zeroing)


def _measured_extra(ts, zeroing):
    """The measured run's roll and side slip (raw in the judged time series) filtered and zeroed."""
    t = np.asarray(ts["time_s"], float)
    fs = 1.0 / (t[1] - t[0])
    out = {}
    for name in ("roll_rad", "side_slip_rad"):
        if name in ts.columns:
            out[name] = _filtered_zeroed(t, ts[name].to_numpy(float), fs, zeroing)
    return out


def _compare_swd(item, sim, tol, regulation):
    """The SwD run ``item`` (``judge_set``'s record) against its replay ``sim``: the compared
    variables and the curves for the report."""
    ev = item["evaluation"]
    ts = item["ts"]
    t = ts["time_s"].to_numpy(float)
    zeroing = (ev.zeroing_start_s, ev.zeroing_end_s)
    model = _processed_model(sim, zeroing)
    win = _window(t, ev.bos_s - tol.window_before_bos_s, ev.cos_s + tol.window_after_cos_s)
    tw = t[win]
    out, curves = [], {"time_s": tw}
    for key, what, col, unit, k in SWD_VARIABLES:
        cfg = getattr(tol.time_histories, key)
        if cfg is None:
            continue
        m = ts[col].to_numpy(float)[win] * k
        y = np.interp(tw, model["time_s"], model[col], left=np.nan, right=np.nan) * k
        c, (low, high) = _curve_checks(key, what, "time history", unit, tw, m, y, cfg, cfg.shift_s, False)
        if c.at is not None:
            c = replace(c, at_ref=f" (COS {c.at - ev.cos_s:+.2f} s)")
        out.append(c)
        curves.update({f"{key}_measured": m, f"{key}_model": y, f"{key}_low": low, f"{key}_high": high})
    try:
        sim_ev = evaluate_swd(sim["time_s"], sim["handwheel_rad"], sim["yaw_rate_rad_s"], sim["ay_sensor_mps2"],
                              roll_rad=sim["roll_rad"], a_rad=item["a_judged_rad"], amplitude_rad=ev.amplitude_rad,
                              direction=ev.direction, vehicle_mass_kg=item.get("vehicle_mass_kg"),
                              regulation=regulation)
    except DataError as exc:
        sim_ev, why = None, f"the model's run cannot be evaluated by S7.11: {exc}"
    for key, what, attr, unit, k in SWD_METRICS:
        cfg = getattr(tol.metrics, key)
        if cfg is None:
            continue
        mval = getattr(ev, attr) * k
        if sim_ev is None:
            out.append(Compared(key, what, "metric", unit, False, float("inf"), measured=mval, note=why))
            continue
        c = corridors.judge_metric(mval, getattr(sim_ev, attr) * k, cfg.abs, cfg.rel)
        out.append(Compared(key, what, "metric", unit, c.inside, c.use, measured=c.measured, model=c.model,
                            tolerance=c.tolerance))
    return out, curves, sim_ev


def _ramp(t, s_ay, t_start):
    """The SIS ramp's samples: from the steer start to the first largest lateral acceleration."""
    i0 = int(np.searchsorted(t, t_start))
    i_top = i0 + int(np.argmax(s_ay[i0:]))
    sel = np.zeros(t.shape, bool)
    sel[i0:i_top + 1] = True
    return sel


def _compare_sis(item, sim, tol, fit_window_g):
    """The SIS run ``item`` against its replay ``sim``: the cross plots and the run's A."""
    reg = item["evaluation"]
    ts, cls = item["ts"], item["cls"]
    d = reg.direction
    zeroing = (reg.zeroing_start_s, reg.zeroing_end_s)
    t = ts["time_s"].to_numpy(float)
    meas = {col: ts[col].to_numpy(float) for col in ("handwheel_rad", "yaw_rate_rad_s", "ay_mps2")}
    meas.update(_measured_extra(ts, zeroing))
    model = _processed_model(sim, zeroing)
    m_ay, s_ay = d * meas["ay_mps2"] / G, d * model["ay_mps2"] / G
    m_sel = _ramp(t, m_ay, cls.t_steer_start_s)
    s_sel = _ramp(model["time_s"], s_ay, cls.t_steer_start_s)
    top = min(tol.ay_max_g, min(np.max(m_ay[m_sel]), np.max(s_ay[s_sel])) - CROSS_TOP_MARGIN_G)
    out, curves = [], {}
    if top <= tol.ay_min_g + 2 * CROSS_BIN_G:
        out.append(Compared("cross_plots", "cross plots", "cross plot", "g", False, float("inf"),
                            note=f"the ramp reaches only {top + CROSS_TOP_MARGIN_G:.2f} g of lateral acceleration, "
                                 f"below the compared range's {tol.ay_min_g:g} g"))
    else:
        edges = np.arange(tol.ay_min_g, top + 1e-9, CROSS_BIN_G)
        x = 0.5 * (edges[:-1] + edges[1:])
        curves["ay_g"] = x
        has_meas = {"side_slip_rad": "side_slip_rad" in meas, "roll_rad": "roll_rad" in meas}
        for key, what, col, unit, k in SIS_VARIABLES:
            cfg = getattr(tol.cross_plots, key)
            if cfg is None or not has_meas.get(col, True):
                continue
            m = corridors.binned(m_ay[m_sel], d * meas[col][m_sel] * k, edges)
            y = corridors.binned(s_ay[s_sel], d * model[col][s_sel] * k, edges)
            c, (low, high) = _curve_checks(key, what, "cross plot", unit, x, m, y, cfg, cfg.shift_g, True)
            out.append(c)
            curves.update({f"{key}_measured": m, f"{key}_model": y, f"{key}_low": low, f"{key}_high": high})
    sim_reg = None
    cfg = tol.metrics.a_deg
    if cfg is not None:
        try:
            sim_reg = sis_amplitude_regression(sim["time_s"], sim["handwheel_rad"], sim["ay_sensor_mps2"],
                                               window_g=tuple(fit_window_g), roll_rad=sim["roll_rad"])
            c = corridors.judge_metric(reg.a_abs_rad / DEG, sim_reg.a_abs_rad / DEG, cfg.abs, cfg.rel)
            out.append(Compared("a_deg", "A (handwheel angle at 0.3 g)", "metric", "deg", c.inside, c.use,
                                measured=c.measured, model=c.model, tolerance=c.tolerance))
        except DataError as exc:
            out.append(Compared("a_deg", "A (handwheel angle at 0.3 g)", "metric", "deg", False, float("inf"),
                                measured=reg.a_abs_rad / DEG, note=f"the model's run gives no A: {exc}"))
    return out, curves, sim_reg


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
    _check_args(cfg.regulation, fit_window_g, a_deg, mass)
    criteria = regulation_rules(cfg.regulation)
    files = _input_files(logs)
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
            checks, curve, _ = _compare_swd(item, sim, tol.swd, criteria.key)
            amp = item["evaluation"].amplitude_rad / DEG
            multiple = item["evaluation"].amplitude_rad / item["a_judged_rad"]
        else:
            checks, curve, _ = _compare_sis(item, sim, tol.sis, fit_window_g)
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

