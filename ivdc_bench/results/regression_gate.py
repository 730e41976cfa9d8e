"""Compare two results directories run by run: the regression gate ``ivdc-bench compare A B``.

Not the comparison with the thesis's published values (:mod:`ivdc_bench.thesis.comparison`): this one
puts two runs of the bench side by side, e.g. ``main``'s results (A) and a branch's (B), and says
whether B is worse than A beyond a tolerance in any per-run metric, so CI can gate on "no worse
than main", not only on the verdict.

Metrics, per run of each procedure (matched by procedure and run id):

* SwD (``tables/swd.csv``): the peak yaw rate, both yaw-rate ratios, the lateral displacement,
  the run's pass/fail and outcome;
* DLC (``tables/dlc.csv``): the RMSEs (yaw rate, side slip, both estimators), the largest side
  slip, the outcome;
* SIS: the final A;
* intervention effort of every SwD and DLC run, from its time series: the brake energy
  ``sum_w integral T_w v_x / R_w dt`` [kJ] (the brake torques at the rolling speed; wheel slip
  neglected), the largest AFS correction [deg] and its integral ``integral |delta_AFS| dt``
  [deg s].

Each metric says which way is worse (:data:`METRICS`: ``higher``, ``lower``, or ``none`` for
one that only informs, e.g. the peak yaw rate) and a tolerance ``max(abs, rel |A|)``. B
regresses in a metric when it is worse than A by more than the tolerance; a run that passed in
A and fails in B, a run that spun in B but not in A, a run of A missing in B and a verdict that
turns from pass to fail always regress. A tolerances file (YAML) overrides the defaults per
metric: ``ratio_1_pct: {abs: 0.5}``, ``peak_yaw_rate_deg_s: {worse: change, rel: 0.05}``.

When both runs carry numerical uncertainties (``run --verify``: the ``<metric>_unc`` columns,
:mod:`ivdc_bench.procedures.uncertainty`), a metric's tolerance is the larger of its configured tolerance
and the numerical uncertainty of either run (:func:`numerical_tolerance`): a difference the
time step alone can make is no regression.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, RootModel, ValidationError

from ..errors import ConfigError, ResultsError
from ..procedures.uncertainty import number as _num
from ..procedures.uncertainty import unc_column
from ..sim.outcome_names import CAUSES
from ..units import DEG
from . import store as results
from . import timeseries

#: Which way a metric is worse: higher, lower, any change beyond the tolerance, or never (informs only).
Worse = Literal["higher", "lower", "change", "none"]

#: Statuses of a compared metric.
SAME, BETTER, WITHIN, REGRESSION, CHANGED, MISSING, NEW = (
    "same", "better", "worse within tolerance", "regression", "changed", "missing in B", "new in B")


@dataclass(frozen=True)
class Metric:
    """A per-run metric: its column, unit, which way is worse and the default tolerance
    ``max(abs_tol, rel_tol |A|)``."""

    key: str
    unit: str
    worse: str
    abs_tol: float = 0.0
    rel_tol: float = 0.0
    description: str = ""

    def tolerance(self, a: float) -> float:
        return max(self.abs_tol, self.rel_tol * abs(a))


_EFFORT = (
    Metric("brake_energy_kj", "kJ", "higher", 0.5, 0.10, "brake energy, sum of T v_x / R_w over the wheels"),
    Metric("afs_max_deg", "deg", "higher", 0.5, 0.0, "largest |AFS correction|"),
    Metric("afs_integral_deg_s", "deg s", "higher", 0.1, 0.10, "integral of |AFS correction|"),
)

#: The metrics of each procedure, with their default tolerances.
METRICS = {
    "sis": (Metric("a_deg", "deg", "none", 0.0, 0.0, "steering amplitude A of the SIS"),),
    "swd": (
        Metric("peak_yaw_rate_deg_s", "deg/s", "none", 0.0, 0.0, "first yaw-rate peak after the reversal"),
        Metric("ratio_1_pct", "%", "higher", 1.0, 0.0, "yaw rate at COS + 1.00 s over the peak"),
        Metric("ratio_175_pct", "%", "higher", 1.0, 0.0, "yaw rate at COS + 1.75 s over the peak"),
        Metric("displacement_m", "m", "lower", 0.05, 0.0, "lateral displacement at BOS + 1.07 s"),
        *_EFFORT,
    ),
    "dlc": (
        Metric("rmse_yaw_rate_deg_s", "deg/s", "higher", 0.1, 0.05, "RMSE yaw rate vs desired (eq. 4.37)"),
        Metric("rmse_side_slip_deg", "deg", "higher", 0.1, 0.05, "RMSE side slip vs desired (eq. 4.37)"),
        Metric("rmse_side_slip_estimator_deg", "deg", "higher", 0.1, 0.05, "RMSE side-slip estimator"),
        Metric("rmse_side_slip_rate_estimator_deg_s", "deg/s", "higher", 0.1, 0.05, "RMSE side-slip-rate estimator"),
        Metric("max_abs_side_slip_deg", "deg", "higher", 0.5, 0.0, "largest |side slip|"),
        *_EFFORT,
    ),
}
METRIC_KEYS = sorted({m.key for ms in METRICS.values() for m in ms})


class _Tolerance(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    abs: Optional[float] = Field(None, ge=0, alias="abs", description="Absolute tolerance, in the metric's unit.")
    rel: Optional[float] = Field(None, ge=0, description="Relative tolerance, a fraction of |A|.")
    worse: Optional[Worse] = Field(None, description="Which way is worse.")


class _Tolerances(RootModel):
    root: dict[Literal[tuple(METRIC_KEYS)], _Tolerance]


def load_tolerances(path: Optional[Path]) -> dict:
    """The metrics by procedure with the tolerances of ``path`` (YAML) applied; the defaults without it.

    Raises :class:`ConfigError` naming the file and the key for an unreadable file, an unknown
    metric or a bad value.
    """
    if path is None:
        return METRICS
    from ..config.safe_yaml import parse_yaml, read_bounded

    try:
        data = parse_yaml(read_bounded(Path(path)))
    except (OSError, ValueError) as exc:
        raise ConfigError([(str(path), "", f"cannot read the tolerances: {' '.join(str(exc).split())}")]) from None
    if data is None:
        data = {}
    try:
        tol = _Tolerances.model_validate(data).root
    except ValidationError as exc:
        problems = []
        for e in exc.errors():
            loc = ".".join(str(p) for p in e["loc"] if p != "[key]")
            msg = e["msg"]
            if "[key]" in e["loc"]:
                msg = f"unknown metric (expected one of: {', '.join(METRIC_KEYS)})"
            problems.append((str(path), loc, msg))
        raise ConfigError(problems) from None
    out = {}
    for proc, metrics in METRICS.items():
        out[proc] = tuple(
            m if m.key not in tol else replace(
                m, abs_tol=m.abs_tol if tol[m.key].abs is None else tol[m.key].abs,
                rel_tol=m.rel_tol if tol[m.key].rel is None else tol[m.key].rel,
                worse=m.worse if tol[m.key].worse is None else tol[m.key].worse)
            for m in metrics)
    return out


@dataclass(frozen=True)
class Line:
    """One compared metric of one run (a row of ``comparison.csv``)."""

    procedure: str
    run_id: str
    metric: str
    unit: str
    a: Optional[float | str]
    b: Optional[float | str]
    difference: Optional[float]
    tolerance: Optional[float]
    worse: str
    status: str

    def row(self) -> dict:
        return {"procedure": self.procedure, "run_id": self.run_id, "metric": self.metric, "unit": self.unit,
                "a": self.a, "b": self.b, "difference": self.difference, "tolerance": self.tolerance,
                "worse": self.worse, "status": self.status}



def numerical_tolerance(key: str, ra: dict, rb: dict) -> float:
    """The larger numerical uncertainty of metric ``key`` in the rows ``ra`` and ``rb`` of a run,
    when both carry one (``<metric>_unc``, :func:`ivdc_bench.procedures.uncertainty.unc_column`), else 0."""
    ua, ub = _num(ra.get(unc_column(key))), _num(rb.get(unc_column(key)))
    return 0.0 if ua is None or ub is None else max(ua, ub)


def judge(metric: Metric, a, b, numerical: float = 0.0) -> tuple[Optional[float], Optional[float], str]:
    """``(difference B - A, tolerance, status)`` of one metric; the tolerance is
    ``max(metric.tolerance(A), numerical)`` (``numerical``: :func:`numerical_tolerance`)."""
    fa, fb = _num(a), _num(b)
    if fa is None or fb is None:
        if fa is None and fb is None:
            return None, None, SAME
        return None, None, CHANGED if metric.worse == "none" else REGRESSION
    d = fb - fa
    tol = max(metric.tolerance(fa), numerical)
    if d == 0.0:
        return d, tol, SAME
    if metric.worse == "none":
        return d, None, CHANGED
    if metric.worse == "change":
        return d, tol, REGRESSION if abs(d) > tol else WITHIN
    worse_by = d if metric.worse == "higher" else -d
    if worse_by < 0:
        return d, tol, BETTER
    return d, tol, REGRESSION if worse_by > tol else WITHIN


def effort(frame, wheel_radius_m: float) -> dict:
    """Intervention effort of one run's time series (columns of :mod:`ivdc_bench.sim.signals`):
    ``brake_energy_kj``, ``afs_max_deg``, ``afs_integral_deg_s``."""
    t = np.asarray(frame["time_s"], float)
    vx = np.asarray(frame["vx_mps"], float)
    torque = sum(np.abs(np.asarray(frame[f"brake_{w}_nm"], float)) for w in ("lf", "rf", "lr", "rr"))
    afs = np.abs(np.asarray(frame["afs_correction_rad"], float))
    power_w = torque * np.abs(vx) / wheel_radius_m
    return {"brake_energy_kj": float(np.trapezoid(power_w, t)) / 1e3 if len(t) > 1 else 0.0,
            "afs_max_deg": float(np.max(afs)) / DEG if len(afs) else 0.0,
            "afs_integral_deg_s": float(np.trapezoid(afs, t)) / DEG if len(t) > 1 else 0.0}


_EFFORT_COLUMNS = ("time_s", "vx_mps", "afs_correction_rad", "brake_lf_nm", "brake_rf_nm", "brake_lr_nm",
                   "brake_rr_nm")


class RunResults:
    """The per-run metrics of one complete results directory (read from disk only)."""

    def __init__(self, run_dir: Path):
        self.dir = Path(run_dir)
        self.manifest, self.summary = results.load_summary(self.dir)
        vehicle = ((self.manifest.get("config") or {}).get("vehicle") or {})
        self.wheel_radius_m = _num(vehicle.get("wheel_radius_m"))

    def rows(self, procedure: str) -> dict:
        """``{run_id: row}`` of a procedure's table (SIS: one row, the final A)."""
        if procedure == "sis":
            sis = self.summary.get("sis")
            unc = unc_column("a_deg")
            return {} if not sis else {"A": {"a_deg": sis.get("a_deg"), unc: sis.get(unc)}}
        return {r["run_id"]: r for r in (self.summary["tables"].get(procedure) or []) if r.get("run_id")}

    def effort(self, procedure: str, run_id: str) -> dict:
        if self.wheel_radius_m is None:
            raise ResultsError(f"{self.dir / results.MANIFEST}: no vehicle.wheel_radius_m in the resolved config")
        frame = timeseries.read_timeseries(self.dir, procedure, run_id)
        missing = [c for c in _EFFORT_COLUMNS if c not in frame.columns]
        if missing:
            raise ResultsError(f"{self.dir}/timeseries/{procedure}/{run_id}: no column {', '.join(missing)}")
        return effort(frame, self.wheel_radius_m)


def _verdict_line(sa: dict, sb: dict) -> Line:
    va, vb = sa.get("verdict") or {}, sb.get("verdict") or {}
    pa, pb = va.get("passed"), vb.get("passed")
    status = SAME if pa == pb else (REGRESSION if pa is True and pb is not True else
                                    BETTER if pb is True else CHANGED)
    return Line("verdict", "-", "passed", "-", _flag(pa), _flag(pb), None, None, "lower", status)


def _flag(v):
    return None if v is None else ("pass" if v else "fail")


def _run_lines(proc: str, run_id: str, ra: Optional[dict], rb: Optional[dict]) -> list[Line]:
    """The pass/fail and outcome lines of a run present in both directories."""
    out = []
    if "passed" in ra or "passed" in rb:
        pa, pb = bool(ra.get("passed")), bool(rb.get("passed"))
        status = SAME if pa == pb else (REGRESSION if pa else BETTER)
        out.append(Line(proc, run_id, "passed", "-", _flag(pa), _flag(pb), None, None, "lower", status))
    if "outcome" in ra or "outcome" in rb:
        oa, ob = ra.get("outcome"), rb.get("outcome")
        # ok to a spin-out, or to a run that could not be completed (diverged, an FMU failed): worse
        worse = oa == "ok" and (ob == "spin-out" or ob in CAUSES)
        status = SAME if oa == ob else (REGRESSION if worse else CHANGED)
        out.append(Line(proc, run_id, "outcome", "-", oa, ob, None, None, "-", status))
    return out


def compare_runs(dir_a: Path, dir_b: Path, metrics: Optional[dict] = None) -> dict:
    """Compare the results directories ``dir_a`` (the reference) and ``dir_b``.

    Returns ``{"lines": [Line], "regressions": [Line], "a": dir_a, "b": dir_b}``; raises
    :class:`ResultsError` for a directory that is not a complete run.
    """
    metrics = METRICS if metrics is None else metrics
    a, b = RunResults(dir_a), RunResults(dir_b)
    lines = [_verdict_line(a.summary, b.summary)]
    for proc, proc_metrics in metrics.items():
        rows_a, rows_b = a.rows(proc), b.rows(proc)
        for run_id in list(rows_a) + [r for r in rows_b if r not in rows_a]:
            ra, rb = rows_a.get(run_id), rows_b.get(run_id)
            if ra is None or rb is None:
                lines.append(Line(proc, run_id, "run", "-", "present" if ra else None, "present" if rb else None,
                                  None, None, "-", MISSING if rb is None else NEW))
                continue
            lines.extend(_run_lines(proc, run_id, ra, rb))
            if proc != "sis":
                ra, rb = {**ra, **a.effort(proc, run_id)}, {**rb, **b.effort(proc, run_id)}
            for m in proc_metrics:
                d, tol, status = judge(m, ra.get(m.key), rb.get(m.key), numerical_tolerance(m.key, ra, rb))
                lines.append(Line(proc, run_id, m.key, m.unit, _num(ra.get(m.key)), _num(rb.get(m.key)), d, tol,
                                  m.worse, status))
    regressions = [ln for ln in lines if ln.status in (REGRESSION, MISSING)]
    return {"lines": lines, "regressions": regressions, "a": str(dir_a), "b": str(dir_b)}


def headline(result: dict) -> str:
    """The one-line outcome of a comparison (the CLI's last line)."""
    lines, regs = result["lines"], result["regressions"]
    n_changed = sum(ln.status not in (SAME,) for ln in lines)
    if not regs:
        return (f"NO REGRESSION: {result['b']} is no worse than {result['a']} beyond the tolerances "
                f"({len(lines)} metrics, {n_changed} differ)")
    shown = "; ".join(describe(ln) for ln in regs[:3]) + ("; ..." if len(regs) > 3 else "")
    return f"REGRESSION: {len(regs)} of {len(lines)} metrics worse than {result['a']} beyond the tolerances: {shown}"


def describe(ln: Line) -> str:
    if ln.difference is None:
        return f"{ln.procedure} {ln.run_id} {ln.metric}: {ln.a} -> {ln.b}"
    return (f"{ln.procedure} {ln.run_id} {ln.metric}: {ln.a:.4g} -> {ln.b:.4g} {ln.unit} "
            f"({ln.difference:+.3g}, tolerance {ln.tolerance:.3g})")


def write_comparison(result: dict, out_dir: Path) -> tuple[Path, Path]:
    """Write ``comparison.csv`` (every line) and ``comparison.html`` (self-contained) into ``out_dir``."""
    import pandas as pd
    from markupsafe import Markup

    from ..report.environment import environment

    out_dir = Path(out_dir)
    rows = [ln.row() for ln in result["lines"]]
    csv = results.write_atomic(out_dir / "comparison.csv", pd.DataFrame(rows, columns=list(Line.__dataclass_fields__))
                               .to_csv(index=False))
    env = environment()
    css, _, _ = env.loader.get_source(env, "report.css")
    changed = [ln for ln in result["lines"] if ln.status != SAME]
    html = env.get_template("compare.html.j2").render(
        css=Markup(css), a=result["a"], b=result["b"], headline=headline(result),
        regressions=result["regressions"], changed=changed, n_lines=len(result["lines"]),
        fmt=_fmt, regression_states=(REGRESSION, MISSING))
    return csv, results.write_atomic(out_dir / "comparison.html", html)


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
