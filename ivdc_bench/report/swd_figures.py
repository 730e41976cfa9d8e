"""The sine-with-dwell figures: yaw-rate ratios and lateral displacement over the amplitude
sweep (a run's time history is drawn in the browser: :mod:`~ivdc_bench.report.run_views`)."""

from __future__ import annotations

import math

import numpy as np

from ..regulation.rules import (
    RESPONSIVENESS_MIN_AMPLITUDE_FACTOR,
)
from .labels import (
    BOS_DISP,
    COS_1,
    COS_175,
    DISPLACEMENT_LIMIT_M,
    RATIO_1_LIMIT_PCT,
    RATIO_175_LIMIT_PCT,
    axis_label,
)
from .plotting import column, empty_figure, new_figure, num, pick_colour, records, render_svg, safe_text

#: Colours (Okabe-Ito, colour-blind safe) and styles of the vehicles and series.
_VEHICLE_COLOURS = {"controlled": "#0072B2", "uncontrolled": "#D55E00"}
_SERIES_STYLES = {"ccw": ("-", "o"), "cw": ("--", "s")}
_SPIN_STYLE = dict(marker="X", s=70, facecolors="none", edgecolors="#B00020", linewidths=1.4, zorder=5)


def _series_groups(rows):
    """``(index, vehicle, series, its rows by amplitude)`` of each vehicle and series, in the
    order they first appear."""
    groups: dict = {}
    for r in rows:
        groups.setdefault((str(r.get("vehicle", "")), str(r.get("series", ""))), []).append(r)
    for i, ((vehicle, series), g) in enumerate(groups.items()):
        yield i, vehicle, series, sorted(g, key=lambda r: num(r.get("amplitude_deg"), math.inf))


def _spin_mask(rows):
    return np.array([str(r.get("outcome")) == "spin-out" for r in rows], dtype=bool)


def _draw_swd_ratios(swd_rows):
    rows = records(swd_rows)
    if not rows:
        return empty_figure("no sine-with-dwell runs")
    fig, axes = new_figure(8.0, 4.4, 1, 2, sharex=True, bottom=0.95, wgap=0.8)
    panels = (("ratio_1_pct", RATIO_1_LIMIT_PCT, f"yaw rate at {COS_1} / peak [%]", COS_1),
              ("ratio_175_pct", RATIO_175_LIMIT_PCT, f"yaw rate at {COS_175} / peak [%]", COS_175))
    for ax, (col, limit, ylabel, title) in zip(axes[0], panels):
        vals = column(rows, col)
        finite = vals[np.isfinite(vals)]
        ymax = max(limit * 1.3, float(finite.max()) * 1.08 if len(finite) else 0.0)
        ymin = min(-5.0, float(finite.min()) * 1.08 if len(finite) else 0.0)
        for i, vehicle, series, g in _series_groups(rows):
            ls, mk = _SERIES_STYLES.get(series, ("-", "^"))
            amp = column(g, "amplitude_deg")
            y = column(g, col)
            ax.plot(amp, y, ls=ls, marker=mk, ms=3.5, color=pick_colour(_VEHICLE_COLOURS, vehicle, i),
                    label=safe_text(f"{vehicle}, {series}"))
            spin = _spin_mask(g)
            if spin.any():
                ys = np.where(np.isfinite(y[spin]), y[spin], ymax * 0.97)
                ax.scatter(amp[spin], ys, label="spin-out", **_SPIN_STYLE)
        ax.axhline(limit, color="#B00020", lw=1.2, ls="--")
        ax.text(0.01, limit, f" limit {limit:g} %", color="#B00020", va="bottom", ha="left",
                transform=ax.get_yaxis_transform(), fontsize=8)
        ax.set_ylim(ymin, ymax)
        ax.set_xlabel(axis_label("handwheel_rad", "handwheel amplitude"))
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
    return render_svg(_draw_swd_ratios, "swd-ratios", swd_rows)


def _draw_swd_displacement(swd_rows, a_deg):
    rows = records(swd_rows)
    if not rows:
        return empty_figure("no sine-with-dwell runs")
    fig, axes = new_figure(8.0, 4.0)
    ax = axes[0, 0]
    limit = DISPLACEMENT_LIMIT_M
    lims = column(rows, "displacement_limit_m")
    if np.isfinite(lims).any():
        limit = float(lims[np.isfinite(lims)][0])
    amps = column(rows, "amplitude_deg")
    xmax = float(np.nanmax(amps)) * 1.04 if len(amps) else 1.0
    a = num(a_deg)
    if math.isfinite(a):
        start = RESPONSIVENESS_MIN_AMPLITUDE_FACTOR * a
        if start < xmax:
            ax.axvspan(start, xmax, color="#009E73", alpha=0.08, lw=0,
                       label=f"responsiveness applies (amplitude >= {RESPONSIVENESS_MIN_AMPLITUDE_FACTOR:g}A = "
                             f"{start:.1f} deg)")
        ax.axvline(start, color="#009E73", lw=0.8, ls=":")
    spin_labelled = False
    for i, vehicle, series, g in _series_groups(rows):
        ls, mk = _SERIES_STYLES.get(series, ("-", "^"))
        amp = column(g, "amplitude_deg")
        y = column(g, "displacement_m")
        ax.plot(amp, y, ls=ls, marker=mk, ms=3.5, color=pick_colour(_VEHICLE_COLOURS, vehicle, i),
                label=safe_text(f"{vehicle}, {series}"))
        spin = _spin_mask(g) & np.isfinite(y)
        if spin.any():
            ax.scatter(amp[spin], y[spin], label=None if spin_labelled else "spin-out", **_SPIN_STYLE)
            spin_labelled = True
    ax.axhline(limit, color="#B00020", lw=1.2, ls="--", label=f"limit {limit:g} m")
    ax.set_xlim(0.0, xmax)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel(axis_label("handwheel_rad", "handwheel amplitude"))
    ax.set_ylabel(f"lateral displacement at {BOS_DISP} [m]")
    ax.set_title(f"Responsiveness: lateral displacement of the CG at {BOS_DISP}")
    ax.legend(loc="lower right", ncols=2)
    return fig


def swd_displacement(swd_rows, a_deg) -> str:
    """Lateral displacement at BOS + 1.07 s [m] vs amplitude [deg], limit line, 5A region shaded."""
    return render_svg(_draw_swd_displacement, "swd-displacement", swd_rows, a_deg)


# ----------------------------------------------------------------------------- SwD run
