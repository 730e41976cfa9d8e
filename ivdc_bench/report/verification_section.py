"""The report's section of the numerical verification (``simulation.verify``): the step levels,
the worst dt -> dt/2 change of every judged metric against its tolerance, the runs not within
tolerance, the observed orders and the cost; or, when it was off, that the numerics are not
verified (:mod:`ivdc_bench.procedures.uncertainty`, :mod:`ivdc_bench.procedures.verification`)."""

from __future__ import annotations

from typing import Optional

from ..procedures import uncertainty as unc
from .building import Cell, Page, field, fmt, holds_cell, make_table

#: Most lines of runs not within tolerance the report lists (every one is in tables/verification.csv).
MAX_LISTED = 40

_PROCEDURES = {"sis": "SIS", "swd": "sine with dwell", "dlc": "double lane change"}


def _description(block: dict, procedure: str, key: str) -> str:
    """A verified metric in words: the block's (a procedure's own metrics), else the bench's table's."""
    given = ((block.get("tolerances") or {}).get(procedure) or {}).get(key) or {}
    return given.get("description") or next((m.description for m in unc.METRICS.get(procedure, ())
                                             if m.key == key), "")


def _words(block: dict, procedure: str) -> str:
    """A procedure in words: the FMVSS 126 ones short, another by its title (the block's)."""
    words = _PROCEDURES.get(procedure) or (block.get("titles") or {}).get(procedure) or procedure
    return words[4:] if words.startswith("the ") else words


def _ms(seconds) -> str:
    return f"{fmt(1e3 * seconds)} ms" if seconds is not None else "\u2014"


def verification_section(page: Page) -> Optional[dict]:
    block = page.summary.block("verification")
    if not block:
        return None
    procs = ", ".join(_words(block, p) for p in block.get("procedures") or [])
    if not block.get("enabled"):
        return {"enabled": False, "text": block.get("text", ""), "procedures": procs}
    worst_rows = []
    for proc, metrics in (block.get("worst") or {}).items():
        for key, w in metrics.items():
            worst_rows.append({"procedure": _words(block, proc), "metric": key,
                               "what": _description(block, proc, key), "unit": w.get("unit"), "change": w.get("change"),
                               "tolerance": w.get("tolerance"), "ratio": w.get("ratio_to_tolerance"),
                               "run_id": w.get("run_id"), "within": w.get("within_tolerance")})
    worst = make_table(
        "Worst dt \u2192 dt/2 change of every judged metric, against its tolerance",
        [("procedure", field("procedure")), ("metric", field("metric")), ("what", field("what")),
         ("unit", field("unit")), ("worst change", field("change")), ("tolerance", field("tolerance")),
         ("change / tolerance", field("ratio")), ("run", field("run_id")),
         ("within tolerance", lambda r: holds_cell(r.get("within")))],
        worst_rows, id="table-verification-worst", significant_digits=3,
        row_class=lambda r: "" if r.get("within") else "row-changed")
    order_rows = [{"procedure": _words(block, proc), "metric": key, **o}
                  for proc, metrics in (block.get("observed_order") or {}).items() for key, o in metrics.items()]
    orders = make_table(
        "Observed order p = log2(|m(dt) \u2212 m(dt/2)| / |m(dt/2) \u2212 m(dt/4)|) of the runs rerun at dt/4 "
        "(2 for the second-order step in its asymptotic range)",
        [("procedure", field("procedure")), ("metric", field("metric")), ("runs", field("n")),
         ("median", field("median")), ("min", field("min")), ("max", field("max"))],
        order_rows, id="table-verification-order", significant_digits=3) if order_rows else None
    bad = block.get("not_within_tolerance") or []
    listed = make_table(
        "Metrics not within tolerance at dt \u2192 dt/2" + (f" (the first {MAX_LISTED} of {len(bad)}; every one in "
                                                          "tables/verification.csv)" if len(bad) > MAX_LISTED else ""),
        [("procedure", field("procedure")), ("run", field("run_id")), ("metric", field("metric")),
         ("dt", field("value_dt")), ("dt/2", field("value_dt2")), ("dt/4", field("value_dt4")),
         ("change", field("change_1")), ("tolerance", field("tolerance"))],
        bad[:MAX_LISTED], id="table-verification-moved", significant_digits=4) if bad else None
    cost = block.get("cost") or {}
    c = block.get("counts") or {}
    facts = [
        ("procedures", procs),
        ("steps", ", ".join(f"{name} = {_ms(dt)}" for name, dt in zip(unc.LEVELS, block.get("dt_levels_s") or []))),
        ("controller period, output rate (the same at every step)",
         f"{_ms(block.get('controller_period_s'))}, {fmt(block.get('output_rate_hz'))} Hz"),
        ("runs checked", c.get("runs_checked")), ("rerun at dt/4", c.get("rerun_dt4")),
        ("runs not within tolerance", c.get("not_within_tolerance")), ("marginal SwD runs", c.get("marginal")),
        ("runs whose outcome depends on the step", c.get("outcome_depends_on_step")),
        ("cost: simulated steps", f"{fmt(cost.get('run_steps_ratio'), 3)} x the plain runs'"),
        ("cost: wall time", f"{fmt(cost.get('verification_wall_s'), 3)} s against {fmt(cost.get('plain_wall_s'), 3)} s "
                            f"of the plain procedures ({fmt(cost.get('wall_ratio'), 3)} x)"),
    ]
    table = make_table("Numerical verification", [("item", lambda r: r[0]), ("value", lambda r: Cell(fmt(r[1])))],
                       facts, cls="data kv", id="table-verification")
    return {"enabled": True, "text": block.get("text", ""), "procedures": procs, "table": table, "worst": worst,
            "orders": orders, "moved": listed, "marginal": block.get("marginal_runs") or [],
            "outcome": block.get("outcome_depends_on_step") or [], "sis_a": block.get("sis_a_deg"),
            "notes": block.get("notes") or []}
