"""The orchestrator: one bench config in, results on disk out. Reads like the lab procedure.

``run_bench`` does what a homologation lab does for FMVSS 126 / UN R13-H, then the thesis's
double lane changes:

1. slowly increasing steer -> A (:mod:`ivdc_bench.procedures.sis`);
2. the whole sine-with-dwell series, both directions, with and without the controller
   (:mod:`ivdc_bench.procedures.swd`);
3. the double-lane-change cases of Table 5.3 (:mod:`ivdc_bench.procedures.dlc`), and the
   closed-loop ISO 3888 lane changes' entry-speed ladders
   (:mod:`ivdc_bench.procedures.lane_change`);
4. the verdict, the comparison with the thesis's published values, the report.

Each procedure's tables and time series are written as soon as it is done (a sweep
interrupted later keeps them); ``summary.json`` is written last and the manifest then says
``complete``. A run that could not be completed (its simulation diverged, a user's FMU failed,
crashed or hung: :mod:`ivdc_bench.sim.outcomes`) is listed in the summary's and the manifest's
``incomplete_runs``; a procedure that needed it says it could not be completed, and the verdict
is then INCOMPLETE (state ``incomplete``; the CLI exits 6), never a vehicle FAIL.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Callable, Optional

from . import results
from ._kernels import jit as _jit
from .controller.ivdc import estimator_roll_gradient, reference_understeer, reference_understeer_note
from .errors import ConfigError
from .procedures import uncertainty, verification
from .procedures.context import context_from_config
from .procedures.dlc import run_dlc
from .procedures.held_out import run_held_out
from .procedures.lane_change import run_lane_change
from .procedures.replay import run_replay
from .procedures.robustness import run_robustness
from .procedures.sis import run_sis
from .procedures.studies import STUDIES
from .procedures.swd import run_swd
from .regulation import compliance
from .regulation.rules import regulation_rules
from .results.provenance import Manifest, run_provenance
from .sim import outcomes as oc
from .sim.executor import SerialExecutor
from .thesis.calibration import calibration_rows, characterize, on_training_conditions, validation_rows
from .thesis.comparison import calibration_checks, dlc_comparison, dlc_findings, sis_comparison, swd_comparison
from .thesis.model_card import model_card
from .units import DEG, G


def _runs(response) -> dict:
    """Every run of ``response`` by its label (the valid part of each), for the time-series file."""
    return {label: response.run(i) for i, label in enumerate(response.labels)}


def _write_runs(run_dir, procedure, runs: dict, csv: bool = False):
    """Write a procedure's time series once (``timeseries/<procedure>.parquet``), and as CSV per
    run when the config asks for it (``output.timeseries_csv``)."""
    results.write_procedure_timeseries(run_dir, procedure, runs)
    if csv:
        results.export_csv(run_dir, [procedure])


def _write_procedure(run_dir, csv, summary, name, response, rows, thesis_rows):
    """One procedure's time series, its table and the thesis's table beside it: on disk, in the summary."""
    _write_runs(run_dir, name, _runs(response), csv)
    results.write_table(run_dir, name, rows)
    summary["tables"][name] = rows
    summary["tables"][f"{name}_thesis"] = thesis_rows
    results.write_table(run_dir, f"{name}_thesis", thesis_rows)


def _run_studies(ctx, studies_cfg, run_dir, csv, step, incomplete: list) -> dict:
    """Run the enabled thesis studies (``step(name, fn)`` times each one), write their tables and
    time series (all studies' runs in one file, ``timeseries/studies.parquet``); return their
    summaries by study key (runs that could not be completed go to ``incomplete``)."""
    out, series = {}, {}
    for key, (fn, thesis_rows, title) in STUDIES.items():
        study_cfg = getattr(studies_cfg, key)
        if study_cfg is None or not study_cfg.enabled:
            continue
        responses, rows, result = step(f"study {key}", lambda p: fn(ctx, study_cfg, p))
        for resp in responses.values():
            series.update(_runs(resp))
            incomplete.extend(oc.incomplete_runs(resp, f"study {key}"))
        extra = result.pop("extra_signals", None)
        if extra is not None:
            series[f"{key}_references"] = extra
        results.write_table(run_dir, f"study_{key}", rows)
        results.write_table(run_dir, f"study_{key}_thesis", thesis_rows)
        checks = result["checks"]
        held = sum(c["holds"] is True for c in checks)
        out[key] = {
            "title": title, "rows": rows, "thesis": thesis_rows, **result,
            "conclusion": (f"{held} of {len(checks)} of the thesis's findings hold on our plant"
                           + ("" if held == len(checks) else "; not: " + " / ".join(
                               c["finding"].rstrip(".") for c in checks if c["holds"] is not True))),
        }
    if series:
        _write_runs(run_dir, "studies", series, csv)
    return out


def run_bench(loaded, run_dir: Path, progress: Optional[Callable[[str, float], None]] = None,
              render_report: bool = True, executor=None) -> dict:
    """Run every enabled procedure of ``loaded`` (a :class:`LoadedConfig`) into ``run_dir``.

    ``executor`` (:mod:`ivdc_bench.sim.executor`; default: this process) decides where the
    simulations run.
    Returns the summary dict (also written to ``run_dir/summary.json``).
    """
    cfg = loaded.config
    procs = cfg.procedures
    executor = executor or SerialExecutor()
    sis_cfg, swd_cfg, dlc_cfg = (p if (p is not None and p.enabled) else None
                                 for p in (procs.sis, procs.swd, procs.dlc))
    if swd_cfg is not None and sis_cfg is None and swd_cfg.amplitude_deg is None and not swd_cfg.fixed_amplitudes_deg:
        raise ConfigError([(str(loaded.source), "procedures.swd.amplitude_deg",
                            "the SwD series needs A: enable procedures.sis or give amplitude_deg")])
    target = Path(run_dir)
    with results.StagedRun(target) as stage:
        summary = _run_staged(loaded, stage, progress, executor, sis_cfg, swd_cfg, dlc_cfg)
        if render_report:
            from .report.render import write_report  # matplotlib and jinja2 only when a report is wanted

            t0 = time.perf_counter()
            if hasattr(progress, "report"):
                progress.report(True)
            write_report(stage, shown_as=target, workers=None if executor.name == "local" else 1)
            if hasattr(progress, "report"):
                progress.report(False, time.perf_counter() - t0)
    return summary


def _run_staged(loaded, run_dir, progress, executor, sis_cfg, swd_cfg, dlc_cfg) -> dict:
    """The procedures of :func:`run_bench`, written into the staging directory ``run_dir``."""
    cfg = loaded.config
    procs = cfg.procedures
    manifest = Manifest(run_dir, {
        "config_source": str(loaded.source), "config_files": [str(f) for f in loaded.files],
        "config": loaded.resolved, "dt_s": cfg.simulation.dt_s,
        "controller_period_s": cfg.simulation.controller_period_s,
        "output_rate_hz": cfg.simulation.output_rate_hz, "verify": cfg.simulation.verify.enabled,
        "executor": executor.name, "jobs": executor.jobs, "kernels": "python (IVDC_NO_JIT)" if _jit.NO_JIT else "numba",
        **run_provenance(cfg.model_dump(mode="json")),
    })
    ctx = context_from_config(cfg, executor=executor)
    csv = cfg.output.timeseries_csv
    summary = {"name": cfg.name, "description": cfg.description, "regulation": cfg.regulation,
               "controller": _controller_summary(cfg, ctx), "test_conditions": run_conditions(cfg),
               "model_card": model_card(cfg),
               "tables": {}, "notes": []}
    note = reference_understeer_note(cfg.controller, ctx.plant_understeer_rad_per_mps2)
    if note:
        summary["notes"].append(note)
    if cfg.road.bank_deg != 0.0:
        summary["notes"].append(f"warning: the road is banked {cfg.road.bank_deg:g} deg (road.bank_deg): not the "
                                "level test surface of the regulations' procedures")

    def step(name, fn):
        t0 = time.perf_counter()
        if progress is not None and hasattr(progress, "runs"):
            executor.runs_observer = lambda n: progress.runs(name, n)
        try:
            out = fn((lambda f: progress(name, f)) if progress else None)
        finally:
            executor.runs_observer = None
        manifest.procedure_done(name, t0)
        if progress is not None and hasattr(progress, "done"):
            progress.done(name, time.perf_counter() - t0, procedure_line(name, out), procedure_run_lines(out))
        return out

    a_deg = None
    verified = []   # what the numerical verification reruns: (procedure, its Target's maker)
    incomplete = []          # every run that could not be completed (outcomes.incomplete_runs)
    if sis_cfg is not None:
        resp, rows, sis = step("sis", lambda p: run_sis(ctx, sis_cfg, p))
        _write_procedure(run_dir, csv, summary, "sis", resp, rows, sis_comparison(sis))
        summary["sis"] = sis
        verified.append(("sis", lambda rows=rows, sis=sis: verification.sis_target(ctx, sis_cfg, rows, sis)))
        incomplete.extend(sis.get("incomplete_runs") or [])
        a_deg = sis["a_deg"]
        # The plant's characterization with the controller off: the calibration's evidence.
        char = step("characterization", lambda p: characterize(ctx, cfg))
        summary["characterization"] = char
        incomplete.extend(char.get("incomplete_runs") or [])
        summary["tables"]["calibration"] = calibration_rows(char)
        results.write_table(run_dir, "calibration", summary["tables"]["calibration"])
        if char["circle"] is not None:
            results.write_table(run_dir, "circle_test", char["circle"]["points"])
    a_missing = sis_incomplete = None
    if swd_cfg is not None and a_deg is None and swd_cfg.amplitude_deg is None:
        if summary["sis"].get("completed") is False:
            sis_incomplete = summary["sis"]["reason"]
            summary["notes"].append(f"the sine-with-dwell series was not run: {sis_incomplete}")
        else:
            a_missing = summary["sis"]["reason"]
            summary["notes"].append(f"the sine-with-dwell series was not run: A not reached ({a_missing})")
    elif swd_cfg is not None:
        if swd_cfg.amplitude_deg is not None:
            a_deg = swd_cfg.amplitude_deg
        resp, rows, swd = step("swd", lambda p: run_swd(ctx, swd_cfg, a_deg, cfg.simulation.spin_heading_deg, p))
        _write_procedure(run_dir, csv, summary, "swd", resp, rows, swd_comparison(rows))
        summary["swd"] = swd
        verified.append(("swd", lambda rows=rows, a=a_deg: verification.swd_target(
            ctx, swd_cfg, a, cfg.simulation.spin_heading_deg, rows)))
        incomplete.extend(swd["incomplete_runs"])
    if dlc_cfg is not None:
        resp, rows = step("dlc", lambda p: run_dlc(ctx, dlc_cfg, p))
        _write_procedure(run_dir, csv, summary, "dlc", resp, rows, dlc_comparison(rows))
        incomplete.extend(oc.incomplete_runs(resp, "dlc"))
        summary["dlc"] = {"findings": dlc_findings(rows), "amplitude_deg": dlc_cfg.amplitude_deg,
                          "speed_kph": dlc_cfg.speed_kph, "mu": ctx.road_mu if dlc_cfg.mu is None else dlc_cfg.mu}
        results.write_table(run_dir, "dlc_findings", summary["dlc"]["findings"])
        verified.append(("dlc", lambda rows=rows: verification.dlc_target(ctx, dlc_cfg, rows)))
    if verified:
        _verify(run_dir, summary, cfg, ctx, verified, step, manifest)

    lc_cfg = procs.lane_change
    if lc_cfg is not None and lc_cfg.enabled:
        keep, rows, ladders, lc = step("lane_change", lambda p: run_lane_change(ctx, lc_cfg, cfg.vehicle.body, p))
        _write_runs(run_dir, "lane_change", dict(keep), csv)
        results.write_table(run_dir, "lane_change_runs", rows)
        results.write_table(run_dir, "lane_change", ladders)
        summary["tables"]["lane_change_runs"] = rows
        summary["tables"]["lane_change"] = ladders
        summary["lane_change"] = lc
        incomplete.extend(_incomplete_rows(rows, "lane_change"))

    rp_cfg = procs.replay
    if rp_cfg is not None and rp_cfg.enabled:
        series, rows, rp = step("replay", lambda p: run_replay(ctx, rp_cfg, p))
        if series:
            _write_runs(run_dir, "replay", series, csv)
        results.write_table(run_dir, "replay", rows)
        summary["tables"]["replay"] = rows
        summary["replay"] = rp

    if procs.studies is not None:
        summary["studies"] = _run_studies(ctx, procs.studies, run_dir, csv, step, incomplete)

    rob_cfg = procs.robustness
    if rob_cfg is not None and rob_cfg.enabled:
        rows, result = step("robustness", lambda p: run_robustness(
            ctx, rob_cfg, cfg, p, on_partial=lambda part: results.write_table(run_dir, "robustness", part)))
        results.write_table(run_dir, "robustness", rows)
        summary["robustness"] = result
        summary["tables"]["robustness"] = rows
        incomplete.extend(_incomplete_rows(rows, "robustness", key="sample"))

    held_cfg = procs.held_out
    if held_cfg is not None and held_cfg.enabled:
        rows, result = step("held_out", lambda p: run_held_out(ctx, held_cfg, cfg, p))
        results.write_table(run_dir, "held_out", rows)
        summary["held_out"] = result
        summary["tables"]["held_out"] = rows

    if sis_incomplete is not None:
        summary["verdict"] = incomplete_verdict(sis_incomplete + "; no sine-with-dwell series run", swd_cfg, summary)
    elif a_missing is not None:
        summary["verdict"] = a_not_reached_verdict(a_missing, swd_cfg, summary)
    else:
        summary["verdict"] = verdict(summary, swd_cfg, cfg)
    summary["verdict"]["training_set_note"] = training_set_note(summary)
    summary["incomplete_runs"] = incomplete
    summary["simulation_completed"] = not incomplete
    summary["notes"].extend(incomplete_notes(incomplete))
    summary["calibration"] = calibration_checks(summary)
    summary["tables"]["validation"] = validation_rows(summary)
    results.write_table(run_dir, "validation", summary["tables"]["validation"])
    manifest.data["verdict_state"] = summary["verdict"].get("state")
    manifest.data.update(simulation_completed=not incomplete, incomplete_runs=incomplete)
    results.finish(run_dir, manifest.close(), summary)
    return summary


def _verify(run_dir, summary, cfg, ctx, verified, step, manifest) -> None:
    """The numerical verification of the SIS, SwD and DLC runs (``simulation.verify``;
    :mod:`ivdc_bench.procedures.verification`): their rows get the uncertainty columns and are
    written again, ``tables/verification.csv`` every metric at every level (and
    ``verification_outcomes.csv`` every outcome), the summary its ``verification`` block. Off:
    the rows get ``verify_levels`` 1 and the block says so."""
    ver = None
    if cfg.simulation.verify.enabled:
        metrics = uncertainty.with_tolerances(cfg.simulation.verify.tolerances.model_dump(exclude_none=True))
        plain_s = sum((manifest.data["procedures"].get(name) or {}).get("wall_time_s") or 0.0 for name, _ in verified)
        targets = [make() for _, make in verified]
        ver = step("verification", lambda p: verification.verify(ctx, targets, metrics, p, plain_s))
        numeric, outcomes = verification.tables(ver["lines"])
        results.write_table(run_dir, "verification", numeric)
        results.write_table(run_dir, "verification_outcomes", outcomes)
        final_a = ver["columns"].get("sis", {}).get(verification.FINAL_A)
        if final_a is not None:
            summary["sis"].update(a_unc_deg=final_a.get("a_unc_deg"), verify_levels=final_a["verify_levels"])
    for name, _ in verified:
        verification.annotate(summary["tables"][name], {} if ver is None else ver["columns"].get(name, {}))
        results.write_table(run_dir, name, summary["tables"][name])
    summary["verification"] = ver["block"] if ver is not None else verification.disabled_block(
        [name for name, _ in verified])


#: Most runs that could not be completed the summary's notes list one by one.
MAX_INCOMPLETE_NOTES = 20


def _incomplete_rows(rows: list, procedure: str, key: str = "run_id") -> list:
    """The rows of a procedure's table whose run could not be completed (their ``outcome`` an
    outcome of :data:`ivdc_bench.sim.outcomes.CAUSES`), as :func:`outcomes.incomplete_runs` lists them."""
    out = []
    for r in rows:
        o = r.get("outcome")
        if o in oc.CAUSES:
            t = r.get("event_time_s")
            out.append({"procedure": procedure, "run_id": str(r.get(key)), "outcome": o, "cause": oc.CAUSES[o],
                        "component": None, "time_s": t, "evidence": r.get("failure"),
                        "text": r.get("failure") or oc.failure_line(o, t if t is not None else float("nan"), None)})
    return out


def incomplete_notes(incomplete: list) -> list:
    """The summary's notes on the runs that could not be completed (one each, at most
    :data:`MAX_INCOMPLETE_NOTES`)."""
    notes = [f"{r['procedure']} {r['run_id']} could not be completed: {r['text']}"
             for r in incomplete[:MAX_INCOMPLETE_NOTES]]
    if len(incomplete) > MAX_INCOMPLETE_NOTES:
        notes.append(f"... and {len(incomplete) - MAX_INCOMPLETE_NOTES} more runs that could not be completed "
                     "(summary.json: incomplete_runs)")
    return notes


def incomplete_line(summary: dict):
    """The console's line when runs outside the verdict could not be completed (None: none, or the
    verdict itself is INCOMPLETE and says so)."""
    runs = summary.get("incomplete_runs") or []
    if not runs or (summary.get("verdict") or {}).get("state") == "incomplete":
        return None
    first = runs[0]
    procs = ", ".join(dict.fromkeys(r["procedure"] for r in runs))
    return (f"INCOMPLETE: {len(runs)} run{'s' if len(runs) != 1 else ''} could not be completed ({procs}; first: "
            f"{first['procedure']} {first['run_id']}: {first['text']})")


def procedure_line(name: str, out) -> str:
    """The key figure of a finished procedure, for the console: A and its runs, the series'
    counts, the DLC outcomes, the characterization's A and understeer gradient."""
    if name == "sis":
        rows, sis = out[1], out[2]
        a = sis.get("a_deg")
        if sis.get("completed") is False:
            return sis.get("reason") or "could not be completed"
        return f"A = {a:.1f} deg from {len(rows)} runs" if a is not None else f"A not reached ({sis.get('reason')})"
    if name == "characterization":
        k = (out.get("circle") or {}).get("understeer_gradient_deg_per_g")
        a = out.get("a_deg")
        if out.get("incomplete_runs"):
            first = out["incomplete_runs"][0]
            return f"controller off: {len(out['incomplete_runs'])} runs could not be completed " \
                   f"(first: {first['run_id']}: {first['text']})"
        return (f"controller off: A = {a:.2f} deg" if a is not None else "controller off: A not reached") + (
            f", understeer gradient {k:.2f} deg/g" if k is not None and math.isfinite(k) else "")
    if name == "swd":
        verdicts = out[2]["verdicts"]
        line = "; ".join(f"{veh} passes {v['n_passed']} of {v['n_runs']}" for veh, v in verdicts.items())
        return line if out[2].get("completed", True) else f"{line}; {out[2]['reason']}"
    if name == "dlc":
        rows = out[1]
        return ", ".join(f"{r['case']} {r['outcome']}" for r in rows)
    if name in ("robustness", "held_out"):
        return str(out[1].get("text", ""))
    if name == "verification":
        return out["block"]["text"]
    if name == "lane_change":
        return "; ".join(f"{r['case']} mu {r['mu']:g}: " + (f"{r['highest_passed_kph']:g} km/h" if r[
            "highest_passed_kph"] is not None else "none passed") for r in out[2])
    if name == "replay":
        rp = out[2]
        return f"{rp['replayed']} of {rp['logs']} log(s) replayed"
    return ""


def _num(v, spec: str, unit: str = "") -> str:
    """``v`` formatted by ``spec`` with ``unit``; None as an em dash, no "-0.0"."""
    if v is None:
        return "\u2014"
    text = f"{v:{spec}}"
    return (text.lstrip("-") if float(text) == 0.0 else text) + unit


def procedure_run_lines(out) -> list:
    """One console line per run of a finished procedure (``-v``): its id, amplitude or case and
    outcome, and the figures it is judged by (SIS: A; SwD: verdict, ratios, displacement)."""
    rows = out[1] if isinstance(out, tuple) and len(out) > 1 and isinstance(out[1], list) else []
    lines = []
    for r in rows:
        if not isinstance(r, dict) or not r.get("run_id"):
            continue
        outcome = r.get("outcome") or ""
        if "a_regression_deg" in r:
            text = (f"A = {_num(r.get('a_regression_deg'), '.2f', ' deg')}, "
                    f"max |a_y| {_num(r.get('max_abs_ay_g'), '.3f', ' g')}")
        elif "ratio_1_pct" in r or "pass_ratio_1" in r:
            verdict = {True: "pass", False: "fail"}.get(r.get("passed"), "not judged")
            text = (f"{r.get('vehicle')}, {_num(r.get('amplitude_deg'), '.2f', ' deg')}: {verdict}, ratios "
                    f"{_num(r.get('ratio_1_pct'), '.1f', ' %')} / {_num(r.get('ratio_175_pct'), '.1f', ' %')}, "
                    f"Y {_num(r.get('displacement_m'), '.3f', ' m')}")
        elif "rmse_yaw_rate_deg_s" in r:
            text = (f"{r.get('case', '')}: RMSE yaw rate {_num(r.get('rmse_yaw_rate_deg_s'), '.2f', ' deg/s')}, "
                    f"max |side slip| {_num(r.get('max_abs_side_slip_deg'), '.2f', ' deg')}")
        else:
            text = ""
        lines.append(f"{r['run_id']}: " + ", ".join(x for x in (text, outcome) if x))
    return lines


def verdict(summary: dict, swd_cfg, cfg=None) -> dict:
    """The verdict: PASS or FAIL of the controlled vehicle over every SwD run of both series, or
    MARGINAL when no run fails beyond its numerical uncertainty and a run is within it of a limit
    (:func:`ivdc_bench.procedures.uncertainty.series_state`; verification on), or NOT COMPLIANT when the
    configured procedure is not the regulation's
    (:func:`ivdc_bench.regulation.compliance.config_reasons` of ``cfg``; every reason named).

    ``gated`` is False when no gated procedure ran (no SwD, or ``swd.gate: false``); then the
    CLI exits 0 whatever the outcome. ``state`` is pass / fail / marginal / not-compliant / not-gated;
    ``scope`` says which paragraphs the verdict judged and which not.
    """
    reg = regulation_rules(summary["regulation"])
    out_scope = compliance.scope(reg.title, summary.get("controller"))
    swd = summary.get("swd")
    if swd is None:
        study = summary.get("robustness") or summary.get("held_out")
        text = f"NOT GATED: {study['text']}" if study else f"no {reg.title} sine-with-dwell series was run"
        return {"gated": False, "passed": None, "compliant": None, "state": "not-gated", "reasons": [],
                "text": text, "scope": out_scope}
    if swd.get("completed") is False:
        return incomplete_verdict(swd["reason"], swd_cfg, summary)
    v = swd["verdicts"]
    judged = "controlled" if "controlled" in v else next(iter(v))
    passed = bool(v[judged]["passed"])
    enabled = summary["controller"]["enabled"] and summary["controller"]["mode"] == "actuate"
    who = "controlled" if enabled else "uncontrolled (controller off)"
    n_pass, n_runs = v[judged]["n_passed"], v[judged]["n_runs"]
    runs = (f"the {who} vehicle passes {n_pass} of {n_runs} sine-with-dwell runs" if passed else
            f"the {who} vehicle fails {n_runs - n_pass} of {n_runs} sine-with-dwell runs "
            f"(first failing: {v[judged]['first_failing_run_id']})")
    # numerical verification (ivdc_bench.procedures.uncertainty): a run within its uncertainty of a limit is marginal
    numerics = uncertainty.verdict_numerics([r for r in (summary.get("tables") or {}).get("swd", [])
                                             if r.get("vehicle") == judged],
                                            bool((summary.get("verification") or {}).get("enabled")))
    runs = f"{runs}, {numerics['clause']}"
    reasons = [] if cfg is None else compliance.config_reasons(cfg, swd.get("a_deg"), swd.get("amplitudes_deg") or [])
    gated = bool(swd_cfg.gate)
    return {"gated": gated, "passed": passed, "compliant": not reasons,
            "state": compliance.verdict_state(gated, passed, reasons, marginal=numerics["marginal"]),
            "reasons": [r.to_dict() for r in reasons], "judged_vehicle": judged,
            "text": compliance.verdict_text(passed, runs, summary["regulation"], reasons,
                                            marginal=numerics["marginal"]),
            "numerics_verified": numerics["verified"], "marginal_runs": numerics["marginal_run_ids"],
            "uncontrolled_passed": v.get("uncontrolled", {}).get("passed"), "scope": out_scope}


def training_set_note(summary: dict) -> str | None:
    """A line for the verdict when its SwD series ran on the conditions the controller setting was
    tuned on (:func:`ivdc_bench.thesis.calibration.on_training_conditions`): that verdict is the regulation's,
    but as evidence of the controller it is a training-set result."""
    if summary.get("swd") is None or not on_training_conditions(summary):
        return None
    return ("note: the controller setting was tuned on this series (its training set, see the model card): "
            "the evidence beyond it is the held-out validation (ivdc-bench run configs/held_out.yaml)")
def incomplete_verdict(reason: str, swd_cfg, summary: dict) -> dict:
    """The verdict when the simulation the gated procedure needed could not be completed: no
    verdict of the car, state ``incomplete`` (the CLI exits 6), the same keys as :func:`verdict`'s."""
    reg = regulation_rules(summary["regulation"])
    return {"gated": bool(swd_cfg.gate), "passed": None, "compliant": None, "state": "incomplete", "reasons": [],
            "judged_vehicle": None, "completed": False,
            "scope": compliance.scope(reg.title, summary.get("controller")),
            "text": f"INCOMPLETE: the simulation could not be completed, no {reg.title} verdict: {reason}"}


def a_not_reached_verdict(reason: str, swd_cfg, summary: dict) -> dict:
    """The verdict when the SIS gives no A: no SwD series could be run, the vehicle fails (the
    same keys as :func:`verdict`'s, with its scope)."""
    reg = regulation_rules(summary["regulation"])
    gated = bool(swd_cfg.gate)
    return {"gated": gated, "passed": False, "compliant": True,
            "state": compliance.verdict_state(gated, False, []), "reasons": [], "judged_vehicle": None,
            "a_reached": False, "scope": compliance.scope(reg.title, summary.get("controller")),
            "text": f"FAIL: A not reached in the slowly increasing steer, no sine-with-dwell series run ({reason})"}


def _controller_summary(cfg, ctx) -> dict:
    c = cfg.controller
    ivdc = c.type == "ivdc"
    return {"reference_understeer": c.model.understeer_gradient_deg_per_g if ivdc else None,
            "reference_understeer_deg_per_g": reference_understeer(c, ctx.plant_understeer_rad_per_mps2) / DEG * G
            if ivdc else None,
            "plant_understeer_deg_per_g": ctx.plant_understeer_rad_per_mps2 / DEG * G,
            "side_slip_estimator": c.side_slip_estimator.method if ivdc else None,
            "side_slip_estimator_time_constant_s": c.side_slip_estimator.time_constant_s,
            "side_slip_estimator_transient_rate_deg_s": c.side_slip_estimator.transient_rate_deg_s,
            "side_slip_estimator_roll_gradient_deg_per_g":
                estimator_roll_gradient(c, ctx.plant_roll_gradient_rad_per_mps2) / DEG * G if ivdc else None,
            "name": c.name, "enabled": c.enabled, "mode": c.mode, "type": c.type, "class": c.class_,
            "fmu": (c.fmu or {}).get("path"), "gains": _gain_set(c),
            "afs_enabled": c.afs.enabled, "dyc_enabled": c.dyc.enabled,
            "afs_distribution": c.afs.distribution, "weight_yaw": c.afs.weight_yaw,
            "weight_side_slip": c.afs.weight_side_slip, "afs_max_angle_deg": c.afs.max_angle_deg,
            "afs_max_rate_deg_s": c.afs.max_rate_deg_s, "sign_function": c.sign_function,
            "sign_function_b": c.sign_function_b, "dyc_threshold_deg_s": c.dyc.yaw_rate_threshold_deg_s,
            "max_brake_torque_nm": c.dyc.max_brake_torque_nm, "rho_chi": list(c.rho.chi),
            "rho": list(c.rho.rho), "target_side_slip": c.target_side_slip,
            "wheel_selection": c.dyc.wheel_selection, "front_lever": c.dyc.front_lever,
            "afs_deadband_deg_s": c.afs.deadband_deg_s, "afs_anti_windup": c.afs.anti_windup,
            "yaw_rate_target_filter_s": c.yaw_rate_target_filter_s, "afs_residual": c.dyc.afs_residual}


def _gain_set(c) -> str:
    """The IVDC's gain set, or what runs instead of the IVDC (a Python class, an FMU)."""
    if c.type == "python":
        return f"none (Python controller {c.class_})"
    if c.type == "fmu":
        return f"none (FMU controller {(c.fmu or {}).get('path')})"
    return c.gains.name


def run_conditions(cfg) -> dict:
    """The conditions a verdict holds for, shown at the top of the report: speeds, road, mass and
    load, gain set, actuator authority and the controller variant."""
    procs, v, c = cfg.procedures, cfg.vehicle, cfg.controller
    sis = procs.sis if procs.sis is not None and procs.sis.enabled else None
    swd = procs.swd if procs.swd is not None and procs.swd.enabled else None
    return {
        "sis_speed_kph": None if sis is None else sis.speed_kph,
        "sis_runs_per_direction": None if sis is None else sis.runs_per_direction,
        "swd_speed_kph": None if swd is None else swd.speed_kph,
        "swd_longitudinal": None if swd is None else swd.longitudinal,
        "swd_directions": None if swd is None else list(swd.directions),
        "road_mu": cfg.road.mu, "road_bank_deg": cfg.road.bank_deg, "mass_kg": v.mass_kg, "gvwr_kg": v.gvwr_kg,
        "plant": "built-in 8-DOF model" if cfg.plant.type == "builtin" else f"FMU {cfg.plant.fmu.get('path')}",
        "controller": "off" if not c.enabled else (c.mode if c.type == "ivdc" else f"{c.mode}: {c.name}"),
        "gain_set": _gain_set(c),
        "afs_max_angle_deg": c.afs.max_angle_deg, "afs_max_rate_deg_s": c.afs.max_rate_deg_s,
        "variant": {"wheel_selection": c.dyc.wheel_selection, "front_lever": c.dyc.front_lever,
                    "deadband_deg_s": c.afs.deadband_deg_s, "engagement_ramp_deg_s": c.afs.engagement_ramp_deg_s,
                    "anti_windup": c.afs.anti_windup, "yaw_rate_target_filter_s": c.yaw_rate_target_filter_s,
                    "target_side_slip": c.target_side_slip,
                    "reference_understeer": c.model.understeer_gradient_deg_per_g,
                    "side_slip_estimator": c.side_slip_estimator.method,
                    "dyc_threshold_deg_s": c.dyc.yaw_rate_threshold_deg_s, "afs_residual": c.dyc.afs_residual},
    }
