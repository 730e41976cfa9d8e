"""The run's verdict from its summary: PASS / FAIL / MARGINAL / NOT COMPLIANT of the gated
procedure (the controlled vehicle over the SwD series), NOT GATED when none ran, INCOMPLETE when
its simulation could not be completed, FAIL when the SIS gave no A; and the summary's lines on
the runs that could not be completed.

Each function reads a :class:`~ivdc_bench.results.summary.Summary` by attribute (its
``swd`` block, its tables, its controller and verification blocks).
"""

from __future__ import annotations

from ..regulation import compliance
from ..regulation.rules import regulation_rules
from ..thesis.calibration import on_training_conditions
from . import uncertainty

#: Most runs that could not be completed the summary's notes list one by one.
MAX_INCOMPLETE_NOTES = 20


def verdict(summary, swd_cfg, cfg=None) -> dict:
    """The verdict: PASS or FAIL of the controlled vehicle over every SwD run of both series, or
    MARGINAL when no run fails beyond its numerical uncertainty and a run is within it of a limit
    (:func:`ivdc_bench.procedures.uncertainty.series_state`; verification on), or NOT COMPLIANT when the
    configured procedure is not the regulation's
    (:func:`ivdc_bench.regulation.compliance.config_reasons` of ``cfg``; every reason named).

    ``gated`` is False when no gated procedure ran (no SwD, or ``swd.gate: false``); then the
    CLI exits 0 whatever the outcome. ``state`` is pass / fail / marginal / not-compliant / not-gated;
    ``scope`` says which paragraphs the verdict judged and which not.
    """
    reg = regulation_rules(summary.regulation)
    out_scope = compliance.scope(reg.title, summary.controller)
    swd = summary.block("swd")
    if swd is None:
        study = summary.block("robustness") or summary.block("held_out")
        text = f"NOT GATED: {study['text']}" if study else f"no {reg.title} sine-with-dwell series was run"
        return {"gated": False, "passed": None, "compliant": None, "state": "not-gated", "reasons": [],
                "text": text, "scope": out_scope}
    if swd.get("completed") is False:
        return incomplete_verdict(swd["reason"], swd_cfg, summary)
    v = swd["verdicts"]
    judged = "controlled" if "controlled" in v else next(iter(v))
    passed = bool(v[judged]["passed"])
    enabled = summary.controller["enabled"] and summary.controller["mode"] == "actuate"
    who = "controlled" if enabled else "uncontrolled (controller off)"
    n_pass, n_runs = v[judged]["n_passed"], v[judged]["n_runs"]
    runs = (f"the {who} vehicle passes {n_pass} of {n_runs} sine-with-dwell runs" if passed else
            f"the {who} vehicle fails {n_runs - n_pass} of {n_runs} sine-with-dwell runs "
            f"(first failing: {v[judged]['first_failing_run_id']})")
    # numerical verification (ivdc_bench.procedures.uncertainty): a run within its uncertainty of a limit is marginal
    numerics = uncertainty.verdict_numerics([r for r in summary.table("swd") if r.get("vehicle") == judged],
                                            bool((summary.block("verification") or {}).get("enabled")))
    runs = f"{runs}, {numerics['clause']}"
    reasons = [] if cfg is None else compliance.config_reasons(cfg, swd.get("a_deg"), swd.get("amplitudes_deg") or [])
    gated = bool(swd_cfg.gate)
    return {"gated": gated, "passed": passed, "compliant": not reasons,
            "state": compliance.verdict_state(gated, passed, reasons, marginal=numerics["marginal"]),
            "reasons": [r.to_dict() for r in reasons], "judged_vehicle": judged,
            "text": compliance.verdict_text(passed, runs, summary.regulation, reasons,
                                            marginal=numerics["marginal"]),
            "numerics_verified": numerics["verified"], "marginal_runs": numerics["marginal_run_ids"],
            "uncontrolled_passed": v.get("uncontrolled", {}).get("passed"), "scope": out_scope}


def training_set_note(summary) -> str | None:
    """A line for the verdict when its SwD series ran on the conditions the controller setting was
    tuned on (:func:`ivdc_bench.thesis.calibration.on_training_conditions`): that verdict is the regulation's,
    but as evidence of the controller it is a training-set result."""
    if summary.block("swd") is None or not on_training_conditions(summary):
        return None
    return ("note: the controller setting was tuned on this series (its training set, see the model card): "
            "the evidence beyond it is the held-out validation (ivdc-bench run configs/held_out.yaml)")


def incomplete_verdict(reason: str, swd_cfg, summary) -> dict:
    """The verdict when the simulation the gated procedure needed could not be completed: no
    verdict of the car, state ``incomplete`` (the CLI exits 6), the same keys as :func:`verdict`'s."""
    reg = regulation_rules(summary.regulation)
    return {"gated": bool(swd_cfg.gate), "passed": None, "compliant": None, "state": "incomplete", "reasons": [],
            "judged_vehicle": None, "completed": False,
            "scope": compliance.scope(reg.title, summary.controller),
            "text": f"INCOMPLETE: the simulation could not be completed, no {reg.title} verdict: {reason}"}


def a_not_reached_verdict(reason: str, swd_cfg, summary) -> dict:
    """The verdict when the SIS gives no A: no SwD series could be run, the vehicle fails (the
    same keys as :func:`verdict`'s, with its scope)."""
    reg = regulation_rules(summary.regulation)
    gated = bool(swd_cfg.gate)
    return {"gated": gated, "passed": False, "compliant": True,
            "state": compliance.verdict_state(gated, False, []), "reasons": [], "judged_vehicle": None,
            "a_reached": False, "scope": compliance.scope(reg.title, summary.controller),
            "text": f"FAIL: A not reached in the slowly increasing steer, no sine-with-dwell series run ({reason})"}


def run_verdict(summary, swd_cfg, cfg, swd_missing=None) -> dict:
    """The verdict of a run (:func:`verdict`), or, when the SwD series was not run because the SIS
    gave no A (``swd_missing``: its :class:`~ivdc_bench.procedures.base.Missing`), INCOMPLETE (the
    SIS could not be completed) or FAIL (A not reached); with its training-set note."""
    if swd_missing is not None and swd_missing.incomplete:
        out = incomplete_verdict(swd_missing.reason + "; no sine-with-dwell series run", swd_cfg, summary)
    elif swd_missing is not None:
        out = a_not_reached_verdict(swd_missing.detail or swd_missing.reason, swd_cfg, summary)
    else:
        out = verdict(summary, swd_cfg, cfg)
    out["training_set_note"] = training_set_note(summary)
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


def incomplete_line(summary):
    """The console's line when runs outside the verdict could not be completed (None: none, or the
    verdict itself is INCOMPLETE and says so)."""
    runs = summary.incomplete_runs or []
    if not runs or (summary.verdict or {}).get("state") == "incomplete":
        return None
    first = runs[0]
    procs = ", ".join(dict.fromkeys(r["procedure"] for r in runs))
    return (f"INCOMPLETE: {len(runs)} run{'s' if len(runs) != 1 else ''} could not be completed ({procs}; first: "
            f"{first['procedure']} {first['run_id']}: {first['text']})")
