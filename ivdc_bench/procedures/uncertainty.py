"""Numerical uncertainty of the judged metrics: the rules of the bench's numerical verification,
on plain numbers and row dicts (no simulation here; :mod:`ivdc_bench.procedures.verification`
reruns the procedures and calls these).

With verification on (``simulation.verify``, ``run --verify``) every SIS, SwD and DLC run is
rerun at dt/2 (the same controller period and output rate: only the plant's integration step
changes), and the runs that dt -> dt/2 moved by more than a tolerance in any metric again at
dt/4. From a metric's values m(dt), m(dt/2), m(dt/4):

* the **uncertainty** is u = |m(dt) - m(dt/2)| (:func:`changes`), also with three levels: the
  reported value stays the dt run's, and its distance to the finer solution is what the change
  estimates (for a second-order step, m(dt) - m(dt/2) is 3/4 of m(dt)'s error, so u is a close,
  slightly low estimate of it; with a step that does not converge it is the honest measure of
  how much the number depends on the step). A third level does not shrink u: it gives
* the **observed order** p = log2(|m(dt) - m(dt/2)| / |m(dt/2) - m(dt/4)|) (:func:`observed_order`;
  nan when a change is zero or missing): about 2 for the bench's second-order step, about 1 or
  erratic where the controller chatters.
* a metric is **within tolerance** when u <= max(abs, rel |m(dt)|) (:data:`METRICS`, overridable
  per metric by ``simulation.verify.tolerances``);
* a SwD run is **marginal** when its margin to a limit (35 % at COS + 1.00 s, 20 % at
  COS + 1.75 s, the displacement limit where responsiveness applies) is smaller in magnitude
  than that metric's uncertainty, or when its pass/fail differs between the levels
  (:func:`marginal`);
* the **verdict** over a vehicle's runs (:func:`series_state`): FAIL if a run fails and is not
  marginal, else MARGINAL if a run is marginal, else PASS.

Metrics and their tolerances are :data:`METRICS`, one line each; a metric a row does not have
is skipped, so a column added to the SwD rows is verified by adding its line here. The
uncertainty of ``<name>_<unit>`` is the column ``<name>_unc_<unit>`` (:func:`unc_column`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Mapping, NamedTuple, Optional, Sequence

#: The levels of the step: their names (in ``tables/verification.csv`` and the summary) and divisors.
LEVELS = ("dt", "dt/2", "dt/4")
DIVISORS = (1, 2, 4)

#: Unit suffixes of a column name, and the unit they stand for (the longest suffix first).
_UNITS = (("_deg_s", "deg/s"), ("_pct", "%"), ("_deg", "deg"), ("_m", "m"))


def unc_column(key: str) -> str:
    """The column of ``key``'s uncertainty: the unit stays last (``ratio_1_pct`` ->
    ``ratio_1_unc_pct``, ``displacement_m`` -> ``displacement_unc_m``); a name without a unit
    gets ``_unc`` (``window_ratio_to_bound`` -> ``window_ratio_to_bound_unc``)."""
    for suffix, _ in _UNITS:
        if key.endswith(suffix):
            return key[: -len(suffix)] + "_unc" + suffix
    return key + "_unc"


def unit_of(key: str) -> str:
    """The unit of a column by its name's suffix ("-" for none)."""
    return next((unit for suffix, unit in _UNITS if key.endswith(suffix)), "-")


@dataclass(frozen=True)
class VerifiedMetric:
    """A judged metric of a procedure's rows: its column and tolerance ``max(abs_tol, rel_tol |m(dt)|)``
    (in the column's unit; a ratio's absolute tolerance in percentage points)."""

    key: str
    abs_tol: float = 0.0
    rel_tol: float = 0.0
    description: str = ""

    @property
    def unc_key(self) -> str:
        return unc_column(self.key)

    @property
    def unit(self) -> str:
        return unit_of(self.key)

    def tolerance(self, value) -> Optional[float]:
        v = number(value)
        return None if v is None else max(self.abs_tol, self.rel_tol * abs(v))


def _m(key, abs_tol=0.0, rel_tol=0.0, description=""):
    return VerifiedMetric(key, abs_tol, rel_tol, description)


#: Relative tolerance of a peak or a ratio to a bound, and of the DLC's RMSEs and largest side slip.
REL_1_PCT = 0.01

#: The judged metrics of each procedure with their default tolerances, one line each.
METRICS = {
    "sis": (
        _m("a_regression_deg", 0.05, 0.0, "A of the run (S7.6.1, rounded to 0.1 deg: any change counts)"),
        _m("a_deg", 0.05, 0.0, "the final A, mean of the runs' |A| (rounded to 0.1 deg)"),
    ),
    "swd": (
        _m("peak_yaw_rate_deg_s", 0.0, REL_1_PCT, "first yaw-rate peak after the reversal (S7.11.8)"),
        _m("yaw_rate_cos_1_deg_s", 0.02, REL_1_PCT, "yaw rate at COS + 1.00 s"),
        _m("yaw_rate_cos_175_deg_s", 0.02, REL_1_PCT, "yaw rate at COS + 1.75 s"),
        _m("ratio_1_pct", 0.1, 0.0, "yaw rate at COS + 1.00 s over the peak (S5.2.1)"),
        _m("ratio_175_pct", 0.1, 0.0, "yaw rate at COS + 1.75 s over the peak (S5.2.2)"),
        _m("displacement_m", 0.005, 0.0, "lateral displacement at BOS + 1.07 s (S5.2.3)"),
        _m("window_max_abs_yaw_rate_deg_s", 0.0, REL_1_PCT, "max |yaw rate| from the first peak to COS + 1.75 s"),
        _m("window_ratio_to_bound", 0.0, REL_1_PCT, "that max over the eq. 4.6 bound"),
        _m("first_peak_ratio_to_bound", 0.0, REL_1_PCT, "the first peak over the eq. 4.6 bound"),
        _m("chatter_afs_share", 0.001, 0.0, "share of the AFS command's spectral energy above 10 Hz (a fraction)"),
        _m("chatter_yaw_moment_share", 0.001, 0.0, "share of the yaw moment's spectral energy above 10 Hz"),
    ),
    "dlc": (
        _m("rmse_yaw_rate_deg_s", 0.01, REL_1_PCT, "RMSE yaw rate vs desired (eq. 4.37)"),
        _m("rmse_side_slip_deg", 0.01, REL_1_PCT, "RMSE side slip vs desired (eq. 4.37)"),
        _m("max_abs_side_slip_deg", 0.01, REL_1_PCT, "largest |side slip|"),
    ),
}
#: Every metric name a tolerance may be set for (``simulation.verify.tolerances``).
METRIC_KEYS = tuple(sorted({m.key for ms in METRICS.values() for m in ms}))
#: Columns compared as values, not numbers: a change between levels is reported, never averaged.
CATEGORICAL = {"sis": ("outcome",), "swd": ("outcome", "passed"), "dlc": ("outcome",)}
#: The categorical columns of a procedure :data:`CATEGORICAL` does not name (every run has an outcome).
DEFAULT_CATEGORICAL = ("outcome",)
#: What a run whose outcome differs between the levels is reported as.
OUTCOME_DEPENDS = "outcome depends on the step"


def with_tolerances(overrides: Optional[Mapping] = None) -> dict:
    """:data:`METRICS` with ``overrides`` applied: ``{metric: {"abs": x, "rel": y}}`` (either may
    be missing or None; a config's ``simulation.verify.tolerances``, or their model objects)."""
    if not overrides:
        return METRICS

    def get(o, k):
        return o.get(k) if isinstance(o, Mapping) else getattr(o, k, None)

    out = {}
    for proc, metrics in METRICS.items():
        ms = []
        for m in metrics:
            o = overrides.get(m.key)
            if o is not None:
                a, r = get(o, "abs"), get(o, "rel")
                m = replace(m, abs_tol=m.abs_tol if a is None else float(a),
                            rel_tol=m.rel_tol if r is None else float(r))
            ms.append(m)
        out[proc] = tuple(ms)
    return out


def number(v) -> Optional[float]:
    """``v`` as a finite float, else None (None, a boolean, a string, nan)."""
    if v is None or isinstance(v, bool):
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def changes(values: Sequence) -> tuple[Optional[float], Optional[float]]:
    """``(|m(dt) - m(dt/2)|, |m(dt/2) - m(dt/4)|)`` of a metric's values at the levels (a missing
    level or value: None)."""
    v = [number(x) for x in values] + [None] * (3 - len(values))
    c1 = None if v[0] is None or v[1] is None else abs(v[0] - v[1])
    c2 = None if v[1] is None or v[2] is None else abs(v[1] - v[2])
    return c1, c2


def uncertainty(values: Sequence) -> Optional[float]:
    """The numerical uncertainty of m(dt): its change to dt/2 (whatever the levels)."""
    return changes(values)[0]


def observed_order(change_1, change_2) -> float:
    """``log2(change_1 / change_2)``; nan when either is missing, zero or not finite."""
    c1, c2 = number(change_1), number(change_2)
    if c1 is None or c2 is None or c1 <= 0.0 or c2 <= 0.0:
        return math.nan
    return math.log2(c1 / c2)


def metric_line(procedure: str, run_id: str, metric: VerifiedMetric, values: Sequence) -> dict:
    """A row of ``tables/verification.csv``: one metric of one run at every level."""
    v = list(values) + [None] * (3 - len(values))
    c1, c2 = changes(v)
    tol = metric.tolerance(v[0])
    return {"procedure": procedure, "run_id": run_id, "metric": metric.key, "unit": metric.unit,
            "value_dt": number(v[0]), "value_dt2": number(v[1]), "value_dt4": number(v[2]),
            "change_1": c1, "change_2": c2, "observed_order": observed_order(c1, c2), "tolerance": tol,
            "within_tolerance": _within(v[0], v[1], c1, tol)}


def _within(v1, v2, c1, tol) -> bool:
    """A metric is within tolerance when its change is; one missing at a level only (a run
    evaluable at one step and not at the other) is not; missing at both is."""
    if c1 is None:
        return number(v1) is None and number(v2) is None
    return c1 <= tol


def is_categorical(line: Mapping) -> bool:
    """Whether a line compares a value as such (:data:`CATEGORICAL`: an outcome, pass/fail), not a
    number (a unitless number such as a ratio to a bound is a number)."""
    return line["metric"] in CATEGORICAL.get(line["procedure"], DEFAULT_CATEGORICAL)


def categorical_line(procedure: str, run_id: str, key: str, values: Sequence) -> dict:
    """A row of ``tables/verification.csv`` for a value compared as such (an outcome, pass/fail)."""
    v = list(values) + [None] * (3 - len(values))
    given = [x for x in v if x is not None]
    return {"procedure": procedure, "run_id": run_id, "metric": key, "unit": "-",
            "value_dt": v[0], "value_dt2": v[1], "value_dt4": v[2], "change_1": None, "change_2": None,
            "observed_order": math.nan, "tolerance": None, "within_tolerance": len(set(map(str, given))) <= 1}


def run_lines(procedure: str, rows: Sequence[Optional[Mapping]], metrics=None) -> list[dict]:
    """Every line of one run: ``rows`` are its rows at dt, dt/2 (and dt/4; None where not run).
    The metrics the dt row has, then its categorical columns."""
    metrics = METRICS[procedure] if metrics is None else metrics
    first = rows[0] or {}
    run_id = first.get("run_id")
    out = []
    for m in metrics:
        if m.key in first or any(r is not None and m.key in r for r in rows[1:]):
            out.append(metric_line(procedure, run_id, m, [None if r is None else r.get(m.key) for r in rows]))
    for key in CATEGORICAL.get(procedure, DEFAULT_CATEGORICAL):
        if key in first:
            out.append(categorical_line(procedure, run_id, key, [None if r is None else r.get(key) for r in rows]))
    return out


def needs_finer(lines: Sequence[Mapping]) -> bool:
    """True when dt -> dt/2 moved a run's metric beyond its tolerance (or changed its outcome or
    pass/fail): that run is rerun at dt/4."""
    return any(not ln["within_tolerance"] for ln in lines)


def annotation(lines: Sequence[Mapping], levels: int) -> dict:
    """The columns verification adds to a run's row: ``<metric>_unc`` (the uncertainty, in the
    metric's unit), ``verify_levels`` and ``outcome_depends_on_step``."""
    out = {unc_column(ln["metric"]): ln["change_1"] for ln in lines if not is_categorical(ln)}
    out["verify_levels"] = levels
    out["outcome_depends_on_step"] = any(ln["metric"] == "outcome" and not ln["within_tolerance"] for ln in lines)
    return out


# --- marginal SwD runs and the verdict ------------------------------------------------------------

class SwdLimits(NamedTuple):
    """The S5.2 ratio limits in the rows' unit [%]; the displacement limit is each row's own."""

    ratio_1_pct: float
    ratio_175_pct: float


def swd_limits(regulation) -> SwdLimits:
    """The ratio limits of a :class:`ivdc_bench.regulation.rules.Regulation` (or its key) [%]."""
    from ..regulation.rules import regulation_rules

    reg = regulation_rules(regulation)
    return SwdLimits(100.0 * reg.yaw_ratio_1_limit, 100.0 * reg.yaw_ratio_175_limit)


def margins(row: Mapping, limits: SwdLimits) -> list[tuple[str, Optional[float], Optional[float]]]:
    """``(criterion, margin, uncertainty)`` of a SwD row for each limit that judges it: the limit
    less the ratio [%] (S5.2.1, S5.2.2), the displacement less its limit [m] where
    responsiveness applies (S5.2.3). Positive: the run passes that criterion."""
    out = []
    for key, limit, name in (("ratio_1_pct", limits.ratio_1_pct, "ratio 1.00 s"),
                             ("ratio_175_pct", limits.ratio_175_pct, "ratio 1.75 s")):
        v = number(row.get(key))
        out.append((name, None if v is None else limit - v, number(row.get(unc_column(key)))))
    if row.get("responsiveness_applies"):
        v, lim = number(row.get("displacement_m")), number(row.get("displacement_limit_m"))
        out.append(("displacement", None if v is None or lim is None else v - lim,
                    number(row.get(unc_column("displacement_m")))))
    return out


def marginal(row: Mapping, limits: SwdLimits, passed_by_level: Sequence = ()) -> tuple[bool, Optional[str]]:
    """``(marginal, reason)`` of a SwD row carrying its uncertainties: marginal when a margin to a
    limit is smaller in magnitude than that metric's uncertainty (passing or failing), or when
    its pass/fail differs between the levels (``passed_by_level``: the row's ``passed`` at dt,
    dt/2, dt/4)."""
    reasons = []
    for name, margin, u in margins(row, limits):
        if margin is not None and u is not None and abs(margin) < u:
            unit = "m" if name == "displacement" else "points"
            reasons.append(f"{name}: margin {margin:+.3g} {unit} within the uncertainty {u:.3g} {unit}")
    given = [p for p in passed_by_level if p is not None]
    if len({bool(p) for p in given}) > 1:
        shown = ", ".join(f"{'pass' if p else 'fail'} at {lv}" for p, lv in zip(passed_by_level, LEVELS)
                          if p is not None)
        reasons.append(f"pass/fail depends on the step ({shown})")
    return bool(reasons), ("; ".join(reasons) or None)


def series_state(rows: Sequence[Mapping]) -> str:
    """The verdict over one vehicle's SwD rows: ``fail`` if a run fails and is not marginal, else
    ``marginal`` if a run is marginal, else ``pass``."""
    if any(r.get("passed") is not True and not r.get("marginal") for r in rows):
        return "fail"
    return "marginal" if any(r.get("marginal") for r in rows) else "pass"


def numerics_clause(verified: bool, n_marginal: int) -> str:
    """What the verdict line says about the numerics of the judged runs."""
    if not verified:
        return "numerics not verified"
    if n_marginal == 0:
        return "none within the numerical uncertainty of a limit"
    return f"{n_marginal} within the numerical uncertainty of a limit"


def verdict_numerics(rows: Sequence[Mapping], verified: bool) -> dict:
    """The numerics of the judged vehicle's SwD ``rows`` for its verdict: ``state`` (pass / fail
    / marginal, by :func:`series_state` when ``verified``), ``marginal`` (that state is
    marginal), ``n_marginal``, the verdict line's ``clause`` and the marginal runs' ids."""
    marg = [r.get("run_id") for r in rows if r.get("marginal")] if verified else []
    state = series_state(rows) if verified and rows else None
    return {"state": state, "marginal": state == "marginal", "n_marginal": len(marg), "marginal_run_ids": marg,
            "clause": numerics_clause(verified, len(marg)), "verified": verified}


# --- the summary ------------------------------------------------------------------------------

def worst_changes(lines: Sequence[Mapping]) -> dict:
    """Per procedure and metric the largest dt -> dt/2 change: ``{proc: {metric: {run_id, change,
    tolerance, ratio_to_tolerance, relative_change, unit, within_tolerance}}}`` (numeric metrics)."""
    out: dict = {}
    for ln in lines:
        if is_categorical(ln) or ln["change_1"] is None:
            continue
        proc = out.setdefault(ln["procedure"], {})
        best = proc.get(ln["metric"])
        if best is None or ln["change_1"] > best["change"]:
            v = number(ln["value_dt"])
            tol = ln["tolerance"]
            proc[ln["metric"]] = {
                "run_id": ln["run_id"], "change": ln["change_1"], "tolerance": tol, "unit": ln["unit"],
                "ratio_to_tolerance": (ln["change_1"] / tol) if tol else None,
                "relative_change": (ln["change_1"] / abs(v)) if v else None,
                "within_tolerance": ln["within_tolerance"]}
    return out


def observed_orders(lines: Sequence[Mapping]) -> dict:
    """Per procedure and metric the observed orders where three levels give one: ``{proc:
    {metric: {n, median, min, max}}}``."""
    found: dict = {}
    for ln in lines:
        p = number(ln.get("observed_order"))
        if p is not None:
            found.setdefault(ln["procedure"], {}).setdefault(ln["metric"], []).append(p)
    out: dict = {}
    for proc, metrics in found.items():
        for key, ps in metrics.items():
            ps = sorted(ps)
            n = len(ps)
            median = ps[n // 2] if n % 2 else 0.5 * (ps[n // 2 - 1] + ps[n // 2])
            out.setdefault(proc, {})[key] = {"n": n, "median": median, "min": ps[0], "max": ps[-1]}
    return out


def summary_text(block: Mapping) -> str:
    """The console's and the report's one line about a verification block."""
    if not block.get("enabled"):
        return ("numerics not verified (simulation.verify: false); --verify or simulation.verify: true reruns "
                "every SIS, SwD and DLC run at dt/2")
    c = block["counts"]
    worst = block.get("worst") or {}
    shown = []
    for proc, key, scale, unit in (("swd", "peak_yaw_rate_deg_s", None, "%"), ("swd", "ratio_1_pct", 1.0, " points"),
                                   ("swd", "ratio_175_pct", 1.0, " points"), ("swd", "displacement_m", 1e3, " mm"),
                                   ("dlc", "rmse_yaw_rate_deg_s", None, "%"), ("sis", "a_deg", 1.0, " deg")):
        w = (worst.get(proc) or {}).get(key)
        if w is None:
            continue
        value = 100.0 * (w["relative_change"] or 0.0) if scale is None else w["change"] * scale
        name = {"peak_yaw_rate_deg_s": "peak", "ratio_1_pct": "ratio 1.00", "ratio_175_pct": "ratio 1.75",
                "displacement_m": "displacement", "rmse_yaw_rate_deg_s": "DLC RMSE yaw rate", "a_deg": "A"}[key]
        shown.append(f"{name} {value:.3g}{unit}")
    for proc, metrics in worst.items():         # another procedure's: its metric nearest its tolerance
        if proc in ("sis", "swd", "dlc") or not metrics:
            continue
        key, w = max(metrics.items(), key=lambda kv: kv[1].get("ratio_to_tolerance") or 0.0)
        shown.append(f"{proc} {key} {w['change']:.3g} {'' if w['unit'] == '-' else w['unit']}".rstrip())
    levels = ", ".join(LEVELS[: len(block.get("dt_levels_s") or [])])
    return (f"{c['runs_checked']} runs at {levels}: {c['rerun_dt4']} rerun at dt/4, {c['not_within_tolerance']} "
            f"not within tolerance, {c['marginal']} marginal; worst dt -> dt/2 change: "
            + (", ".join(shown) or "none") + f"; cost {block['cost']['run_steps_ratio']:.2f}x the plain runs' steps")
