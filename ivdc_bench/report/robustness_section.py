"""The report's section of the Monte-Carlo robustness study: the sampled ranges, the worst samples,
every sample and the two figures."""

from __future__ import annotations

import math
from typing import Optional

from . import robustness_figures
from .building import DASH, TABLE_DIGITS, Cell, Page, fail_row, field, fmt, make_table, pass_cell
from .labels import T_1, T_175, T_DISP
from .plotting import svg_markup

ROBUSTNESS_PARAMETERS = {
    "mu": "road mu (plant only; the controller keeps the nominal mu)", "payload_kg": "payload at the CG [kg]",
    "cornering_stiffness_scale": "tire cornering-stiffness scale [-]",
    "peak_friction_scale": "tire peak-friction scale [-]", "cg_height_offset_m": "CG height offset [m]",
}

_ROBUSTNESS_COLUMNS = [
    ("sample", field("sample")), ("mu", field("mu")), ("payload [kg]", field("payload_kg")),
    ("cornering-stiffness scale", field("cornering_stiffness_scale")),
    ("peak-friction scale", field("peak_friction_scale")), ("CG height offset [m]", field("cg_height_offset_m")),
    ("A [deg]", field("a_deg")), ("runs passed", lambda r: f"{fmt(r.get('runs_passed'))} of {fmt(r.get('runs'))}"),
    ("spin-outs", field("spin_outs")), (f"max ratio {T_1} [%]", field("max_ratio_1_pct")),
    (f"max ratio {T_175} [%]", field("max_ratio_175_pct")), (f"min Y(BOS+{T_DISP}) [m]", field("min_displacement_m")),
    ("utilisation", field("utilisation")), ("verdict", lambda r: pass_cell(r.get("passed"))),
    ("first failing run",
     lambda r: Cell(r.get("first_failing_run") or DASH, "" if r.get("first_failing_run") else "na")),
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


def robustness_section(page: Page) -> Optional[dict]:
    rob = page.summary.block("robustness")
    if not rob:
        return None
    rows = page.summary.table("robustness")
    n, k = rob.get("samples"), rob.get("passed")
    ci = rob.get("pass_rate_ci") or [None, None]
    state = "pass" if n and k == n else "fail"
    ranges = rob.get("ranges") or {}
    range_table = make_table(
        "Sampled ranges (uniform, seeded); the controller keeps its nominal parameters",
        [("parameter", lambda r: r[0]), ("meaning", lambda r: ROBUSTNESS_PARAMETERS.get(r[0], DASH)),
         ("low", lambda r: r[1][0] if len(r[1]) > 0 else None), ("high", lambda r: r[1][1] if len(r[1]) > 1 else None)],
        [(key, list(v or [])) for key, v in ranges.items()], id="table-robustness-ranges")
    by_id = {r.get("sample"): r for r in rows}
    worst_ids = [i for i in rob.get("worst_samples") or [] if i in by_id]
    worst = make_table(f"The {len(worst_ids)} worst samples (highest utilisation first): their parameters and "
                       "results", _ROBUSTNESS_COLUMNS, [by_id[i] for i in worst_ids], id="table-robustness-worst",
                       significant_digits=TABLE_DIGITS, row_class=fail_row, cls="data robustness")
    full = make_table(f"All {len(rows)} samples", _ROBUSTNESS_COLUMNS, rows, id="table-robustness-samples",
                      significant_digits=TABLE_DIGITS, row_class=fail_row, cls="data robustness")
    return {"rob": rob, "state": state, "label": f"{fmt(k)} / {fmt(n)}", "text": rob.get("text", ""),
            "pass_rate": _pct(rob.get("pass_rate")), "ci_lo": _pct(ci[0]), "ci_hi": _pct(ci[1]),
            "confidence": f"{100.0 * _num(rob.get('confidence')):g} %" if _num(rob.get("confidence")) else DASH,
            "seed": fmt(rob.get("seed")),
            "ranges_table": range_table, "worst_table": worst, "samples_table": full,
            "n_failed": sum(r.get("passed") is False for r in rows),
            "hist_figure": svg_markup(robustness_figures.robustness_histograms(rows)),
            "util_figure": svg_markup(robustness_figures.robustness_utilisation(rows, ranges, worst_ids))}
