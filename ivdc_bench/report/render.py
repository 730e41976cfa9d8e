"""The HTML report, rendered from a results directory on disk alone.

``render_report(run_dir)`` reads ``manifest.json``, ``summary.json`` and the time series the
figures need (:mod:`ivdc_bench.results`), builds the tables and figures
(:mod:`ivdc_bench.report.figures`) and renders ``templates/report.html.j2`` into one
self-contained HTML page: the CSS is inlined, every figure is an inline SVG, and the page
loads no remote resource. ``write_report`` writes it atomically (default
``run_dir/report.html``).

Jinja2 autoescaping is on: names and descriptions come from a user's YAML. Only the SVGs this
module generates and the package's own stylesheet are marked safe.

Sections (each an ``id``): ``verdict``, ``sis``, ``swd``, ``dlc``, ``studies`` (one
sub-section ``study-<key>`` per study of the thesis that ran), ``robustness``, ``model-card``,
``provenance``. A procedure that did not run has no section.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Iterable, NamedTuple, Optional

import yaml
from jinja2 import Environment, PackageLoader, StrictUndefined
from markupsafe import Markup

from .. import results
from .. import thesis_values as tv
from ..errors import ResultsError
from ..regulation import rules
from . import figures

#: Default file name of the report inside a results directory.
REPORT_NAME = "report.html"

_T1 = f"{rules.YAW_RATIO_1_DELAY_S:.2f}"             # "1.00": the S5.2.1 instant after COS [s]
_T175 = f"{rules.YAW_RATIO_175_DELAY_S:.2f}"         # "1.75": the S5.2.2 instant after COS [s]
_TDISP = f"{rules.LATERAL_DISPLACEMENT_TIME_S:.2f}"  # "1.07": the S5.2.3 instant after BOS [s]

#: The regulation's numbers as the report states them (display units: g, deg, %, s, m), from
#: :mod:`ivdc_bench.regulation.rules`; the template reads them as ``rule.<name>``.
RULE_TEXT = {
    "target_g": f"{rules.SIS_TARGET_G:g}",
    "resolution_deg": f"{rules.SIS_AMPLITUDE_RESOLUTION_DEG:g}",
    "ratio_1_pct": f"{100.0 * rules.YAW_RATIO_1_LIMIT:g}",
    "ratio_175_pct": f"{100.0 * rules.YAW_RATIO_175_LIMIT:g}",
    "cos_1": f"COS + {rules.YAW_RATIO_1_DELAY_S:.2f} s",
    "cos_175": f"COS + {rules.YAW_RATIO_175_DELAY_S:.2f} s",
    "bos_disp": f"BOS + {rules.LATERAL_DISPLACEMENT_TIME_S:.2f} s",
    "responsiveness_factor": f"{rules.RESPONSIVENESS_MIN_AMPLITUDE_FACTOR:g}",
    "displacement_light_m": f"{rules.LATERAL_DISPLACEMENT_LIMIT_LIGHT_M:g}",
}

DASH = "\u2014"


# ----------------------------------------------------------------------------- formatting

def fmt(value: Any, digits: int = 4) -> str:
    """A number for a table: ``digits`` significant digits, None/NaN as an em dash.

    Integers print as integers, large numbers without an exponent, booleans as yes/no.
    """
    if value is None:
        return DASH
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return DASH
        if value == 0.0:
            return "0"
        if abs(value) >= 10 ** digits:
            return f"{value:.0f}"
        return f"{value:.{digits}g}"
    if isinstance(value, (list, tuple)):
        return ", ".join(fmt(v, digits) for v in value)
    text = str(value)
    return text if text else DASH


class Cell(NamedTuple):
    text: str
    cls: str = ""


class Table(NamedTuple):
    caption: str
    headers: list
    rows: list            # list of (row_class, [Cell, ...])
    cls: str = "data"
    id: str = ""


def _cell(value, digits=4) -> Cell:
    return Cell(fmt(value, digits), "num" if isinstance(value, (int, float)) and not isinstance(value, bool) else "")


def _pass_cell(value, applies=True) -> Cell:
    if not applies or value is None:
        return Cell("n/a", "na")
    return Cell("pass", "pass") if bool(value) else Cell("fail", "fail")


def _holds_cell(value) -> Cell:
    if value is None:
        return Cell("not checked", "na")
    return Cell("holds", "pass") if bool(value) else Cell("does not hold", "fail")


def _outcome_cell(value) -> Cell:
    if value is None:
        return Cell(DASH, "na")
    text = str(value)
    return Cell(text, "ok" if text == "ok" else "fail")


def _table(caption, columns, rows, *, cls="data", id="", row_class=None) -> Table:
    """``columns``: (header, function row -> Cell | value)."""
    body = []
    for r in rows:
        cells = []
        for _, get in columns:
            v = get(r)
            cells.append(v if isinstance(v, Cell) else _cell(v))
        body.append((row_class(r) if row_class else "", cells))
    return Table(caption, [h for h, _ in columns], body, cls, id)


def _g(key):
    return lambda r: r.get(key)


# ----------------------------------------------------------------------------- sections

def _verdict(summary: dict) -> dict:
    v = summary.get("verdict") or {}
    gated = bool(v.get("gated"))
    passed = v.get("passed")
    if gated and passed is True:
        state, label = "pass", "PASS"
    elif gated and passed is False:
        state, label = "fail", "FAIL"
    else:
        state, label = "not-gated", "NOT GATED"
    c = summary.get("controller") or {}
    baseline = None
    swd = summary.get("swd") or {}
    unc = (swd.get("verdicts") or {}).get("uncontrolled")
    if unc and v.get("judged_vehicle") != "uncontrolled":
        baseline = (f"{'passes' if unc.get('passed') else 'fails'}: {unc.get('n_passed')} of {unc.get('n_runs')} "
                    f"runs pass, {unc.get('spin_outs', 0)} spin-out{'' if unc.get('spin_outs') == 1 else 's'}")
    return {
        "state": state, "label": label, "text": v.get("text", ""), "gated": gated,
        "regulation": rules.REGULATIONS[summary["regulation"]].title
        if summary.get("regulation") in rules.REGULATIONS else (summary.get("regulation") or DASH),
        "controller": c, "baseline": baseline,
        "afs_angle": fmt(c.get("afs_max_angle_deg")), "afs_rate": fmt(c.get("afs_max_rate_deg_s")),
        "weights": f"w_yaw {fmt(c.get('weight_yaw'))}, w_side_slip {fmt(c.get('weight_side_slip'))}",
        "dyc_threshold": fmt(c.get("dyc_threshold_deg_s")), "max_brake": fmt(c.get("max_brake_torque_nm")),
    }


def _sis(run_dir: Path, summary: dict, notes: list) -> Optional[dict]:
    sis = summary.get("sis")
    if not sis:
        return None
    tables = summary.get("tables", {})
    thesis = _table(
        "A by the regulation's method and by the thesis's, beside the thesis's published A",
        [("quantity", _g("quantity")), ("source", _g("source")), ("A [deg]", _g("a_deg"))],
        tables.get("sis_thesis", []), id="table-sis-thesis", row_class=lambda r: f"src-{r.get('source')}")
    rows = tables.get("sis", [])
    per_run = _table(
        f"SIS runs: A per run by linear regression of handwheel angle on lateral acceleration at "
        f"{RULE_TEXT['target_g']} g",
        [("run", _g("run_id")), ("direction", _g("direction")), ("outcome", lambda r: _outcome_cell(r.get("outcome"))),
         ("max |a_y| [g]", _g("max_abs_ay_g")), ("slope [deg/g]", _g("slope_deg_per_g")),
         ("intercept [deg]", _g("intercept_deg")),
         ("fit window [g]", lambda r: f"{fmt(r.get('window_low_g'))}\u2013{fmt(r.get('window_high_g'))}"),
         ("fit points", _g("fit_points")), ("A, regression [deg]", _g("a_regression_deg")),
         (f"A, first crossing of {RULE_TEXT['target_g']} g [deg]", _g("a_threshold_deg")),
         (f"t at {RULE_TEXT['target_g']} g [s]", _g("t_threshold_s")),
         ("notes", _g("notes"))],
        rows, id="table-sis")
    runs = {}
    for r in rows:
        try:
            runs[r["run_id"]] = results.read_timeseries(run_dir, "sis", r["run_id"])
        except ResultsError as e:
            notes.append(str(e))
    measured = summary.get("source") == "measured"
    svg = figures.sis_regression(runs, rows, sis.get("a_deg"), None if measured else tv.SIS_A_DEG)
    return {"sis": sis, "a": fmt(sis.get("a_deg")), "measured": measured,
            "thesis_a": fmt(tv.SIS_A_DEG), "thesis_method": tv.SIS_METHOD,
            "thesis_table": thesis, "table": per_run, "figure": Markup(svg),
            "speed": fmt(sis.get("speed_kph")), "rate": fmt(sis.get("steer_rate_deg_s"))}


_SWD_COLUMNS = [
    ("run", _g("run")), ("series", _g("series")), ("amplitude [deg]", _g("amplitude_deg")),
    ("amplitude / A", lambda r: Cell(fmt(r.get("amplitude_over_a"), 3), "num")),
    ("peak yaw rate [deg/s]", _g("peak_yaw_rate_deg_s")),
    (f"r(COS+{_T1}) [deg/s]", _g("yaw_rate_cos_1_deg_s")), (f"r(COS+{_T175}) [deg/s]", _g("yaw_rate_cos_175_deg_s")),
    (f"Y(BOS+{_TDISP}) [m]", _g("displacement_m")),
    (f"ratio {_T1} [%]", _g("ratio_1_pct")), (f"ratio {_T175} [%]", _g("ratio_175_pct")),
    (f"ratio {_T1} \u2264 {RULE_TEXT['ratio_1_pct']} %", lambda r: _pass_cell(r.get("pass_ratio_1"))),
    (f"ratio {_T175} \u2264 {RULE_TEXT['ratio_175_pct']} %",
     lambda r: _pass_cell(r.get("pass_ratio_175"))),
    ("respon\u00adsiveness", lambda r: _pass_cell(r.get("pass_responsiveness"), bool(r.get("responsiveness_applies")))),
    ("verdict", lambda r: _pass_cell(r.get("passed"))),
    ("outcome", lambda r: _outcome_cell(r.get("outcome"))),
]

_VEHICLE_TITLES = {"controlled": "vehicle with the controller", "uncontrolled": "vehicle without the controller (baseline)"}


def _ordered(values: Iterable) -> list:
    out = []
    for v in values:
        if v not in out:
            out.append(v)
    return out


def _selected_runs(rows: list, verdicts: dict) -> list:
    """Per-run time histories: per vehicle and series the first run and the largest amplitude,
    plus the first failing run of each vehicle."""
    chosen = []
    for vehicle in _ordered(r.get("vehicle") for r in rows):
        vrows = [r for r in rows if r.get("vehicle") == vehicle]
        for series in _ordered(r.get("series") for r in vrows):
            srows = sorted((r for r in vrows if r.get("series") == series), key=lambda r: (r.get("run") or 0))
            if not srows:
                continue
            first = srows[0]
            largest = max(srows, key=lambda r: (r.get("amplitude_deg") or 0.0, r.get("run") or 0))
            for r in (first, largest):
                if r["run_id"] not in chosen:
                    chosen.append(r["run_id"])
        failing = (verdicts.get(vehicle) or {}).get("first_failing_run_id")
        if failing is None:
            failing = next((r["run_id"] for r in vrows if r.get("passed") is False), None)
        if failing is not None and failing not in chosen:
            chosen.append(failing)
    order = {r["run_id"]: i for i, r in enumerate(rows)}
    return sorted(chosen, key=lambda rid: order.get(rid, len(order)))


def _swd(run_dir: Path, summary: dict, notes: list) -> Optional[dict]:
    swd = summary.get("swd")
    if not swd:
        return None
    tables = summary.get("tables", {})
    rows = tables.get("swd", [])
    verdicts = swd.get("verdicts") or {}
    a_deg = swd.get("a_deg")
    vehicles = []
    for vehicle in _ordered(r.get("vehicle") for r in rows):
        vrows = [r for r in rows if r.get("vehicle") == vehicle]
        series = _ordered(r.get("series") for r in vrows)
        vrows.sort(key=lambda r: (series.index(r.get("series")), r.get("run") or 0))
        v = verdicts.get(vehicle) or {}
        title = _VEHICLE_TITLES.get(vehicle, str(vehicle))
        caption = (f"Sine with dwell, {title}: both series (Table 5.1 layout); "
                   f"{v.get('n_passed', DASH)} of {v.get('n_runs', DASH)} runs pass")
        table = _table(caption, _SWD_COLUMNS, vrows, cls="data swd-runs", id=f"table-swd-{vehicle}",
                       row_class=lambda r: "row-fail" if r.get("passed") is False else "")
        run_notes = [(r["run_id"], r["notes"]) for r in vrows if r.get("notes")]
        vehicles.append({"name": vehicle, "title": title, "table": table, "verdict": v, "notes": run_notes,
                         "passed": v.get("passed")})
    thesis = _table(
        "Table 5.1 beside ours: the thesis's 1.5A and 270 deg runs (counter-clockwise series)",
        [("source", _g("source")), ("case", _g("case")), ("amplitude [deg]", _g("amplitude_deg")),
         ("peak yaw rate [deg/s]", _g("peak_yaw_rate_deg_s")), (f"r(COS+{_T1}) [deg/s]", _g("yaw_rate_cos_1_deg_s")),
         (f"r(COS+{_T175}) [deg/s]", _g("yaw_rate_cos_175_deg_s")), (f"Y(BOS+{_TDISP}) [m]", _g("displacement_m")),
         (f"ratio {_T1} [%]", _g("ratio_1_pct")), (f"ratio {_T175} [%]", _g("ratio_175_pct")),
         ("run verdict", lambda r: _pass_cell(r.get("passed")) if r.get("source") != "thesis" else Cell(DASH, "na")),
         ("outcome", lambda r: _outcome_cell(r.get("outcome")))],
        tables.get("swd_thesis", []), id="table-swd-thesis", row_class=lambda r: f"src-{r.get('source')}")
    by_id = {r["run_id"]: r for r in rows}
    histories = []
    for rid in _selected_runs(rows, verdicts):
        r = by_id[rid]
        try:
            ts = results.read_timeseries(run_dir, "swd", rid)
        except ResultsError as e:
            notes.append(str(e))
            continue
        histories.append({"run_id": rid, "vehicle": r.get("vehicle"), "series": r.get("series"),
                          "amplitude": fmt(r.get("amplitude_deg")), "passed": r.get("passed"),
                          "figure": Markup(figures.swd_time_history(ts, r, a_deg))})
    limit = next((r.get("displacement_limit_m") for r in rows if r.get("displacement_limit_m") is not None),
                 figures.DISPLACEMENT_LIMIT_M)
    return {"swd": swd, "a": fmt(a_deg),
            "five_a": fmt(rules.RESPONSIVENESS_MIN_AMPLITUDE_FACTOR * a_deg if a_deg is not None else None),
            "n_amplitudes": len(swd.get("amplitudes_deg") or []),
            "amplitudes": fmt(swd.get("amplitudes_deg") or []), "vehicles": vehicles, "thesis_table": thesis,
            "ratio_figure": Markup(figures.swd_ratios(rows)),
            "displacement_figure": Markup(figures.swd_displacement(rows, a_deg)),
            "histories": histories, "displacement_limit": fmt(limit)}


def _dlc(run_dir: Path, summary: dict, notes: list) -> Optional[dict]:
    dlc = summary.get("dlc")
    if not dlc:
        return None
    tables = summary.get("tables", {})
    rows = tables.get("dlc", [])
    thesis = _table(
        "Table 5.3 beside ours: RMSE by eq. 4.37 over the run, mean speed, max lateral acceleration",
        [("source", _g("source")), ("case", _g("case")), ("AFS / DYC", _g("afs_dyc")),
         ("RMSE yaw rate [deg/s]", _g("rmse_yaw_rate_deg_s")), ("RMSE side slip [deg]", _g("rmse_side_slip_deg")),
         ("RMSE side-slip estimator [deg]", _g("rmse_side_slip_estimator_deg")),
         ("RMSE side-slip-rate estimator [deg/s]", _g("rmse_side_slip_rate_estimator_deg_s")),
         ("mean speed [km/h]", _g("mean_speed_kph")), ("max |a_y| [g]", _g("max_abs_ay_g")),
         ("outcome", lambda r: _outcome_cell(r.get("outcome")))],
        tables.get("dlc_thesis", []), id="table-dlc-thesis", row_class=lambda r: f"src-{r.get('source')}")
    ours = _table(
        "DLC runs on our plant: outcome and end state",
        [("run", _g("run_id")), ("case", _g("case")), ("AFS acts", _g("afs_actuated")),
         ("DYC acts", _g("dyc_actuated")), ("max |side slip| [deg]", _g("max_abs_side_slip_deg")),
         ("final y [m]", _g("final_lateral_position_m")), ("final heading [deg]", _g("final_heading_deg")),
         ("outcome", lambda r: _outcome_cell(r.get("outcome"))), ("event at [s]", _g("event_time_s"))],
        rows, id="table-dlc")
    findings = [{"thesis": f.get("thesis", f.get("finding")), "ours": f.get("ours", ""), "holds": _holds_cell(f.get("holds"))}
                for f in dlc.get("findings", [])]
    cases, case_rows = {}, {}
    for r in rows:
        try:
            cases[r["case"]] = results.read_timeseries(run_dir, "dlc", r["run_id"])
            case_rows[r["case"]] = r
        except ResultsError as e:
            notes.append(str(e))
    mu = dlc.get("mu")
    max_angle = (summary.get("controller") or {}).get("afs_max_angle_deg")
    figs = [
        ("Yaw rate vs desired yaw rate", figures.dlc_yaw_rate(cases, case_rows)),
        ("Side slip with the bounds of eq. 4.7", figures.dlc_side_slip(cases, mu, case_rows)),
        ("Phase plane with the stable region of eq. 4.8", figures.dlc_phase_plane(cases, case_rows)),
        ("Trajectory", figures.dlc_trajectory(cases, case_rows)),
        ("Brake torques", figures.dlc_brake_torques(cases, case_rows)),
        ("AFS correction", figures.dlc_afs_correction(cases, case_rows, max_angle)),
    ] if cases else []
    return {"dlc": dlc, "thesis_table": thesis, "table": ours, "findings": findings,
            "amplitude": fmt(dlc.get("amplitude_deg")), "speed": fmt(dlc.get("speed_kph")), "mu": fmt(mu),
            "figures": [{"caption": c, "svg": Markup(s)} for c, s in figs]}


# ----------------------------------------------------------------------------- studies

_RMSE_COLUMNS = [("RMSE yaw rate [deg/s]", "rmse_yaw_rate_deg_s"), ("RMSE side slip [deg]", "rmse_side_slip_deg"),
                 ("RMSE side-slip estimator [deg]", "rmse_side_slip_estimator_deg"),
                 ("RMSE side-slip-rate estimator [deg/s]", "rmse_side_slip_rate_estimator_deg_s")]

#: Per study: the key matching a thesis row to ours, and the table columns (header, row key).
STUDY_LAYOUTS = {
    "steering_ratio": ("test", [("test", "test"), ("setting", "setting"), ("speed [km/h]", "speed_kph"),
                                ("steering ratio [-]", "steering_ratio"), ("max |a_y| [g]", "max_abs_ay_g"),
                                ("outcome", "outcome")]),
    "cornering_stiffness": ("set", [("test", "test"), ("set", "set"), ("description", "description"),
                                    ("C_f [N/rad]", "cf_n_per_rad"), ("C_r [N/rad]", "cr_n_per_rad"),
                                    ("RMSE yaw rate [deg/s]", "rmse_yaw_rate_deg_s"),
                                    ("samples with |alpha| below the guard", "singular_samples"), ("note", "note")]),
    "afs_weights": ("weight_yaw", [("AFS coefficients w1, w2", "afs_coefficients")] + _RMSE_COLUMNS
                    + [("mean speed [km/h]", "mean_speed_kph"), ("max |a_y| [g]", "max_abs_ay_g"),
                       ("outcome", "outcome")]),
    "target_side_slip": ("case", [("case", "case"), ("outcome", "outcome"),
                                  ("peak |y| [m]", "peak_lateral_position_m"), ("final y [m]", "final_lateral_position_m")]
                         + _RMSE_COLUMNS[:2] + [("max |side slip| [deg]", "max_abs_side_slip_deg"),
                                                ("mean speed [km/h]", "mean_speed_kph"), ("note", "note")]),
    "afs_distribution": ("case", [("case", "case"), ("AFS setting", "afs_setting")] + _RMSE_COLUMNS
                         + [("mean speed [km/h]", "mean_speed_kph"), ("max |a_y| [g]", "max_abs_ay_g"),
                            ("outcome", "outcome")]),
}

_STUDY_FIGURE_CAPTIONS = {
    "steering_ratio": "Steady-state steering ratio (handwheel / mean front road-wheel angle, eq. 3.9) per run: "
                      "the thesis's CarSim car (diamonds) and our plant (circles).",
    "cornering_stiffness": "The plant's yaw rate during the slow ramp steer and the bicycle reference yaw rate "
                           "(eq. 4.3, bounded) computed with each cornering-stiffness set; below, reference minus plant.",
    "afs_weights": "The four RMSEs of Table 4.2 vs the AFS weight w1: ours solid, the thesis's dashed; the rows "
                   "without the controller as horizontal lines.",
    "target_side_slip": "Trajectories of the CG of every case, and per case the yaw rate vs the desired yaw rate.",
    "afs_distribution": "Trajectories of the CG of every case, and per case the yaw rate vs the desired yaw rate.",
}

_MATCH_KEYS = ("case", "set", "weight_yaw", "test")


def _match_key(value):
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, (int, float)):
        return round(float(value), 6)
    return str(value)


def _merged_keys(thesis_keys: list, our_keys: list) -> list:
    """The thesis's order, each of our keys the thesis lacks placed after our previous key."""
    out = list(dict.fromkeys(thesis_keys))
    for i, k in enumerate(our_keys):
        if k in out:
            continue
        prev = next((p for p in reversed(our_keys[:i]) if p in out), None)
        out.insert(out.index(prev) + 1 if prev is not None else 0, k)
    return out


def _study_layout(key: str, thesis: list, ours: list):
    if key in STUDY_LAYOUTS:
        return STUDY_LAYOUTS[key]
    keys = [k for k in dict.fromkeys(k for r in list(thesis) + list(ours) for k in r) if k != "run_id"]
    match = next((k for k in _MATCH_KEYS if k in keys), None)
    return match, [(k.replace("_", " "), k) for k in keys]


def _study_value(row: dict, col: str):
    v = row.get(col)
    if col == "outcome":
        return _outcome_cell(v)
    if v is None:
        return Cell(DASH, "na")
    return v


def study_table(key: str, title: str, thesis: list, ours: list) -> Table:
    """Thesis row then ours per case, in the thesis's layout, with a ``source`` column."""
    match, columns = _study_layout(key, thesis, ours)
    def mk(r):
        return _match_key(r.get(match)) if match else None
    if match:
        order = _merged_keys([mk(r) for r in thesis], [mk(r) for r in ours])
        rows = []
        for k in order:
            rows += [("thesis", r) for r in thesis if mk(r) == k]
            rows += [("ivdc-bench", r) for r in ours if mk(r) == k]
    else:
        rows = [("thesis", r) for r in thesis] + [("ivdc-bench", r) for r in ours]
    cols = [("source", lambda sr: Cell(sr[0], "src"))] + [
        (h, (lambda c: lambda sr: _study_value(sr[1], c))(c)) for h, c in columns]
    if any(r.get("run_id") for r in ours):
        cols.append(("run", lambda sr: Cell(sr[1].get("run_id") or DASH, "" if sr[1].get("run_id") else "na")))
    return _table(f"{title}: the thesis's rows and ours in the same layout", cols, rows, id=f"table-study-{key}",
                  row_class=lambda sr: f"src-{sr[0]}", cls="data study")


def _study_figure(run_dir: Path, key: str, study: dict, notes: list) -> Optional[str]:
    rows, thesis = study.get("rows") or [], study.get("thesis") or []
    if key == "steering_ratio":
        return figures.study_steering_ratio(rows, thesis)
    if key == "afs_weights":
        return figures.study_afs_weights(rows, thesis)
    if key == "cornering_stiffness":
        run_id = next((r["run_id"] for r in rows if r.get("run_id")), "cornering_stiffness")
        try:
            plant = results.read_timeseries(run_dir, "studies", run_id)
        except ResultsError as e:
            notes.append(str(e))
            return None
        try:
            refs = results.read_timeseries(run_dir, "studies", "cornering_stiffness_references")
        except ResultsError as e:
            notes.append(str(e))
            refs = None
        return figures.study_cornering_stiffness(plant, refs, rows)
    if key in ("target_side_slip", "afs_distribution"):
        cases, case_rows = {}, {}
        for r in rows:
            if not r.get("run_id"):
                continue
            try:
                cases[r.get("case", r["run_id"])] = results.read_timeseries(run_dir, "studies", r["run_id"])
                case_rows[r.get("case", r["run_id"])] = r
            except ResultsError as e:
                notes.append(str(e))
        return figures.study_cases(cases, case_rows, study.get("title") or key, key) if cases else None
    return None


def _studies(run_dir: Path, summary: dict, notes: list) -> list:
    out = []
    for key, study in (summary.get("studies") or {}).items():
        title = study.get("title") or key.replace("_", " ")
        checks = [{"finding": c.get("finding", ""), "ours": c.get("ours", ""), "holds": _holds_cell(c.get("holds"))}
                  for c in study.get("checks") or []]
        held = sum(c.get("holds") is True for c in study.get("checks") or [])
        svg = _study_figure(run_dir, key, study, notes)
        facts = []
        if study.get("mu") is not None:
            facts.append(f"road mu {fmt(study['mu'])}")
        if study.get("mean_ratio") is not None:
            facts.append(f"mean steering ratio {fmt(study['mean_ratio'])}")
        out.append({"key": key, "id": f"study-{key}", "title": title,
                    "table": study_table(key, title, study.get("thesis") or [], study.get("rows") or []),
                    "conclusion": study.get("conclusion") or f"{held} of {len(checks)} of the thesis's findings hold",
                    "all_hold": held == len(checks), "checks": checks, "facts": facts,
                    "figure": Markup(svg) if svg else None, "caption": _STUDY_FIGURE_CAPTIONS.get(key, "")})
    return out


# ----------------------------------------------------------------------------- robustness

ROBUSTNESS_PARAMETERS = {
    "mu": "road mu (plant only; the controller keeps the nominal mu)", "payload_kg": "payload at the CG [kg]",
    "cornering_stiffness_scale": "tire cornering-stiffness scale [-]",
    "peak_friction_scale": "tire peak-friction scale [-]", "cg_height_offset_m": "CG height offset [m]",
}

_ROBUSTNESS_COLUMNS = [
    ("sample", _g("sample")), ("mu", _g("mu")), ("payload [kg]", _g("payload_kg")),
    ("cornering-stiffness scale", _g("cornering_stiffness_scale")),
    ("peak-friction scale", _g("peak_friction_scale")), ("CG height offset [m]", _g("cg_height_offset_m")),
    ("A [deg]", _g("a_deg")), ("runs passed", lambda r: f"{fmt(r.get('runs_passed'))} of {fmt(r.get('runs'))}"),
    ("spin-outs", _g("spin_outs")), (f"max ratio {_T1} [%]", _g("max_ratio_1_pct")),
    (f"max ratio {_T175} [%]", _g("max_ratio_175_pct")), (f"min Y(BOS+{_TDISP}) [m]", _g("min_displacement_m")),
    ("utilisation", _g("utilisation")), ("verdict", lambda r: _pass_cell(r.get("passed"))),
    ("first failing run", lambda r: Cell(r.get("first_failing_run") or DASH, "" if r.get("first_failing_run") else "na")),
]


def _pct(x) -> str:
    v = _num(x)
    return DASH if v is None else f"{100.0 * v:.1f} %"


def _num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _robustness(summary: dict) -> Optional[dict]:
    rob = summary.get("robustness")
    if not rob:
        return None
    rows = (summary.get("tables") or {}).get("robustness") or []
    n, k = rob.get("samples"), rob.get("passed")
    ci = rob.get("pass_rate_ci") or [None, None]
    state = "pass" if n and k == n else "fail"
    ranges = rob.get("ranges") or {}
    range_table = _table(
        "Sampled ranges (uniform, seeded); the controller keeps its nominal parameters",
        [("parameter", lambda r: r[0]), ("meaning", lambda r: ROBUSTNESS_PARAMETERS.get(r[0], DASH)),
         ("low", lambda r: r[1][0] if len(r[1]) > 0 else None), ("high", lambda r: r[1][1] if len(r[1]) > 1 else None)],
        [(key, list(v or [])) for key, v in ranges.items()], id="table-robustness-ranges")
    by_id = {r.get("sample"): r for r in rows}
    worst_ids = [i for i in rob.get("worst_samples") or [] if i in by_id]
    row_class = lambda r: "row-fail" if r.get("passed") is False else ""
    worst = _table(f"The {len(worst_ids)} worst samples (highest utilisation first): their parameters and results",
                   _ROBUSTNESS_COLUMNS, [by_id[i] for i in worst_ids], id="table-robustness-worst",
                   row_class=row_class, cls="data robustness")
    full = _table(f"All {len(rows)} samples", _ROBUSTNESS_COLUMNS, rows, id="table-robustness-samples",
                  row_class=row_class, cls="data robustness")
    return {"rob": rob, "state": state, "label": f"{fmt(k)} / {fmt(n)}", "text": rob.get("text", ""),
            "pass_rate": _pct(rob.get("pass_rate")), "ci_lo": _pct(ci[0]), "ci_hi": _pct(ci[1]),
            "confidence": f"{100.0 * _num(rob.get('confidence')):g} %" if _num(rob.get("confidence")) else DASH,
            "seed": fmt(rob.get("seed")),
            "ranges_table": range_table, "worst_table": worst, "samples_table": full,
            "n_failed": sum(r.get("passed") is False for r in rows),
            "hist_figure": Markup(figures.robustness_histograms(rows)),
            "util_figure": Markup(figures.robustness_utilisation(rows, ranges, worst_ids))}


def _measured(summary: dict):
    """The input-files table of a measured-data summary (``ivdc-bench evaluate``), else None."""
    if summary.get("source") != "measured":
        return None
    files = summary.get("files") or []
    table = _table(
        "Input files: kind, status and message of every file",
        [("file", _g("file")), ("format", _g("format")), ("kind", _g("kind")), ("direction", _g("direction")),
         ("amplitude [deg]", lambda r: Cell(fmt(r.get("amplitude_deg") or r.get("amplitude_measured_deg")), "num")),
         ("status", _g("status")), ("message", _g("message")), ("notes", _g("notes"))],
        files, id="table-files",
        row_class=lambda r: "" if r.get("status") == "judged" else "row-changed")
    vehicle = summary.get("vehicle")
    if isinstance(vehicle, dict):
        vehicle = ", ".join(f"{k} {v}" for k, v in vehicle.items())
    return {"files": table, "n_files": len(files), "n_judged": sum(f.get("status") == "judged" for f in files),
            "n_problems": sum(f.get("status") != "judged" for f in files), "vehicle": vehicle}


def _model_card(summary: dict):
    if "model_card" not in summary:
        return None
    card = summary.get("model_card") or {}
    params = _table(
        f"Vehicle parameters: {card.get('vehicle_name', DASH)}",
        [("parameter", _g("parameter")), ("value", lambda r: Cell(fmt(r.get("value"), 6), "num")),
         ("source", _g("source"))],
        card.get("parameters", []), id="table-model-card",
        row_class=lambda r: "row-changed" if str(r.get("source", "")).startswith("set by") else "")
    calib = _table(
        "Calibration checks of the plant (docs/model.md): ours beside the thesis's",
        [("check", _g("check")), ("ours", _g("ours")), ("thesis", _g("thesis")),
         ("result", lambda r: _holds_cell(r.get("holds")))],
        summary.get("calibration", []), id="table-calibration")
    return {"vehicle_name": card.get("vehicle_name"), "params": params, "notes": card.get("notes", []),
            "calibration": calib}


def _files(run_dir: Path) -> list:
    out = []
    for root, dirs, names in os.walk(run_dir):
        dirs.sort()
        for n in sorted(names):
            if n.startswith(".") or n == REPORT_NAME:
                continue
            p = Path(root) / n
            out.append({"path": p.relative_to(run_dir).as_posix(), "size": _size(p.stat().st_size)})
    return out


def _size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1024 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024.0
    return f"{n} B"


def _provenance(run_dir: Path, manifest: dict, summary: dict) -> dict:
    run = summary.get("run") or {}
    versions = manifest.get("versions") or run.get("versions") or {}
    config_yaml = yaml.safe_dump(manifest.get("config") or {}, sort_keys=False, allow_unicode=True, width=110)
    procs = manifest.get("procedures") or {}
    info = [
        ("config", manifest.get("config_source")), ("config files", ", ".join(manifest.get("config_files") or [])),
        ("time step [s]", manifest.get("dt_s", run.get("dt_s"))),
        ("controller period [s]", manifest.get("controller_period_s")),
        ("output rate [Hz]", manifest.get("output_rate_hz")),
        ("started", manifest.get("started", run.get("started"))),
        ("finished", manifest.get("finished", run.get("finished"))),
        ("wall time [s]", manifest.get("wall_time_s", run.get("wall_time_s"))),
    ] + [(f"wall time, {name} [s]", p.get("wall_time_s")) for name, p in procs.items()]
    run_table = _table("Run", [("item", lambda r: r[0]), ("value", lambda r: r[1])], info, cls="data kv",
                       id="table-run")
    ver_table = _table("Versions", [("component", lambda r: r[0]), ("version", lambda r: r[1])],
                       list(versions.items()), cls="data kv", id="table-versions")
    return {"config_yaml": config_yaml, "run_table": run_table, "versions_table": ver_table,
            "files": _files(run_dir), "run_dir": str(run_dir)}


# ----------------------------------------------------------------------------- rendering

def _environment() -> Environment:
    return Environment(loader=PackageLoader("ivdc_bench.report", "templates"), autoescape=True,
                       undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True)


def build_context(run_dir) -> dict:
    """Everything the template needs, from the results directory alone.

    Raises :class:`~ivdc_bench.errors.ResultsError` for a missing or incomplete directory.
    """
    run_dir = Path(run_dir)
    manifest, summary = results.load_summary(run_dir)
    notes: list = []
    ctx = {
        "name": summary.get("name") or run_dir.name,
        "description": summary.get("description") or "",
        "summary_notes": list(summary.get("notes") or []),
        "verdict": _verdict(summary),
        "sis": _sis(run_dir, summary, notes),
        "swd": _swd(run_dir, summary, notes),
        "dlc": _dlc(run_dir, summary, notes),
        "studies": _studies(run_dir, summary, notes),
        "robustness": _robustness(summary),
        "model_card": _model_card(summary),
        "measured": _measured(summary),
        "provenance": _provenance(run_dir, manifest, summary),
        "bench_version": (manifest.get("versions") or {}).get("ivdc_bench", ""),
        "rule": RULE_TEXT,
    }
    ctx["missing_notes"] = notes
    return ctx


def render_report(run_dir) -> str:
    """The report of ``run_dir`` as one self-contained HTML string."""
    env = _environment()
    css, _, _ = env.loader.get_source(env, "report.css")
    ctx = build_context(run_dir)
    return env.get_template("report.html.j2").render(css=Markup(css), **ctx)


def write_report(run_dir, output: Optional[Path] = None) -> Path:
    """Render the report of ``run_dir`` and write it atomically; returns the file written.

    ``output`` defaults to ``run_dir/report.html``.
    """
    run_dir = Path(run_dir)
    html = render_report(run_dir)
    path = Path(output) if output is not None else run_dir / REPORT_NAME
    return results.write_atomic(path, html)
