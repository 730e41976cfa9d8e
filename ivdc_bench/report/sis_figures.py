"""The SIS figure: handwheel angle vs lateral acceleration of every run, the regression and A."""

from __future__ import annotations

import math

import numpy as np

from ..regulation.rules import SIS_REGRESSION_WINDOW_G, SIS_SPEED_MPS, SIS_TARGET_G
from ..units import mps2kph
from .labels import axis_label, display_values
from .plotting import decimate, empty_figure, new_figure, num, records, render_svg, safe_text

#: The signals of a SIS run the figure draws.
SIS_SIGNALS = ("ay_mps2", "handwheel_rad")


def _draw_sis(runs, sis_rows, a_deg, thesis_a_deg):
    rows = records(sis_rows)
    if not rows:
        return empty_figure("no SIS runs")
    fig, axes = new_figure(8.0, 4.6)
    ax = axes[0, 0]
    first = rows[0]
    # A run whose regression failed (A not reached) has no fit window: the regulation's then.
    lo = num(first.get("window_low_g"), SIS_REGRESSION_WINDOW_G[0])
    hi = num(first.get("window_high_g"), SIS_REGRESSION_WINDOW_G[1])
    ax.axvspan(lo, hi, color="#0072B2", alpha=0.08, lw=0, label=f"fit window {lo:g}-{hi:g} g")
    ay_max = 0.0
    for r in rows:
        colour = None
        df = runs.get(r["run_id"])
        style = "-" if str(r.get("direction")) == "ccw" else "--"
        if df is not None and all(len(df.get(n, ())) for n in SIS_SIGNALS):
            ay = np.abs(display_values(df, "ay_mps2"))
            hw = np.abs(display_values(df, "handwheel_rad"))
            ay_d, hw_d = decimate(ay, hw)
            line, = ax.plot(ay_d, hw_d, style, lw=1.0, alpha=0.8, color=colour, label=safe_text(r["run_id"]))
            colour = line.get_color()
            ay_max = max(ay_max, float(np.nanmax(ay)) if ay.size else 0.0)
        slope, icpt = num(r.get("slope_deg_per_g")), num(r.get("intercept_deg"))
        if math.isfinite(slope) and math.isfinite(icpt):
            g = np.array([0.0, max(hi * 1.25, 0.45)])
            ax.plot(g, icpt + slope * g, ":", lw=1.0, color=colour or "#333333", alpha=0.9)
    g = np.array([lo, hi])
    slope, icpt = num(first.get("slope_deg_per_g")), num(first.get("intercept_deg"))
    if math.isfinite(slope) and math.isfinite(icpt):
        ax.plot(g, icpt + slope * g, "-", lw=3.0, color="#222222", alpha=0.55,
                label=f"fit: {slope:.4g} deg/g x |a_y| + {icpt:.3g} deg")
    a = num(a_deg)
    if math.isfinite(a):
        ax.axvline(SIS_TARGET_G, color="#555555", lw=0.8, ls="-.")
        ax.plot([SIS_TARGET_G], [a], "o", ms=8, color="#B00020", zorder=6,
                label=f"A = {a:.1f} deg at {SIS_TARGET_G:g} g")
        ax.annotate(f"A = {a:.1f} deg", (SIS_TARGET_G, a), xytext=(12, -18), textcoords="offset points",
                    color="#B00020", fontsize=9, fontweight="bold")
    t = num(thesis_a_deg)
    if math.isfinite(t):
        ax.plot([SIS_TARGET_G], [t], "D", ms=6, mfc="none", mec="#444444", zorder=6, label=f"thesis A = {t:.2f} deg")
    ax.set_xlim(0.0, max(0.55, min(ay_max * 1.02, 1.2)) if ay_max else 0.55)
    top = [a * 2.2 if math.isfinite(a) else 0.0, t * 1.6 if math.isfinite(t) else 0.0]
    ax.set_ylim(0.0, max(top) if max(top) > 0 else None)
    ax.set_xlabel(axis_label("ay_mps2", "lateral acceleration |a_y|"))
    ax.set_ylabel(axis_label("handwheel_rad", "handwheel angle |delta_H|"))
    ax.set_title("Slowly increasing steer: handwheel angle vs lateral acceleration "
                 f"({float(mps2kph(SIS_SPEED_MPS)):g} km/h)")
    ax.legend(loc="upper left", ncols=2)
    return fig


def sis_regression(runs: dict, sis_rows, a_deg, thesis_a_deg=None) -> str:
    """Handwheel angle [deg] vs lateral acceleration [g] of every SIS run, in the steer's frame.

    ``runs``: run_id -> its signals (SI; a mapping of arrays or a DataFrame, at least
    :data:`SIS_SIGNALS`); ``sis_rows``: the ``sis`` table (list of
    dicts or DataFrame: run_id, direction, slope_deg_per_g, intercept_deg, window_low_g,
    window_high_g); ``a_deg``: the final A, marked at 0.3 g; ``thesis_a_deg`` beside it.
    """
    return render_svg(_draw_sis, "sis-regression", runs, sis_rows, a_deg, thesis_a_deg)
