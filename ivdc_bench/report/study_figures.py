"""The figures of the thesis's studies: steering ratio (Table 3.3), cornering-stiffness references
(Table 3.4) and AFS weights (Table 4.2). The two DLC studies' trajectories and yaw rates
(section 5.2, Table 5.2) are drawn in the browser (:mod:`~ivdc_bench.report.run_views`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..units import rad2deg
from .labels import axis_label, display_values
from .plotting import (
    decimate,
    empty_figure,
    frame,
    legend_below,
    new_figure,
    num,
    render_svg,
    safe_text,
)

if TYPE_CHECKING:   # pandas is imported where a figure is drawn (the figure workers)
    import pandas as pd

_THESIS_STYLE = dict(color="#555555", ls="--", marker="D", ms=4, mfc="white", lw=1.1)
_REFERENCE_STYLES = {"static": ("#E69F00", "--"), "live": ("#CC79A7", "-."), "literature": ("#009E73", ":"),
                     "mean": ("#56B4E9", (0, (6, 2, 1, 2)))}


def _draw_steering_ratio(rows, thesis_rows):
    import pandas as pd
    ours, thesis = frame(rows), frame(thesis_rows)
    if ours.empty and thesis.empty:
        return empty_figure("no steering-ratio runs")
    fig, axes = new_figure(8.0, 3.8, bottom=0.75, left=0.8)
    ax = axes[0, 0]
    tests, ticks = [], []
    for df in (thesis, ours):
        for r in df.to_dict("records"):
            t = r.get("test")
            if t not in tests:
                tests.append(t)
                ticks.append(safe_text(f"test {t}\n{r.get('setting', '')}\n{num(r.get('speed_kph')):g} km/h"))
    pos = {t: i for i, t in enumerate(tests)}
    values = []
    for df, label, style, dx in ((thesis, "thesis (Table 3.3, CarSim)",
                                  dict(marker="D", color="#555555", mfc="white"), -0.08),
                                 (ours, "ivdc-bench (our plant)", dict(marker="o", color="#0072B2"), 0.08)):
        if df.empty or "steering_ratio" not in df:
            continue
        x = np.array([pos[t] + dx for t in df["test"]])
        y = pd.to_numeric(df["steering_ratio"], errors="coerce").to_numpy(float)
        ax.plot(x, y, ls="none", ms=7, label=label, **style)
        for xi, yi in zip(x, y):
            if math.isfinite(yi):
                ax.annotate(f"{yi:.2f}", (xi, yi), xytext=(0, 7), textcoords="offset points", ha="center",
                            fontsize=7.5, color=style["color"])
        values.extend(v for v in y if math.isfinite(v))
    if values:
        lo, hi = min(values), max(values)
        pad = max(0.4, 0.25 * (hi - lo))
        ax.set_ylim(lo - pad, hi + pad)
    ax.set_xticks(range(len(tests)), ticks)
    ax.set_xlim(-0.5, len(tests) - 0.5)
    ax.set_ylabel("steering ratio delta_H / delta [-]")
    ax.set_title("Steady-state steering ratio per run: the thesis's vs ours")
    ax.legend(loc="upper left", ncols=2)
    return fig


def study_steering_ratio(rows, thesis_rows) -> str:
    """Steady-state steering ratio per run (Table 3.3): ours and the thesis's as points per test."""
    return render_svg(_draw_steering_ratio, "study-steering-ratio", rows, thesis_rows)


def _draw_cornering_stiffness(plant, refs, rows):
    if plant is None or not len(plant):
        return empty_figure("no cornering-stiffness run")
    fig, axes = new_figure(8.0, 5.6, 2, 1, sharex=True, hgap=0.2, height_ratios=[3, 2], bottom=1.15)
    ax, ax_err = axes[:, 0]
    rmse = {r.get("set"): num(r.get("rmse_yaw_rate_deg_s")) for r in (rows or [])}
    cols = []
    if refs is not None and len(refs):
        cols = [k for k in _REFERENCE_STYLES if f"yaw_rate_ref_{k}_rad_s" in refs]
    t, r = decimate(plant["time_s"], display_values(plant, "yaw_rate_rad_s"))
    ax.plot(t, r, color="#222222", lw=2.2, alpha=0.85, label="plant yaw rate")
    if cols:
        n = min(len(refs), len(plant))
        t_ref = refs["time_s"].to_numpy(float)[:n]
        plant_on_ref = np.interp(t_ref, plant["time_s"].to_numpy(float), display_values(plant, "yaw_rate_rad_s"))
        for key in cols:
            colour, ls = _REFERENCE_STYLES[key]
            ref = rad2deg(refs[f"yaw_rate_ref_{key}_rad_s"].to_numpy(float))[:n]
            td, rd, ed = decimate(t_ref, ref, ref - plant_on_ref)
            e = rmse.get(key, float("nan"))
            label = f"reference, {key} set" + (f" (RMSE {e:.3g} deg/s)" if math.isfinite(e) else "")
            ax.plot(td, rd, color=colour, ls=ls, lw=1.3, label=label)
            ax_err.plot(td, ed, color=colour, ls=ls, lw=1.2)
    ax_err.axhline(0.0, color="#222222", lw=0.8)
    ax.set_ylabel(axis_label("yaw_rate_rad_s"))
    ax_err.set_ylabel(axis_label("yaw_rate_rad_s", "reference - plant"))
    ax_err.set_xlabel(axis_label("time_s"))
    ax.set_title("Bicycle reference (eq. 4.3) with four cornering-stiffness sets vs the plant (SIS, 120 km/h)")
    if len(t):
        ax_err.set_xlim(float(t[0]), float(t[-1]))
    legend_below(fig, [ax], ncols=2)
    return fig


def study_cornering_stiffness(plant: pd.DataFrame, references: pd.DataFrame | None, rows=None) -> str:
    """Plant yaw rate and the bicycle reference of each cornering-stiffness set (Table 3.4) vs time.

    ``plant``: the study run's time series (SI); ``references``: the
    ``cornering_stiffness_references`` series (time_s, yaw_rate_ref_<set>_rad_s); ``rows``: the
    study's table (RMSE per set, shown in the legend). Lower panel: reference minus plant.
    """
    return render_svg(_draw_cornering_stiffness, "study-cornering-stiffness", plant, references, rows)


#: Table 4.2 columns drawn by the AFS-weight figure: (column, axis label).
AFS_WEIGHT_COLUMNS = (("rmse_yaw_rate_deg_s", "RMSE yaw rate [deg/s]"),
                      ("rmse_side_slip_deg", "RMSE side slip [deg]"),
                      ("rmse_side_slip_estimator_deg", "RMSE side-slip estimator [deg]"),
                      ("rmse_side_slip_rate_estimator_deg_s", "RMSE side-slip-rate estimator [deg/s]"))


def _weight_split(df):
    import pandas as pd
    if df.empty or "weight_yaw" not in df:
        return df, df
    w = pd.to_numeric(df["weight_yaw"], errors="coerce")
    return df[w.notna()].assign(weight_yaw=w[w.notna()]).sort_values("weight_yaw"), df[w.isna()]


def _draw_afs_weights(rows, thesis_rows):
    import pandas as pd
    ours, thesis = frame(rows), frame(thesis_rows)
    if ours.empty:
        return empty_figure("no AFS-weight runs")
    ctrl, ref = _weight_split(ours)
    t_ctrl, t_ref = _weight_split(thesis)
    fig, axes = new_figure(8.0, 6.4, 2, 2, sharex=True, bottom=1.2, hgap=0.45, wgap=0.9, top=0.65)
    ref_outcome = str(ref["outcome"].iloc[0]) if len(ref) and "outcome" in ref else ""
    for ax, (col, label) in zip(axes.ravel(), AFS_WEIGHT_COLUMNS):
        vals = []
        if col in ctrl and len(ctrl):
            y = pd.to_numeric(ctrl[col], errors="coerce").to_numpy(float)
            ax.plot(ctrl["weight_yaw"].to_numpy(float), y, "-o", ms=4, color="#0072B2",
                    label="ivdc-bench, controlled")
            vals.extend(y)
        if col in t_ctrl and len(t_ctrl):
            y = pd.to_numeric(t_ctrl[col], errors="coerce").to_numpy(float)
            ax.plot(t_ctrl["weight_yaw"].to_numpy(float), y, label="thesis (Table 4.2), controlled", **_THESIS_STYLE)
            vals.extend(y)
        if col in ref and len(ref):
            v = num(ref[col].iloc[0])
            if math.isfinite(v):
                ax.axhline(v, color="#D55E00", lw=1.4,
                           label="ivdc-bench, no controller" + (f" ({ref_outcome})" if ref_outcome else ""))
                vals.append(v)
        if col in t_ref and len(t_ref):
            v = num(t_ref[col].iloc[0])
            if math.isfinite(v):
                ax.axhline(v, color="#D55E00", lw=1.2, ls="--", alpha=0.8, label="thesis, no controller")
                vals.append(v)
        pos = [v for v in vals if math.isfinite(v) and v > 0]
        if pos and max(pos) / min(pos) > 10.0:
            from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

            ax.set_yscale("log")
            decades = math.log10(max(pos) / min(pos))
            ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0) if decades < 2.0 else (1.0,)))
            ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.yaxis.set_minor_formatter(NullFormatter())
            ax.set_ylim(min(pos) / 1.6, max(pos) * 1.6)
            label += " (log)"
        elif pos:
            ax.set_ylim(0.0, max(pos) * 1.08)
        ax.set_ylabel(label)
        ax.set_xlim(-0.05, 1.05)
    for ax in axes[1]:
        ax.set_xlabel("AFS weight w1 (yaw rate); w2 = 1 - w1")
    fig.suptitle("AFS weight sweep (Table 4.2): RMSE vs w1; no-controller reference as horizontal lines")
    legend_below(fig, list(axes.ravel()), ncols=2)
    return fig


def study_afs_weights(rows, thesis_rows) -> str:
    """The four RMSEs of Table 4.2 vs the AFS weight w1: ours solid, the thesis's dashed, the
    uncontrolled reference rows as horizontal lines (log axis where values span > 10x)."""
    return render_svg(_draw_afs_weights, "study-afs-weights", rows, thesis_rows)
