"""Calibration and validation of the default plant against the thesis, as two separate tables.

Calibration is what a model engineer does with a car's characterization tests: the plant's
free parameters are set so that the model reproduces the car's open-loop characterization, and
nothing else. The calibration targets are the thesis's characterization of its car with the
controller off (:data:`CALIBRATION_TARGETS`): the SIS amplitude A by the thesis's method, and
the uncontrolled 1.5A row of Table 5.1. ``scripts/calibrate_plant.py`` solves the one tuned
parameter (the front compliance steer) on A; the 1.5A row is then checked. Everything else the
thesis reports (the controlled rows of Table 5.1, the 270 deg rows, Tables 4.2, 5.2, 5.3) is
validation (:func:`validation_rows`): computed, shown beside the thesis's number with its
tolerance, and never tuned on.

:func:`characterize` runs the characterization on the plant at hand (controller off): the SIS
by the thesis's method, the uncontrolled 1.5A sine with dwell, and the steady-state circle test
for the understeer gradient (:mod:`ivdc_bench.procedures.characterization`).
"""

from __future__ import annotations

import math

from ..procedures.base import ProcedureBase, ProcedureResult, Stage
from ..procedures.characterization import circle_test
from ..procedures.sis import run_sis
from ..procedures.swd import run_swd
from . import values as tv
from .comparison import pick_row

#: (key, what, the thesis's value, tolerance, kind of tolerance) of each calibration target.
CALIBRATION_TARGETS = (
    ("a_deg", "A, SIS with the controller off, thesis method [deg]", tv.SIS_A_DEG, 1.0, "abs"),
    ("peak_1_5a_deg_s", "uncontrolled 1.5A: peak yaw rate [deg/s]", tv.TABLE_5_1[0]["peak_yaw_rate_deg_s"],
     0.10, "rel"),
    ("y_1_5a_m", "uncontrolled 1.5A: lateral displacement at BOS + 1.07 s [m]", tv.TABLE_5_1[0]["displacement_m"],
     0.10, "rel"),
)


def characterize(ctx, cfg, circle: bool = True) -> dict:
    """The controller-off characterization of the plant (see the module docstring); ``circle``
    False skips the circle test."""
    sis_cfg = cfg.procedures.sis.model_copy(update={"controller": "off", "runs_per_direction": 1})
    observe = ctx._replace(controller_actuates=False)
    _, _, sis = run_sis(observe, sis_cfg)
    a = sis["a_threshold_deg"]
    incomplete = [{**r, "procedure": "characterization"} for r in sis.get("incomplete_runs") or []]
    out = {"a_deg": a, "a_regression_deg": sis.get("a_regression_deg"), "peak_1_5a_deg_s": None, "y_1_5a_m": None}
    if a:
        swd_cfg = cfg.procedures.swd.model_copy(update={"directions": ["ccw"], "fixed_amplitudes_deg": [1.5 * a],
                                                        "vehicles": ["uncontrolled"]})
        _, rows, swd = run_swd(observe, swd_cfg, a, cfg.simulation.spin_heading_deg)
        out["peak_1_5a_deg_s"], out["y_1_5a_m"] = rows[0].get("peak_yaw_rate_deg_s"), rows[0].get("displacement_m")
        incomplete += [{**r, "procedure": "characterization"} for r in swd["incomplete_runs"]]
    circle_runs = []
    out["circle"] = circle_test(observe, incomplete=circle_runs) if circle else None
    out["incomplete_runs"] = incomplete + [{**r, "procedure": "characterization"} for r in circle_runs]
    return out


def _within(ours, thesis, tol, kind):
    if ours is None:
        return False
    return abs(ours - thesis) <= (tol if kind == "abs" else tol * abs(thesis))


def _tol_text(tol, kind, unit=""):
    return f"+/- {tol:g}{unit}" if kind == "abs" else f"+/- {100 * tol:g} %"


def calibration_rows(char: dict) -> list[dict]:
    """The calibration table: each target, the thesis's value, ours, the tolerance, whether met."""
    rows = []
    for key, what, thesis, tol, kind in CALIBRATION_TARGETS:
        ours = char.get(key)
        rows.append({"target": what, "thesis": thesis, "ours": ours, "tolerance": _tol_text(tol, kind),
                     "met": _within(ours, thesis, tol, kind)})
    if char.get("circle") is None:
        return rows
    rows.append({"target": "understeer gradient, circle test ISO 4138, R = 100 m [deg/g] (a result, not a target; "
                           "the thesis's A implies about 2)", "thesis": None,
                 "ours": char["circle"]["understeer_gradient_deg_per_g"], "tolerance": "", "met": None})
    return rows


#: The two sets a claim of the validation table belongs to (its ``set`` column).
SET_TRAINING, SET_HELD_OUT = "training", "held-out"


def on_training_conditions(summary) -> bool:
    """Whether this run's SwD series ran on the conditions its controller setting was tuned on
    (the tuning record's ``conditions``: speed, road mu, mass; ``summary``: a
    :class:`~ivdc_bench.results.summary.Summary`): then its SwD results were constraints or the
    objective of that tuning, not evidence."""
    cond = ((summary.model_card or {}).get("tuning") or {}).get("conditions")
    tc = summary.test_conditions or {}
    if not cond or tc.get("swd_speed_kph") is None:
        return False
    return (abs(tc["swd_speed_kph"] - cond["speed_kph"]) < 1e-9 and abs(tc["road_mu"] - cond["mu"]) < 1e-9
            and abs(tc["mass_kg"] - cond["mass_kg"]) < 1e-9)


def validation_rows(summary) -> list[dict]:
    """The thesis's Table 5.1 and 5.3 claims beside ours, each with the tolerance it is checked to
    and its ``set``: "training" where the claim is judged on runs the controller setting was tuned
    on (:func:`on_training_conditions`: the SwD series then), "held-out" where no tuning saw them
    (the double lane changes, and the SwD series off the training conditions); on the runs that
    were completed."""
    from ..sim.outcome_names import completed

    swd = [r for r in summary.table("swd") if completed(r.get("outcome"))]
    dlc = {r["case"]: r for r in summary.table("dlc") if completed(r.get("outcome"))}
    t51, t53 = tv.TABLE_5_1, {r["case"]: r for r in tv.TABLE_5_3}
    out = []
    swd_set = SET_TRAINING if on_training_conditions(summary) else SET_HELD_OUT

    def add(claim, thesis, ours, tolerance, met, kind=None):
        out.append({"claim": claim, "set": kind or swd_set, "thesis": thesis, "ours": ours,
                    "tolerance": tolerance, "met": None if ours is None else bool(met)})

    top, first = pick_row(swd, "controlled", last=True), pick_row(swd, "controlled")
    unc_top, unc_first = pick_row(swd, "uncontrolled", last=True), pick_row(swd, "uncontrolled")
    if top:
        p, y = top["peak_yaw_rate_deg_s"], top["displacement_m"]
        add(f"controlled {top['amplitude_deg']:.0f} deg: peak yaw rate [deg/s]", t51[3]["peak_yaw_rate_deg_s"], p,
            "+/- 15 %", _within(p, t51[3]["peak_yaw_rate_deg_s"], 0.15, "rel"))
        add(f"controlled {top['amplitude_deg']:.0f} deg: ratio at COS + 1 s [%]", t51[3]["ratio_1_pct"],
            top["ratio_1_pct"], "< 1 %", abs(top["ratio_1_pct"]) < 1.0)
        add(f"controlled {top['amplitude_deg']:.0f} deg: Y(1.07 s) [m]", t51[3]["displacement_m"], y, "+/- 10 %",
            _within(y, t51[3]["displacement_m"], 0.10, "rel"))
    if first and unc_first:
        add("1.5A: the controlled peak yaw rate at least the uncontrolled's [deg/s]",
            f"{t51[1]['peak_yaw_rate_deg_s']:.2f} vs {t51[0]['peak_yaw_rate_deg_s']:.2f}",
            f"{first['peak_yaw_rate_deg_s']:.2f} vs {unc_first['peak_yaw_rate_deg_s']:.2f}",
            "|controlled| >= |uncontrolled|",
            abs(first["peak_yaw_rate_deg_s"]) >= abs(unc_first["peak_yaw_rate_deg_s"]))
    if unc_top and unc_first:
        add("uncontrolled: passes 1.5A, fails the top amplitude", "passes / fails (98.35 %)",
            f"{'passes' if unc_first['passed'] else 'fails'} / {'fails' if not unc_top['passed'] else 'passes'}",
            "both", bool(unc_first["passed"]) and not unc_top["passed"], SET_HELD_OUT)   # no controller acts
    if dlc:
        none = dlc.get("none")
        if none:
            add("DLC: without a controller the car spins", "spins", none["outcome"], "spin-out",
                none["outcome"] == "spin-out", SET_HELD_OUT)
        if "afs" in dlc:
            add("DLC AFS only: the car does not spin", "no spin", dlc["afs"]["outcome"], "no spin-out",
                dlc["afs"]["outcome"] != "spin-out", SET_HELD_OUT)
        for case in ("afs", "afs_dyc"):
            if case in dlc:
                v = dlc[case]["rmse_yaw_rate_deg_s"]
                add(f"DLC {case.upper().replace('_', '+')}: yaw-rate RMSE [deg/s]", t53[case]["rmse_yaw_rate_deg_s"], v,
                    "< 2.5", v < 2.5, SET_HELD_OUT)
        if "dyc" in dlc and "afs" in dlc and "afs_dyc" in dlc:
            d = dlc["dyc"]["rmse_yaw_rate_deg_s"]
            best = max(dlc["afs"]["rmse_yaw_rate_deg_s"], dlc["afs_dyc"]["rmse_yaw_rate_deg_s"])
            add("DLC DYC: yaw-rate RMSE at least 3x AFS's and AFS+DYC's [deg/s]", t53["dyc"]["rmse_yaw_rate_deg_s"], d,
                ">= 3x", d >= 3 * best, SET_HELD_OUT)
    for r in summary.table("held_out"):
        add(f"held-out {r['variant']}: FMVSS 126, {r['runs_passed']} of {r['runs']} runs pass "
            f"(whole-window yaw rate up to {r['max_window_ratio_to_bound']:.3f} x eq. 4.6's bound)",
            "-", "passes" if r["passed"] else "fails", "every run passes", bool(r["passed"]), SET_HELD_OUT)
    return out


class CharacterizationProcedure(ProcedureBase):
    """The plant's characterization with the controller off (:func:`characterize`) as a procedure of
    the registry: the calibration's evidence, run whenever the SIS runs."""

    name = "characterization"
    title = "the characterization"
    section_name = "sis"

    def run(self, stage: Stage, section) -> ProcedureResult:
        char = characterize(stage.ctx, stage.cfg)
        return ProcedureResult("characterization", block=char, tables={"calibration": calibration_rows(char)},
                               files={} if char["circle"] is None else {"circle_test": char["circle"]["points"]},
                               incomplete_runs=list(char.get("incomplete_runs") or []))

    def line(self, result: ProcedureResult) -> str:
        out = result.block
        k = (out.get("circle") or {}).get("understeer_gradient_deg_per_g")
        a = out.get("a_deg")
        if out.get("incomplete_runs"):
            first = out["incomplete_runs"][0]
            return f"controller off: {len(out['incomplete_runs'])} runs could not be completed " \
                   f"(first: {first['run_id']}: {first['text']})"
        return (f"controller off: A = {a:.2f} deg" if a is not None else "controller off: A not reached") + (
            f", understeer gradient {k:.2f} deg/g" if k is not None and math.isfinite(k) else "")
