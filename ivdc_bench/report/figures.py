"""The report's figures: plain data in (DataFrames, row dicts), an inline SVG string out.

Each function draws one figure with matplotlib on its own :class:`~matplotlib.figure.Figure`
(Agg canvas, no pyplot state, so it is safe in threads and never opens a window) and returns
it as an ``<svg>`` element ready to be placed in an HTML page: text stays text
(``svg.fonttype: none``), the XML prolog, DOCTYPE and metadata are stripped, there is no
external reference, and element ids are prefixed per figure so several figures can share one
page. Long lines are decimated to at most :data:`MAX_POINTS` points. Layouts are fixed (margins
in inches, no constrained or tight layout): each figure is drawn once, which keeps a full
report's rendering to a few seconds.

Figures: SIS regression; SwD ratios, displacement and per-run time histories; the six DLC
figures; one per study of the thesis (steering ratio, cornering-stiffness references, AFS
weights, and the two DLC studies' trajectories and yaw rates); the robustness histograms and
utilisation small multiples.

Time series arrive in SI (the columns of :data:`ivdc_bench.simulation.SIGNALS`); axes show
degrees, deg/s, g and m, and every label says its unit. Tables arrive as the bench writes
them (deg, deg/s, m, %, g).
"""

from __future__ import annotations

import io
import math
import re

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from ..controller.references import side_slip_bound, stable_region_boundary
from ..regulation.rules import (
    LATERAL_DISPLACEMENT_LIMIT_LIGHT_M,
    LATERAL_DISPLACEMENT_TIME_S,
    RESPONSIVENESS_MIN_AMPLITUDE_FACTOR,
    SIS_REGRESSION_WINDOW_G,
    SIS_SPEED_MPS,
    SIS_TARGET_G,
    YAW_RATIO_175_DELAY_S,
    YAW_RATIO_175_LIMIT,
    YAW_RATIO_1_DELAY_S,
    YAW_RATIO_1_LIMIT,
)
from ..units import mps22g, mps2kph, rad2deg

#: Largest number of points drawn per line.
MAX_POINTS = 1000

#: FMVSS 126 S5.2.1 / S5.2.2 limits of the yaw-rate ratios [%] (drawn as limit lines).
RATIO_1_LIMIT_PCT = 100.0 * YAW_RATIO_1_LIMIT
RATIO_175_LIMIT_PCT = 100.0 * YAW_RATIO_175_LIMIT
#: FMVSS 126 S5.2.3 lateral displacement limit for vehicles of GVWR <= 3500 kg [m].
DISPLACEMENT_LIMIT_M = LATERAL_DISPLACEMENT_LIMIT_LIGHT_M
#: Labels of the evaluation instants (S5.2.1-S5.2.3): axis texts ("COS + 1.00 s") and markers ("COS+1.00").
_COS_1 = f"COS + {YAW_RATIO_1_DELAY_S:.2f} s"
_COS_175 = f"COS + {YAW_RATIO_175_DELAY_S:.2f} s"
_BOS_DISP = f"BOS + {LATERAL_DISPLACEMENT_TIME_S:.2f} s"
_COS_1_MARK = f"COS+{YAW_RATIO_1_DELAY_S:.2f}"
_COS_175_MARK = f"COS+{YAW_RATIO_175_DELAY_S:.2f}"
_BOS_DISP_MARK = f"BOS+{LATERAL_DISPLACEMENT_TIME_S:.2f}"
_LIMITS_PCT = f"{RATIO_1_LIMIT_PCT:g} % / {RATIO_175_LIMIT_PCT:g} %"

_RC = {
    "svg.fonttype": "none",
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans", "Arial", "Helvetica", "Liberation Sans"],
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "lines.linewidth": 1.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
}

#: Colours (Okabe-Ito, colour-blind safe).
_VEHICLE_COLOURS = {"controlled": "#0072B2", "uncontrolled": "#D55E00"}
_CASE_COLOURS = {"none": "#D55E00", "afs": "#0072B2", "dyc": "#009E73", "afs_dyc": "#CC79A7"}
_EXTRA_COLOURS = ("#E69F00", "#56B4E9", "#F0E442", "#000000", "#999999")
_SERIES_STYLES = {"ccw": ("-", "o"), "cw": ("--", "s")}
_WHEEL_STYLES = (("brake_lf_nm", "left front", "#0072B2", "-"), ("brake_rf_nm", "right front", "#56B4E9", "--"),
                 ("brake_lr_nm", "left rear", "#D55E00", "-"), ("brake_rr_nm", "right rear", "#E69F00", "--"))
_SPIN_STYLE = dict(marker="X", s=70, facecolors="none", edgecolors="#B00020", linewidths=1.4, zorder=5)

# ----------------------------------------------------------------------------- helpers

def _text(s) -> str:
    """A string for a matplotlib label: ``$`` would start mathtext, so it is escaped."""
    return str(s).replace("$", r"\$")


def _colour(mapping: dict, key, index: int) -> str:
    return mapping.get(key, _EXTRA_COLOURS[index % len(_EXTRA_COLOURS)])


def decimate(x, *ys, max_points: int = MAX_POINTS):
    """Every k-th sample of ``x`` and ``ys`` so at most ``max_points`` remain (last sample kept)."""
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    if n <= max_points:
        return (x, *(np.asarray(y, dtype=float) for y in ys))
    step = int(math.ceil((n - 1) / (max_points - 1)))
    idx = np.arange(0, n, step)
    if idx[-1] != n - 1:
        idx = np.append(idx[: max_points - 1], n - 1)
    return (x[idx], *(np.asarray(y, dtype=float)[idx] for y in ys))


def break_wraps(y, jump: float = 180.0):
    """``y`` with NaN where it jumps by more than ``jump`` (a wrapped angle), so no line crosses the plot."""
    y = np.array(y, dtype=float)
    if y.size > 1:
        wrap = np.abs(np.diff(y)) > jump
        y[1:][wrap] = np.nan
    return y


def _margins(width_in, height_in, nrows, ncols, left, right, top, bottom, hgap, wgap) -> dict:
    """``subplots_adjust`` fractions from margins and gaps in inches."""
    aw = max((width_in - left - right - (ncols - 1) * wgap) / ncols, 0.1)
    ah = max((height_in - top - bottom - (nrows - 1) * hgap) / nrows, 0.1)
    return {"left": left / width_in, "right": 1.0 - right / width_in, "bottom": bottom / height_in,
            "top": 1.0 - top / height_in, "wspace": wgap / aw if ncols > 1 else 0.0,
            "hspace": hgap / ah if nrows > 1 else 0.0}


def _new_figure(width_in: float, height_in: float, nrows: int = 1, ncols: int = 1, *, left=0.8, right=0.2,
                top=0.4, bottom=0.55, hgap=0.65, wgap=0.8, **kw):
    """A figure with a fixed layout: margins and gaps between axes in inches.

    A fixed layout instead of matplotlib's constrained or tight layout: those measure every
    text artist and draw each figure twice, which was most of a report's rendering time.
    The defaults fit a title, tick labels and axis labels of the report's font sizes.
    """
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False,
                        gridspec_kw=_margins(width_in, height_in, nrows, ncols, left, right, top, bottom, hgap, wgap),
                        **kw)
    return fig, axes


_ID_RE = re.compile(r'\bid="([^"]+)"')


def _to_svg(fig: Figure, key: str) -> str:
    """Serialise ``fig`` as an inline ``<svg>`` element (no prolog, unique ids)."""
    buf = io.StringIO()
    fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None, "Format": None, "Type": None})
    svg = buf.getvalue()
    start = svg.find("<svg")
    svg = svg[start:]
    svg = re.sub(r"<metadata>.*?</metadata>\s*", "", svg, flags=re.S)
    # Inline SVG in HTML5 needs no namespace declarations; dropping them leaves no URL at all.
    svg = re.sub(r'\s+xmlns(:\w+)?="[^"]*"', "", svg)
    prefix = f"{key}-"
    ids = set(_ID_RE.findall(svg))
    if ids:
        svg = _ID_RE.sub(lambda m: f'id="{prefix}{m.group(1)}"', svg)
        svg = re.sub(r'(href="#)([^"]+)"', lambda m: f'{m.group(1)}{prefix}{m.group(2)}"'
                     if m.group(2) in ids else m.group(0), svg)
        svg = re.sub(r"url\(#([^)]+)\)", lambda m: f"url(#{prefix}{m.group(1)})" if m.group(1) in ids
                     else m.group(0), svg)
    svg = svg.replace("<svg ", f'<svg class="figure" role="img" aria-label="{key}" ', 1)
    return svg.strip() + "\n"


def _render(draw, key: str, *args, **kwargs) -> str:
    """Draw with the report's style and return the SVG.

    ``key`` names the figure: it prefixes the SVG's ids and salts matplotlib's hashed ids, so
    the output is deterministic (a report can be diffed) and unique per figure of a page.
    """
    key = "fig-" + re.sub(r"[^A-Za-z0-9_-]+", "-", key)
    with matplotlib.rc_context({**_RC, "svg.hashsalt": key}):
        fig = draw(*args, **kwargs)
        return _to_svg(fig, key)


def _rows(table) -> pd.DataFrame:
    return table.copy() if isinstance(table, pd.DataFrame) else pd.DataFrame(list(table))


def _num(v, default=float("nan")) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return default
    return f if math.isfinite(f) else default


def _case_grid(n: int):
    """(rows, cols) of small multiples for ``n`` cases."""
    if n <= 2:
        return 1, max(n, 1)
    if n <= 4:
        return 2, 2
    return int(math.ceil(n / 3)), 3


def _case_axes(cases: dict, height_per_row: float = 2.6, sharex=True, sharey=False):
    """Small multiples, one axes per case. Returns ``(fig, axes, finish)``: call ``finish()``
    after labelling to keep axis labels only where the shared tick labels are shown."""
    n = len(cases)
    rows, cols = _case_grid(n)
    fig, axes = _new_figure(8.0, 0.8 + height_per_row * rows, rows, cols, sharex=sharex, sharey=sharey,
                            top=0.8, bottom=0.5, hgap=0.5 if sharex else 0.8, wgap=0.85 if not sharey else 0.3,
                            left=0.85)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.set_visible(False)
    inner_x = [sharex and i + cols < n for i in range(n)]
    for i in range(n):
        if sharex and not inner_x[i] and i // cols < rows - 1:
            flat[i].xaxis.set_tick_params(labelbottom=True)   # nothing below it: show its times

    def finish():
        for i, ax in enumerate(flat[:n]):
            if inner_x[i]:
                ax.set_xlabel("")
            if sharey and i % cols:
                ax.set_ylabel("")

    return fig, flat[:n], finish


def _empty(message: str, width=8.0, height=2.0) -> Figure:
    fig, axes = _new_figure(width, height)
    ax = axes[0, 0]
    ax.axis("off")
    ax.text(0.5, 0.5, _text(message), ha="center", va="center", transform=ax.transAxes)
    return fig


# ----------------------------------------------------------------------------- SIS

def _draw_sis(runs, sis_rows, a_deg, thesis_a_deg):
    rows = _rows(sis_rows)
    if rows.empty:
        return _empty("no SIS runs")
    fig, axes = _new_figure(8.0, 4.6)
    ax = axes[0, 0]
    lo = _num(rows["window_low_g"].iloc[0], SIS_REGRESSION_WINDOW_G[0])
    hi = _num(rows["window_high_g"].iloc[0], SIS_REGRESSION_WINDOW_G[1])
    ax.axvspan(lo, hi, color="#0072B2", alpha=0.08, lw=0, label=f"fit window {lo:g}-{hi:g} g")
    ay_max = 0.0
    for i, r in enumerate(rows.to_dict("records")):
        colour = None
        df = runs.get(r["run_id"])
        style = "-" if str(r.get("direction")) == "ccw" else "--"
        if df is not None and len(df):
            ay = np.abs(mps22g(df["ay_mps2"].to_numpy()))
            hw = np.abs(rad2deg(df["handwheel_rad"].to_numpy()))
            ay_d, hw_d = decimate(ay, hw)
            line, = ax.plot(ay_d, hw_d, style, lw=1.0, alpha=0.8, color=colour, label=_text(r["run_id"]))
            colour = line.get_color()
            ay_max = max(ay_max, float(np.nanmax(ay)) if ay.size else 0.0)
        slope, icpt = _num(r.get("slope_deg_per_g")), _num(r.get("intercept_deg"))
        if math.isfinite(slope) and math.isfinite(icpt):
            g = np.array([0.0, max(hi * 1.25, 0.45)])
            ax.plot(g, icpt + slope * g, ":", lw=1.0, color=colour or "#333333", alpha=0.9)
    g = np.array([lo, hi])
    first = rows.iloc[0]
    slope, icpt = _num(first.get("slope_deg_per_g")), _num(first.get("intercept_deg"))
    if math.isfinite(slope) and math.isfinite(icpt):
        ax.plot(g, icpt + slope * g, "-", lw=3.0, color="#222222", alpha=0.55,
                label=f"fit: {slope:.4g} deg/g x |a_y| + {icpt:.3g} deg")
    a = _num(a_deg)
    if math.isfinite(a):
        ax.axvline(SIS_TARGET_G, color="#555555", lw=0.8, ls="-.")
        ax.plot([SIS_TARGET_G], [a], "o", ms=8, color="#B00020", zorder=6, label=f"A = {a:.1f} deg at {SIS_TARGET_G:g} g")
        ax.annotate(f"A = {a:.1f} deg", (SIS_TARGET_G, a), xytext=(12, -18), textcoords="offset points",
                    color="#B00020", fontsize=9, fontweight="bold")
    t = _num(thesis_a_deg)
    if math.isfinite(t):
        ax.plot([SIS_TARGET_G], [t], "D", ms=6, mfc="none", mec="#444444", zorder=6, label=f"thesis A = {t:.2f} deg")
    ax.set_xlim(0.0, max(0.55, min(ay_max * 1.02, 1.2)) if ay_max else 0.55)
    top = [a * 2.2 if math.isfinite(a) else 0.0, t * 1.6 if math.isfinite(t) else 0.0]
    ax.set_ylim(0.0, max(top) if max(top) > 0 else None)
    ax.set_xlabel("lateral acceleration |a_y| [g]")
    ax.set_ylabel("handwheel angle |delta_H| [deg]")
    ax.set_title("Slowly increasing steer: handwheel angle vs lateral acceleration "
                 f"({float(mps2kph(SIS_SPEED_MPS)):g} km/h)")
    ax.legend(loc="upper left", ncols=2)
    return fig


def sis_regression(runs: dict, sis_rows, a_deg, thesis_a_deg=None) -> str:
    """Handwheel angle [deg] vs lateral acceleration [g] of every SIS run, in the steer's frame.

    ``runs``: run_id -> time-series DataFrame (SI); ``sis_rows``: the ``sis`` table (list of
    dicts or DataFrame: run_id, direction, slope_deg_per_g, intercept_deg, window_low_g,
    window_high_g); ``a_deg``: the final A, marked at 0.3 g; ``thesis_a_deg`` beside it.
    """
    return _render(_draw_sis, "sis-regression", runs, sis_rows, a_deg, thesis_a_deg)


# ----------------------------------------------------------------------------- SwD sweeps

def _series_groups(df: pd.DataFrame):
    keys = [k for k in ("vehicle", "series") if k in df.columns]
    for i, (name, g) in enumerate(df.groupby(keys, sort=False)):
        vehicle, series = (name if isinstance(name, tuple) else (name, ""))
        yield i, str(vehicle), str(series), g.sort_values("amplitude_deg")


def _spin_mask(g: pd.DataFrame):
    return (g["outcome"].astype(str) == "spin-out").to_numpy() if "outcome" in g else np.zeros(len(g), bool)


def _draw_swd_ratios(swd_rows):
    df = _rows(swd_rows)
    if df.empty:
        return _empty("no sine-with-dwell runs")
    fig, axes = _new_figure(8.0, 4.4, 1, 2, sharex=True, bottom=0.95, wgap=0.8)
    panels = (("ratio_1_pct", RATIO_1_LIMIT_PCT, f"yaw rate at {_COS_1} / peak [%]", _COS_1),
              ("ratio_175_pct", RATIO_175_LIMIT_PCT, f"yaw rate at {_COS_175} / peak [%]", _COS_175))
    for ax, (col, limit, ylabel, title) in zip(axes[0], panels):
        vals = pd.to_numeric(df[col], errors="coerce")
        finite = vals[np.isfinite(vals)]
        ymax = max(limit * 1.3, float(finite.max()) * 1.08 if len(finite) else 0.0)
        ymin = min(-5.0, float(finite.min()) * 1.08 if len(finite) else 0.0)
        for i, vehicle, series, g in _series_groups(df):
            ls, mk = _SERIES_STYLES.get(series, ("-", "^"))
            amp = g["amplitude_deg"].to_numpy(float)
            y = pd.to_numeric(g[col], errors="coerce").to_numpy(float)
            ax.plot(amp, y, ls=ls, marker=mk, ms=3.5, color=_colour(_VEHICLE_COLOURS, vehicle, i),
                    label=_text(f"{vehicle}, {series}"))
            spin = _spin_mask(g)
            if spin.any():
                ys = np.where(np.isfinite(y[spin]), y[spin], ymax * 0.97)
                ax.scatter(amp[spin], ys, label="spin-out", **_SPIN_STYLE)
        ax.axhline(limit, color="#B00020", lw=1.2, ls="--")
        ax.text(0.01, limit, f" limit {limit:g} %", color="#B00020", va="bottom", ha="left",
                transform=ax.get_yaxis_transform(), fontsize=8)
        ax.set_ylim(ymin, ymax)
        ax.set_xlabel("handwheel amplitude [deg]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"Lateral stability: {title}")
    handles, labels = [], []
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    order = sorted(range(len(labels)), key=lambda k: labels[k] == "spin-out")
    fig.legend([handles[k] for k in order], [labels[k] for k in order], loc="lower center",
               bbox_to_anchor=(0.5, 0.0), ncols=min(5, len(labels)), frameon=False)
    return fig


def swd_ratios(swd_rows) -> str:
    """Yaw-rate ratios at COS + 1.00 s and COS + 1.75 s [%] vs amplitude [deg].

    One line per vehicle (controlled / uncontrolled) and series (ccw / cw), the 35 % and 20 %
    limits, spin-outs marked. ``swd_rows``: the ``swd`` table.
    """
    return _render(_draw_swd_ratios, "swd-ratios", swd_rows)


def _draw_swd_displacement(swd_rows, a_deg):
    df = _rows(swd_rows)
    if df.empty:
        return _empty("no sine-with-dwell runs")
    fig, axes = _new_figure(8.0, 4.0)
    ax = axes[0, 0]
    limit = DISPLACEMENT_LIMIT_M
    if "displacement_limit_m" in df:
        lims = pd.to_numeric(df["displacement_limit_m"], errors="coerce").dropna()
        if len(lims):
            limit = float(lims.iloc[0])
    amps = df["amplitude_deg"].to_numpy(float)
    xmax = float(np.nanmax(amps)) * 1.04 if len(amps) else 1.0
    a = _num(a_deg)
    if math.isfinite(a):
        start = RESPONSIVENESS_MIN_AMPLITUDE_FACTOR * a
        if start < xmax:
            ax.axvspan(start, xmax, color="#009E73", alpha=0.08, lw=0,
                       label=f"responsiveness applies (amplitude >= {RESPONSIVENESS_MIN_AMPLITUDE_FACTOR:g}A = "
                             f"{start:.1f} deg)")
        ax.axvline(start, color="#009E73", lw=0.8, ls=":")
    spin_labelled = False
    for i, vehicle, series, g in _series_groups(df):
        ls, mk = _SERIES_STYLES.get(series, ("-", "^"))
        amp = g["amplitude_deg"].to_numpy(float)
        y = pd.to_numeric(g["displacement_m"], errors="coerce").to_numpy(float)
        ax.plot(amp, y, ls=ls, marker=mk, ms=3.5, color=_colour(_VEHICLE_COLOURS, vehicle, i),
                label=_text(f"{vehicle}, {series}"))
        spin = _spin_mask(g) & np.isfinite(y)
        if spin.any():
            ax.scatter(amp[spin], y[spin], label=None if spin_labelled else "spin-out", **_SPIN_STYLE)
            spin_labelled = True
    ax.axhline(limit, color="#B00020", lw=1.2, ls="--", label=f"limit {limit:g} m")
    ax.set_xlim(0.0, xmax)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("handwheel amplitude [deg]")
    ax.set_ylabel(f"lateral displacement at {_BOS_DISP} [m]")
    ax.set_title(f"Responsiveness: lateral displacement of the CG at {_BOS_DISP}")
    ax.legend(loc="lower right", ncols=2)
    return fig


def swd_displacement(swd_rows, a_deg) -> str:
    """Lateral displacement at BOS + 1.07 s [m] vs amplitude [deg], limit line, 5A region shaded."""
    return _render(_draw_swd_displacement, "swd-displacement", swd_rows, a_deg)


# ----------------------------------------------------------------------------- SwD run

def _draw_swd_run(ts, row, a_deg):
    row = dict(row)
    t = ts["time_s"].to_numpy(float)
    fig, axes = _new_figure(8.0, 6.2, 3, 1, sharex=True, hgap=0.15)
    ax_hw, ax_r, ax_ay = axes[:, 0]
    td, hw, r, rdes, ay = decimate(t, rad2deg(ts["handwheel_rad"].to_numpy(float)),
                                   rad2deg(ts["yaw_rate_rad_s"].to_numpy(float)),
                                   rad2deg(ts["yaw_rate_des_rad_s"].to_numpy(float)) if "yaw_rate_des_rad_s" in ts
                                   else np.full(t.shape, np.nan),
                                   mps22g(ts["ay_mps2"].to_numpy(float)))
    ax_hw.plot(td, hw, color="#333333", label="handwheel")
    ax_r.plot(td, r, color="#0072B2", label="yaw rate")
    if np.isfinite(rdes).any():
        ax_r.plot(td, rdes, color="#E69F00", ls="--", lw=1.1, label="desired yaw rate (eq. 4.3, bounded)")
    ax_ay.plot(td, ay, color="#009E73", label="lateral acceleration")
    bos, cos = _num(row.get("bos_s")), _num(row.get("cos_s"))
    marks = []
    if math.isfinite(bos):
        marks += [(bos, "BOS", "#777777", "-"),
                  (bos + LATERAL_DISPLACEMENT_TIME_S, _BOS_DISP_MARK, "#009E73", "--")]
    if math.isfinite(cos):
        marks += [(cos, "COS", "#777777", "-"),
                  (cos + YAW_RATIO_1_DELAY_S, _COS_1_MARK, "#B00020", "--"),
                  (cos + YAW_RATIO_175_DELAY_S, _COS_175_MARK, "#B00020", ":")]
    for tm, label, colour, ls in marks:
        for ax in (ax_hw, ax_r, ax_ay):
            ax.axvline(tm, color=colour, lw=0.9, ls=ls, alpha=0.9)
        ax_hw.text(tm, 1.0, label, rotation=90, ha="right", va="top", fontsize=7, color=colour,
                   transform=ax_hw.get_xaxis_transform())
    peak, t_peak = _num(row.get("peak_yaw_rate_deg_s")), _num(row.get("t_peak_s"))
    if math.isfinite(peak) and math.isfinite(t_peak):
        ax_r.plot([t_peak], [peak], "v" if peak < 0 else "^", ms=8, color="#B00020", zorder=6,
                  label=f"peak {peak:.3g} deg/s at {t_peak:.3g} s")
        if math.isfinite(cos):
            for dt, key, frac in ((YAW_RATIO_1_DELAY_S, "yaw_rate_cos_1_deg_s", RATIO_1_LIMIT_PCT),
                                  (YAW_RATIO_175_DELAY_S, "yaw_rate_cos_175_deg_s", RATIO_175_LIMIT_PCT)):
                val = _num(row.get(key))
                ax_r.hlines(peak * frac / 100.0, cos + dt - 0.18, cos + dt + 0.18, colors="#B00020", lw=2.0)
                if math.isfinite(val):
                    ax_r.plot([cos + dt], [val], "o", ms=5, color="#B00020", mfc="white", zorder=6)
            ax_r.plot([], [], "o", ms=5, color="#B00020", mfc="white", label=f"yaw rate at {_COS_1_MARK} / +{YAW_RATIO_175_DELAY_S:.2f}")
            ax_r.plot([], [], "-", lw=2.0, color="#B00020", label=f"limits {_LIMITS_PCT} of the peak")
    disp = _num(row.get("displacement_m"))
    if math.isfinite(bos) and math.isfinite(disp):
        ax_ay.text(bos + LATERAL_DISPLACEMENT_TIME_S, 0.97, f" Y({_BOS_DISP_MARK}) = {disp:.3g} m", color="#009E73", fontsize=8,
                   transform=ax_ay.get_xaxis_transform(), ha="left", va="top")
    ax_hw.set_ylabel("handwheel [deg]")
    ax_r.set_ylabel("yaw rate [deg/s]")
    ax_ay.set_ylabel("lateral acc. [g]")
    ax_ay.set_xlabel("time [s]")
    ax_r.legend(loc="best", fontsize=7, ncols=2)
    amp = _num(row.get("amplitude_deg"))
    a = _num(a_deg)
    ratio = _num(row.get("amplitude_over_a"))
    if not math.isfinite(ratio) and math.isfinite(a) and a > 0:
        ratio = amp / a
    verdict = "PASS" if row.get("passed") is True else ("FAIL" if row.get("passed") is False else "not judged")
    outcome = str(row.get("outcome", ""))
    title = f"{row.get('run_id', '')}: {row.get('vehicle', '')}, {row.get('series', '')}, amplitude {amp:.4g} deg"
    if math.isfinite(ratio):
        title += f" ({ratio:.3g}A)"
    title += f": {verdict}" + (f" ({outcome})" if outcome and outcome != "ok" else "")
    ax_hw.set_title(_text(title), color="#B00020" if verdict == "FAIL" else "#1B5E20")
    if len(td):
        ax_ay.set_xlim(float(td[0]), float(td[-1]))
    return fig


def swd_time_history(ts: pd.DataFrame, row: dict, a_deg=None) -> str:
    """One SwD run: handwheel [deg]; yaw rate and desired yaw rate [deg/s]; lateral acc. [g].

    Vertical markers at BOS, COS, COS + 1.00 s, COS + 1.75 s, BOS + 1.07 s (from the run's
    ``swd`` table row: bos_s, cos_s), the first yaw-rate peak after the reversal marked
    (t_peak_s, peak_yaw_rate_deg_s), and the 35 % / 20 % limits at the evaluation times.
    """
    return _render(_draw_swd_run, f"swd-run-{row.get('run_id', 'run')}", ts, row, a_deg)


# ----------------------------------------------------------------------------- DLC

def _case_title(case, row):
    row = row or {}
    label = row.get("afs_dyc") or case
    outcome = row.get("outcome")
    return _text(f"{case} ({label})" + (f": {outcome}" if outcome else ""))


def _draw_dlc_yaw(cases, rows):
    if not cases:
        return _empty("no DLC runs")
    fig, flat, finish = _case_axes(cases)
    for i, (ax, (case, ts)) in enumerate(zip(flat, cases.items())):
        t, r, rd = decimate(ts["time_s"], rad2deg(ts["yaw_rate_rad_s"].to_numpy(float)),
                            rad2deg(ts["yaw_rate_des_rad_s"].to_numpy(float)))
        ax.plot(t, r, color=_colour(_CASE_COLOURS, case, i), label="yaw rate")
        ax.plot(t, rd, color="#333333", ls="--", lw=1.0, label="desired yaw rate")
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_ylabel("yaw rate [deg/s]")
        ax.set_xlabel("time [s]")
        ax.legend(loc="best", fontsize=7)
    finish()
    fig.suptitle("DLC: yaw rate vs desired yaw rate")
    return fig


def dlc_yaw_rate(cases: dict, rows: dict | None = None) -> str:
    """Yaw rate and desired yaw rate [deg/s] vs time, one panel per DLC case.

    ``cases``: case -> time-series DataFrame (SI); ``rows``: case -> its ``dlc`` table row.
    """
    return _render(_draw_dlc_yaw, "dlc-yaw-rate", cases, rows or {})


def _draw_dlc_side_slip(cases, rows, mu):
    if not cases:
        return _empty("no DLC runs")
    fig, flat, finish = _case_axes(cases)
    bound = float(np.rad2deg(side_slip_bound(mu))) if mu is not None and math.isfinite(_num(mu)) else None
    for i, (ax, (case, ts)) in enumerate(zip(flat, cases.items())):
        cols = [rad2deg(ts["side_slip_rad"].to_numpy(float))]
        has_des = "side_slip_des_rad" in ts
        if has_des:
            cols.append(rad2deg(ts["side_slip_des_rad"].to_numpy(float)))
        t, *ys = decimate(ts["time_s"], *cols)
        ax.plot(t, break_wraps(ys[0]), color=_colour(_CASE_COLOURS, case, i), label="side slip")
        if has_des:
            ax.plot(t, ys[1], color="#333333", ls="--", lw=1.0, label="desired side slip")
        if bound is not None:
            ax.axhspan(-bound, bound, color="#009E73", alpha=0.08, lw=0)
            for b in (bound, -bound):
                ax.axhline(b, color="#009E73", lw=1.0, ls=":")
            ax.plot([], [], color="#009E73", ls=":", label=f"+/- atan(0.02 mu g) = {bound:.2f} deg")
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_ylabel("side slip [deg]")
        ax.set_xlabel("time [s]")
        ax.legend(loc="best", fontsize=7)
    finish()
    fig.suptitle(_text(f"DLC: body side slip with the bounds of eq. 4.7 (mu = {_num(mu):.3g})"))
    return fig


def dlc_side_slip(cases: dict, mu, rows: dict | None = None) -> str:
    """Body side slip (and the desired side slip) [deg] per case, bounds +/- atan(0.02 mu g) (eq. 4.7)."""
    return _render(_draw_dlc_side_slip, "dlc-side-slip", cases, rows or {}, mu)


def _draw_dlc_phase(cases, rows):
    if not cases:
        return _empty("no DLC runs")
    fig, flat, finish = _case_axes(cases, height_per_row=3.0, sharex=False)
    for i, (ax, (case, ts)) in enumerate(zip(flat, cases.items())):
        _, b, bd = decimate(ts["time_s"], rad2deg(ts["side_slip_rad"].to_numpy(float)),
                            rad2deg(ts["side_slip_rate_rad_s"].to_numpy(float)))
        finite = np.isfinite(b) & np.isfinite(bd)
        bmax = max(8.0, float(np.max(np.abs(b[finite]))) * 1.1 if finite.any() else 8.0)
        bdmax = max(40.0, float(np.max(np.abs(bd[finite]))) * 1.1 if finite.any() else 40.0)
        grid = np.linspace(-bmax, bmax, 200)
        upper, lower = (np.rad2deg(v) for v in stable_region_boundary(np.deg2rad(grid)))
        ax.fill_between(grid, lower, upper, color="#009E73", alpha=0.10, lw=0, label="stable region (eq. 4.8)")
        ax.plot(grid, upper, color="#009E73", lw=1.0)
        ax.plot(grid, lower, color="#009E73", lw=1.0)
        gap = np.isnan(break_wraps(b))
        ax.plot(np.where(gap, np.nan, b), bd, color=_colour(_CASE_COLOURS, case, i), lw=1.0, label="trajectory")
        if finite.any():
            j = np.flatnonzero(finite)
            ax.plot([b[j[0]]], [bd[j[0]]], "o", ms=4, color="#333333")
            ax.plot([b[j[-1]]], [bd[j[-1]]], "s", ms=4, color="#333333", label="start (o) / end (s)")
        ax.set_xlim(-bmax, bmax)
        ax.set_ylim(-bdmax, bdmax)
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_xlabel("side slip [deg]")
        ax.set_ylabel("side-slip rate [deg/s]")
        ax.legend(loc="upper right", fontsize=7)
    finish()
    fig.suptitle("DLC: phase plane, stable region |beta_dot/24 + 4 beta/24| < 1 (deg, deg/s)")
    return fig


def dlc_phase_plane(cases: dict, rows: dict | None = None) -> str:
    """Side slip [deg] vs side-slip rate [deg/s] per case with the stable region of eq. 4.8."""
    return _render(_draw_dlc_phase, "dlc-phase-plane", cases, rows or {})


def _draw_dlc_trajectory(cases, rows):
    if not cases:
        return _empty("no DLC runs")
    fig, axes = _new_figure(8.0, 3.8)
    ax = axes[0, 0]
    for i, (case, ts) in enumerate(cases.items()):
        _, x, y = decimate(ts["time_s"], ts["x_m"], ts["y_m"])
        ax.plot(x, y, color=_colour(_CASE_COLOURS, case, i), label=_case_title(case, rows.get(case)))
        if len(x):
            ax.plot([x[-1]], [y[-1]], "s", ms=4, color=_colour(_CASE_COLOURS, case, i))
    ax.set_xlabel("x (global) [m]")
    ax.set_ylabel("y (global) [m]")
    ax.set_title("DLC: trajectory of the CG (end marked)")
    ax.legend(loc="best")
    return fig


def dlc_trajectory(cases: dict, rows: dict | None = None) -> str:
    """Trajectory of the CG, y vs x [m], all cases in one axes."""
    return _render(_draw_dlc_trajectory, "dlc-trajectory", cases, rows or {})


def _draw_dlc_brakes(cases, rows):
    if not cases:
        return _empty("no DLC runs")
    fig, flat, finish = _case_axes(cases, sharey=True)
    for ax, (case, ts) in zip(flat, cases.items()):
        present = [w for w in _WHEEL_STYLES if w[0] in ts]
        t, *ys = decimate(ts["time_s"], *(ts[w[0]].to_numpy(float) for w in present))
        for (col, label, colour, ls), y in zip(present, ys):
            ax.plot(t, y, color=colour, ls=ls, lw=1.1, label=label)
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_ylabel("brake torque [N m]")
        ax.set_xlabel("time [s]")
        ax.legend(loc="upper left", fontsize=7, ncols=2)
    finish()
    fig.suptitle("DLC: brake torques of the four wheels (DYC through the brake actuator)")
    return fig


def dlc_brake_torques(cases: dict, rows: dict | None = None) -> str:
    """Brake torques of the four wheels [N m] vs time, one panel per case."""
    return _render(_draw_dlc_brakes, "dlc-brakes", cases, rows or {})


def _draw_dlc_afs(cases, rows, max_angle_deg):
    if not cases:
        return _empty("no DLC runs")
    fig, flat, finish = _case_axes(cases)
    limit = _num(max_angle_deg)
    for i, (ax, (case, ts)) in enumerate(zip(flat, cases.items())):
        t, applied, command = decimate(ts["time_s"], rad2deg(ts["afs_correction_rad"].to_numpy(float)),
                                       rad2deg(ts["afs_command_rad"].to_numpy(float)))
        ax.plot(t, command, color="#333333", ls="--", lw=1.0, label="command")
        ax.plot(t, applied, color=_colour(_CASE_COLOURS, case, i), label="applied (after authority limits)")
        if math.isfinite(limit):
            for b in (limit, -limit):
                ax.axhline(b, color="#B00020", lw=0.8, ls=":")
            ax.plot([], [], color="#B00020", lw=0.8, ls=":", label=f"authority +/- {limit:g} deg")
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_ylabel("AFS correction [deg] (road wheel)")
        ax.set_xlabel("time [s]")
        ax.legend(loc="best", fontsize=7)
    finish()
    fig.suptitle("DLC: AFS road-wheel angle correction")
    return fig


def dlc_afs_correction(cases: dict, rows: dict | None = None, max_angle_deg=None) -> str:
    """AFS correction [deg]: applied (solid) and commanded (dashed), one panel per case.

    ``max_angle_deg``: the configured AFS angle authority, drawn as limit lines when given.
    """
    return _render(_draw_dlc_afs, "dlc-afs", cases, rows or {}, max_angle_deg)


# ----------------------------------------------------------------------------- studies

_THESIS_STYLE = dict(color="#555555", ls="--", marker="D", ms=4, mfc="white", lw=1.1)
_STUDY_CASE_COLOURS = {"reference": "#D55E00", "steady_state": "#0072B2", "fixed": "#0072B2",
                       "zero": "#009E73", "variable": "#009E73"}
_REFERENCE_STYLES = {"static": ("#E69F00", "--"), "live": ("#CC79A7", "-."), "literature": ("#009E73", ":"),
                     "mean": ("#56B4E9", (0, (6, 2, 1, 2)))}


def _legend_below(fig, axes, ncols=4, y=0.0):
    """One legend for all ``axes`` (labels deduplicated) centred at the bottom of ``fig``."""
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels and not lab.startswith("_"):
                handles.append(h)
                labels.append(lab)
    if handles:
        fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, y), ncols=min(ncols, len(labels)),
                   frameon=False)


def _draw_steering_ratio(rows, thesis_rows):
    ours, thesis = _rows(rows), _rows(thesis_rows)
    if ours.empty and thesis.empty:
        return _empty("no steering-ratio runs")
    fig, axes = _new_figure(8.0, 3.8, bottom=0.75, left=0.8)
    ax = axes[0, 0]
    tests, ticks = [], []
    for df in (thesis, ours):
        for r in df.to_dict("records"):
            t = r.get("test")
            if t not in tests:
                tests.append(t)
                ticks.append(_text(f"test {t}\n{r.get('setting', '')}\n{_num(r.get('speed_kph')):g} km/h"))
    pos = {t: i for i, t in enumerate(tests)}
    values = []
    for df, label, style, dx in ((thesis, "thesis (Table 3.3, CarSim)", dict(marker="D", color="#555555", mfc="white"), -0.08),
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
    return _render(_draw_steering_ratio, "study-steering-ratio", rows, thesis_rows)


def _draw_cornering_stiffness(plant, refs, rows):
    if plant is None or not len(plant):
        return _empty("no cornering-stiffness run")
    fig, axes = _new_figure(8.0, 5.6, 2, 1, sharex=True, hgap=0.2, height_ratios=[3, 2], bottom=1.15)
    ax, ax_err = axes[:, 0]
    rmse = {r.get("set"): _num(r.get("rmse_yaw_rate_deg_s")) for r in (rows or [])}
    cols = []
    if refs is not None and len(refs):
        cols = [k for k in _REFERENCE_STYLES if f"yaw_rate_ref_{k}_rad_s" in refs]
    t, r = decimate(plant["time_s"], rad2deg(plant["yaw_rate_rad_s"].to_numpy(float)))
    ax.plot(t, r, color="#222222", lw=2.2, alpha=0.85, label="plant yaw rate")
    if cols:
        n = min(len(refs), len(plant))
        t_ref = refs["time_s"].to_numpy(float)[:n]
        plant_on_ref = np.interp(t_ref, plant["time_s"].to_numpy(float),
                                 rad2deg(plant["yaw_rate_rad_s"].to_numpy(float)))
        for key in cols:
            colour, ls = _REFERENCE_STYLES[key]
            ref = rad2deg(refs[f"yaw_rate_ref_{key}_rad_s"].to_numpy(float))[:n]
            td, rd, ed = decimate(t_ref, ref, ref - plant_on_ref)
            e = rmse.get(key, float("nan"))
            label = f"reference, {key} set" + (f" (RMSE {e:.3g} deg/s)" if math.isfinite(e) else "")
            ax.plot(td, rd, color=colour, ls=ls, lw=1.3, label=label)
            ax_err.plot(td, ed, color=colour, ls=ls, lw=1.2)
    ax_err.axhline(0.0, color="#222222", lw=0.8)
    ax.set_ylabel("yaw rate [deg/s]")
    ax_err.set_ylabel("reference - plant [deg/s]")
    ax_err.set_xlabel("time [s]")
    ax.set_title("Bicycle reference (eq. 4.3) with four cornering-stiffness sets vs the plant (SIS, 120 km/h)")
    if len(t):
        ax_err.set_xlim(float(t[0]), float(t[-1]))
    _legend_below(fig, [ax], ncols=2)
    return fig


def study_cornering_stiffness(plant: pd.DataFrame, references: pd.DataFrame | None, rows=None) -> str:
    """Plant yaw rate and the bicycle reference of each cornering-stiffness set (Table 3.4) vs time.

    ``plant``: the study run's time series (SI); ``references``: the
    ``cornering_stiffness_references`` series (time_s, yaw_rate_ref_<set>_rad_s); ``rows``: the
    study's table (RMSE per set, shown in the legend). Lower panel: reference minus plant.
    """
    return _render(_draw_cornering_stiffness, "study-cornering-stiffness", plant, references, rows)


#: Table 4.2 columns drawn by the AFS-weight figure: (column, axis label).
AFS_WEIGHT_COLUMNS = (("rmse_yaw_rate_deg_s", "RMSE yaw rate [deg/s]"),
                      ("rmse_side_slip_deg", "RMSE side slip [deg]"),
                      ("rmse_side_slip_estimator_deg", "RMSE side-slip estimator [deg]"),
                      ("rmse_side_slip_rate_estimator_deg_s", "RMSE side-slip-rate estimator [deg/s]"))


def _weight_split(df):
    if df.empty or "weight_yaw" not in df:
        return df, df
    w = pd.to_numeric(df["weight_yaw"], errors="coerce")
    return df[w.notna()].assign(weight_yaw=w[w.notna()]).sort_values("weight_yaw"), df[w.isna()]


def _draw_afs_weights(rows, thesis_rows):
    ours, thesis = _rows(rows), _rows(thesis_rows)
    if ours.empty:
        return _empty("no AFS-weight runs")
    ctrl, ref = _weight_split(ours)
    t_ctrl, t_ref = _weight_split(thesis)
    fig, axes = _new_figure(8.0, 6.4, 2, 2, sharex=True, bottom=1.2, hgap=0.45, wgap=0.9, top=0.65)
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
            v = _num(ref[col].iloc[0])
            if math.isfinite(v):
                ax.axhline(v, color="#D55E00", lw=1.4,
                           label="ivdc-bench, no controller" + (f" ({ref_outcome})" if ref_outcome else ""))
                vals.append(v)
        if col in t_ref and len(t_ref):
            v = _num(t_ref[col].iloc[0])
            if math.isfinite(v):
                ax.axhline(v, color="#D55E00", lw=1.2, ls="--", alpha=0.8, label="thesis, no controller")
                vals.append(v)
        pos = [v for v in vals if math.isfinite(v) and v > 0]
        if pos and max(pos) / min(pos) > 10.0:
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
    _legend_below(fig, list(axes.ravel()), ncols=2)
    return fig


def study_afs_weights(rows, thesis_rows) -> str:
    """The four RMSEs of Table 4.2 vs the AFS weight w1: ours solid, the thesis's dashed, the
    uncontrolled reference rows as horizontal lines (log axis where values span > 10x)."""
    return _render(_draw_afs_weights, "study-afs-weights", rows, thesis_rows)


def _draw_study_cases(cases, rows, title):
    if not cases:
        return _empty("no runs of this study")
    n = len(cases)
    cols = min(n, 3)
    nrows_yaw = int(math.ceil(n / cols))
    width, top, bottom, left, right = 8.0, 0.75, 0.5, 0.85, 0.2
    traj_h, yaw_h, gap = 2.8, 2.3, 0.8
    height = top + traj_h + nrows_yaw * (yaw_h + gap) + bottom
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(1 + nrows_yaw, cols, height_ratios=[traj_h] + [yaw_h] * nrows_yaw,
                          **_margins(width, height, 1 + nrows_yaw, cols, left, right, top, bottom, gap, 0.8))
    ax_traj = fig.add_subplot(gs[0, :])
    yaw_axes = []
    for i in range(n):
        yaw_axes.append(fig.add_subplot(gs[1 + i // cols, i % cols],
                                        sharex=yaw_axes[0] if yaw_axes else None))
    for i, ((case, ts), ax) in enumerate(zip(cases.items(), yaw_axes)):
        colour = _colour(_STUDY_CASE_COLOURS, case, i)
        row = rows.get(case) or {}
        name = _text(f"{case}: {row.get('outcome', '')}" if row.get("outcome") else case)
        _, x, y = decimate(ts["time_s"], ts["x_m"], ts["y_m"])
        ax_traj.plot(x, y, color=colour, label=name)
        if len(x):
            ax_traj.plot([x[-1]], [y[-1]], "s", ms=4, color=colour)
        t, r, rd = decimate(ts["time_s"], rad2deg(ts["yaw_rate_rad_s"].to_numpy(float)),
                            rad2deg(ts["yaw_rate_des_rad_s"].to_numpy(float)))
        ax.plot(t, r, color=colour, label="yaw rate")
        ax.plot(t, rd, color="#333333", ls="--", lw=1.0, label="desired")
        e = _num(row.get("rmse_yaw_rate_deg_s"))
        ax.set_title(name + (f", RMSE {e:.3g} deg/s" if math.isfinite(e) else ""), fontsize=9)
        ax.set_xlabel("time [s]")
        if i % cols == 0:
            ax.set_ylabel("yaw rate [deg/s]")
        ax.legend(loc="best", fontsize=7)
    ax_traj.set_xlabel("x (global) [m]")
    ax_traj.set_ylabel("y (global) [m]")
    ax_traj.set_title("Trajectory of the CG (end marked)")
    ax_traj.legend(loc="best")
    fig.suptitle(_text(title))
    return fig


def study_cases(cases: dict, rows: dict | None, title: str, key: str) -> str:
    """A DLC study (section 5.2, Table 5.2): the CG trajectories of every case (y vs x, one
    axes) and per case the yaw rate vs the desired yaw rate over time.

    ``cases``: case -> time-series DataFrame (SI); ``rows``: case -> the study's table row.
    """
    return _render(_draw_study_cases, "study-" + str(key).replace("_", "-"), cases, rows or {}, title)


# ----------------------------------------------------------------------------- robustness

#: Robustness histograms: (column, limit, axis label, the limit's side that passes).
ROBUSTNESS_HISTOGRAMS = (
    ("max_ratio_1_pct", RATIO_1_LIMIT_PCT, f"max ratio at {_COS_1} [%]", "below"),
    ("max_ratio_175_pct", RATIO_175_LIMIT_PCT, f"max ratio at {_COS_175} [%]", "below"),
    ("min_displacement_m", DISPLACEMENT_LIMIT_M, f"min Y({_BOS_DISP}) [m]", "above"),
)
#: Sampled parameters of the robustness study and their axis labels.
ROBUSTNESS_PARAMETERS = (("mu", "road mu [-]"), ("payload_kg", "payload [kg]"),
                         ("cornering_stiffness_scale", "tire cornering-stiffness scale [-]"),
                         ("peak_friction_scale", "tire peak-friction scale [-]"),
                         ("cg_height_offset_m", "CG height offset [m]"))
_PASS_COLOUR, _FAIL_COLOUR = "#0072B2", "#B00020"


def _passed_mask(df):
    if "passed" not in df:
        return np.ones(len(df), bool)
    return df["passed"].map(lambda v: v is True or v == 1 or str(v).lower() == "true").to_numpy(bool)


def _draw_robustness_hist(sample_rows):
    df = _rows(sample_rows)
    if df.empty:
        return _empty("no robustness samples")
    fig, axes = _new_figure(8.0, 3.4, 1, 3, bottom=0.95, wgap=0.55, left=0.6, top=0.75)
    passed = _passed_mask(df)
    for ax, (col, limit, label, side) in zip(axes[0], ROBUSTNESS_HISTOGRAMS):
        v = pd.to_numeric(df[col], errors="coerce").to_numpy(float) if col in df else np.full(len(df), np.nan)
        finite = np.isfinite(v)
        if not finite.any():
            ax.text(0.5, 0.5, "no values", ha="center", va="center", transform=ax.transAxes)
            ax.set_xlabel(label)
            continue
        lo, hi = float(v[finite].min()), float(v[finite].max())
        span = max(hi - lo, 0.05 * max(abs(hi), 1e-6), 1e-6)
        edges = np.linspace(lo - 0.05 * span, hi + 0.05 * span, min(12, max(4, int(finite.sum()) // 2)) + 1)
        groups = [(v[finite & passed], _PASS_COLOUR, "sample passes")]
        if (finite & ~passed).any():
            groups.append((v[finite & ~passed], _FAIL_COLOUR, "sample fails"))
        ax.hist([g[0] for g in groups], bins=edges, stacked=True, color=[g[1] for g in groups],
                label=[g[2] for g in groups], rwidth=0.9)
        unit = "%" if "pct" in col else "m"
        if limit > hi + 2.0 * span or limit < lo - 2.0 * span:
            right = limit > hi
            ax.set_title(f"limit {limit:g} {unit}: off scale " + ("\u2192" if right else "\u2190"),
                         color="#B00020", fontsize=8.5)
        else:
            ax.axvline(limit, color="#B00020", lw=1.3, ls="--", label="limit")
            ax.set_title(f"limit {limit:g} {unit} (dashed)", color="#B00020", fontsize=8.5)
            ax.set_xlim(min(lo - 0.1 * span, limit - 0.1 * span), max(hi + 0.1 * span, limit + 0.1 * span))
        ax.set_xlabel(label)
        ax.yaxis.get_major_locator().set_params(integer=True)
    axes[0, 0].set_ylabel("samples")
    fig.suptitle("Robustness: the FMVSS 126 criteria over the samples (each sample's worst run)")
    _legend_below(fig, list(axes[0]), ncols=3)
    return fig


def robustness_histograms(sample_rows) -> str:
    """Histograms over the samples of the largest ratios at COS + 1.00 s / 1.75 s [%] and the
    smallest displacement [m], with the 35 % / 20 % / 1.83 m limits (noted when off scale)."""
    return _render(_draw_robustness_hist, "robustness-histograms", sample_rows)


def _draw_robustness_util(sample_rows, ranges, worst):
    df = _rows(sample_rows)
    if df.empty:
        return _empty("no robustness samples")
    params = [(k, lab) for k, lab in ROBUSTNESS_PARAMETERS if k in df]
    cols = 3
    nrows = max(1, int(math.ceil(len(params) / cols)))
    fig, axes = _new_figure(8.0, 0.65 + 1.0 + 2.3 * nrows + 0.6 * (nrows - 1), nrows, cols, sharey=True,
                            bottom=1.0, top=0.65, hgap=0.6, wgap=0.25, left=0.8)
    flat = list(axes.ravel())
    for ax in flat[len(params):]:
        ax.set_visible(False)
    passed = _passed_mask(df)
    util = pd.to_numeric(df["utilisation"], errors="coerce").to_numpy(float)
    worst = set(worst or [])
    ids = df["sample"].tolist() if "sample" in df else list(range(len(df)))
    top = max(1.1, float(np.nanmax(util)) * 1.1 if np.isfinite(util).any() else 1.1)
    for i, (ax, (key, label)) in enumerate(zip(flat, params)):
        x = pd.to_numeric(df[key], errors="coerce").to_numpy(float)
        ax.scatter(x[passed], util[passed], s=22, color=_PASS_COLOUR, label="sample passes", zorder=3)
        if (~passed).any():
            ax.scatter(x[~passed], util[~passed], s=30, marker="X", color=_FAIL_COLOUR, label="sample fails",
                       zorder=4)
        for xi, ui, sid in zip(x, util, ids):
            if sid in worst and math.isfinite(xi) and math.isfinite(ui):
                ax.annotate(str(sid), (xi, ui), xytext=(3, 3), textcoords="offset points", fontsize=7,
                            color="#333333")
        ax.axhline(1.0, color="#B00020", lw=1.2, ls="--", label="at a limit (utilisation 1)")
        rng = (ranges or {}).get(key)
        if rng and len(rng) == 2 and rng[1] > rng[0]:
            pad = 0.04 * (rng[1] - rng[0])
            ax.set_xlim(rng[0] - pad, rng[1] + pad)
        ax.set_xlabel(label)
        if i % cols == 0:
            ax.set_ylabel("utilisation [-]")
    flat[0].set_ylim(0.0, top)
    fig.suptitle("Robustness: utilisation vs each sampled parameter (worst samples numbered)")
    _legend_below(fig, flat[:len(params)], ncols=3)
    return fig


def robustness_utilisation(sample_rows, ranges=None, worst=None) -> str:
    """Utilisation (worst criterion / its limit; 1 = at a limit) of every sample vs each sampled
    parameter, small multiples; failing samples marked, the worst samples numbered."""
    return _render(_draw_robustness_util, "robustness-utilisation", sample_rows, ranges, worst)
