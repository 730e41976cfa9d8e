"""The sine-with-dwell figures: yaw-rate ratios and lateral displacement over the amplitude
sweep, and the time history of one run with the regulation's instants and limits."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..regulation.rules import (
    LATERAL_DISPLACEMENT_TIME_S,
    RESPONSIVENESS_MIN_AMPLITUDE_FACTOR,
    YAW_RATIO_1_DELAY_S,
    YAW_RATIO_175_DELAY_S,
)
from ..sim.signals import DESCRIPTIONS
from .labels import (
    BOS_DISP,
    BOS_DISP_MARK,
    COS_1,
    COS_1_MARK,
    COS_175,
    COS_175_MARK,
    DISPLACEMENT_LIMIT_M,
    LIMITS_PCT,
    RATIO_1_LIMIT_PCT,
    RATIO_175_LIMIT_PCT,
    axis_label,
    display_values,
)
from .plotting import decimate, empty_figure, frame, new_figure, num, pick_colour, render_svg, safe_text

#: Colours (Okabe-Ito, colour-blind safe) and styles of the vehicles and series.
_VEHICLE_COLOURS = {"controlled": "#0072B2", "uncontrolled": "#D55E00"}
_SERIES_STYLES = {"ccw": ("-", "o"), "cw": ("--", "s")}
_SPIN_STYLE = dict(marker="X", s=70, facecolors="none", edgecolors="#B00020", linewidths=1.4, zorder=5)


def _series_groups(df: pd.DataFrame):
    keys = [k for k in ("vehicle", "series") if k in df.columns]
    for i, (name, g) in enumerate(df.groupby(keys, sort=False)):
        vehicle, series = (name if isinstance(name, tuple) else (name, ""))
        yield i, str(vehicle), str(series), g.sort_values("amplitude_deg")


def _spin_mask(g: pd.DataFrame):
    return (g["outcome"].astype(str) == "spin-out").to_numpy() if "outcome" in g else np.zeros(len(g), bool)


def _draw_swd_ratios(swd_rows):
    df = frame(swd_rows)
    if df.empty:
        return empty_figure("no sine-with-dwell runs")
    fig, axes = new_figure(8.0, 4.4, 1, 2, sharex=True, bottom=0.95, wgap=0.8)
    panels = (("ratio_1_pct", RATIO_1_LIMIT_PCT, f"yaw rate at {COS_1} / peak [%]", COS_1),
              ("ratio_175_pct", RATIO_175_LIMIT_PCT, f"yaw rate at {COS_175} / peak [%]", COS_175))
    for ax, (col, limit, ylabel, title) in zip(axes[0], panels):
        vals = pd.to_numeric(df[col], errors="coerce")
        finite = vals[np.isfinite(vals)]
        ymax = max(limit * 1.3, float(finite.max()) * 1.08 if len(finite) else 0.0)
        ymin = min(-5.0, float(finite.min()) * 1.08 if len(finite) else 0.0)
        for i, vehicle, series, g in _series_groups(df):
            ls, mk = _SERIES_STYLES.get(series, ("-", "^"))
            amp = g["amplitude_deg"].to_numpy(float)
            y = pd.to_numeric(g[col], errors="coerce").to_numpy(float)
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
    df = frame(swd_rows)
    if df.empty:
        return empty_figure("no sine-with-dwell runs")
    fig, axes = new_figure(8.0, 4.0)
    ax = axes[0, 0]
    limit = DISPLACEMENT_LIMIT_M
    if "displacement_limit_m" in df:
        lims = pd.to_numeric(df["displacement_limit_m"], errors="coerce").dropna()
        if len(lims):
            limit = float(lims.iloc[0])
    amps = df["amplitude_deg"].to_numpy(float)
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
    for i, vehicle, series, g in _series_groups(df):
        ls, mk = _SERIES_STYLES.get(series, ("-", "^"))
        amp = g["amplitude_deg"].to_numpy(float)
        y = pd.to_numeric(g["displacement_m"], errors="coerce").to_numpy(float)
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

def _draw_swd_run(ts, row, a_deg):
    row = dict(row)
    t = ts["time_s"].to_numpy(float)
    fig, axes = new_figure(8.0, 6.2, 3, 1, sharex=True, hgap=0.15)
    ax_hw, ax_r, ax_ay = axes[:, 0]
    td, hw, r, rdes, ay = decimate(t, display_values(ts, "handwheel_rad"), display_values(ts, "yaw_rate_rad_s"),
                                   display_values(ts, "yaw_rate_des_rad_s") if "yaw_rate_des_rad_s" in ts
                                   else np.full(t.shape, np.nan),
                                   display_values(ts, "ay_mps2"))
    ax_hw.plot(td, hw, color="#333333", label="handwheel")
    ax_r.plot(td, r, color="#0072B2", label=DESCRIPTIONS["yaw_rate_rad_s"])
    if np.isfinite(rdes).any():
        ax_r.plot(td, rdes, color="#E69F00", ls="--", lw=1.1, label="desired yaw rate (eq. 4.3, bounded)")
    ax_ay.plot(td, ay, color="#009E73", label="lateral acceleration")
    bos, cos = num(row.get("bos_s")), num(row.get("cos_s"))
    marks = []
    if math.isfinite(bos):
        marks += [(bos, "BOS", "#777777", "-"),
                  (bos + LATERAL_DISPLACEMENT_TIME_S, BOS_DISP_MARK, "#009E73", "--")]
    if math.isfinite(cos):
        marks += [(cos, "COS", "#777777", "-"),
                  (cos + YAW_RATIO_1_DELAY_S, COS_1_MARK, "#B00020", "--"),
                  (cos + YAW_RATIO_175_DELAY_S, COS_175_MARK, "#B00020", ":")]
    for tm, label, colour, ls in marks:
        for ax in (ax_hw, ax_r, ax_ay):
            ax.axvline(tm, color=colour, lw=0.9, ls=ls, alpha=0.9)
        ax_hw.text(tm, 1.0, label, rotation=90, ha="right", va="top", fontsize=7, color=colour,
                   transform=ax_hw.get_xaxis_transform())
    peak, t_peak = num(row.get("peak_yaw_rate_deg_s")), num(row.get("t_peak_s"))
    if math.isfinite(peak) and math.isfinite(t_peak):
        ax_r.plot([t_peak], [peak], "v" if peak < 0 else "^", ms=8, color="#B00020", zorder=6,
                  label=f"peak {peak:.3g} deg/s at {t_peak:.3g} s")
        if math.isfinite(cos):
            for dt, key, frac in ((YAW_RATIO_1_DELAY_S, "yaw_rate_cos_1_deg_s", RATIO_1_LIMIT_PCT),
                                  (YAW_RATIO_175_DELAY_S, "yaw_rate_cos_175_deg_s", RATIO_175_LIMIT_PCT)):
                val = num(row.get(key))
                ax_r.hlines(peak * frac / 100.0, cos + dt - 0.18, cos + dt + 0.18, colors="#B00020", lw=2.0)
                if math.isfinite(val):
                    ax_r.plot([cos + dt], [val], "o", ms=5, color="#B00020", mfc="white", zorder=6)
            ax_r.plot([], [], "o", ms=5, color="#B00020", mfc="white",
                      label=f"yaw rate at {COS_1_MARK} / +{YAW_RATIO_175_DELAY_S:.2f}")
            ax_r.plot([], [], "-", lw=2.0, color="#B00020", label=f"limits {LIMITS_PCT} of the peak")
    disp = num(row.get("displacement_m"))
    if math.isfinite(bos) and math.isfinite(disp):
        ax_ay.text(bos + LATERAL_DISPLACEMENT_TIME_S, 0.97, f" Y({BOS_DISP_MARK}) = {disp:.3g} m", color="#009E73",
                   fontsize=8, transform=ax_ay.get_xaxis_transform(), ha="left", va="top")
    ax_hw.set_ylabel(axis_label("handwheel_rad", "handwheel"))
    ax_r.set_ylabel(axis_label("yaw_rate_rad_s"))
    ax_ay.set_ylabel(axis_label("ay_mps2", "lateral acc."))
    ax_ay.set_xlabel(axis_label("time_s"))
    ax_r.legend(loc="upper right", fontsize=7, ncols=2)
    amp = num(row.get("amplitude_deg"))
    a = num(a_deg)
    ratio = num(row.get("amplitude_over_a"))
    if not math.isfinite(ratio) and math.isfinite(a) and a > 0:
        ratio = amp / a
    verdict = "PASS" if row.get("passed") is True else ("FAIL" if row.get("passed") is False else "not judged")
    outcome = str(row.get("outcome", ""))
    title = f"{row.get('run_id', '')}: {row.get('vehicle', '')}, {row.get('series', '')}, amplitude {amp:.2f} deg"
    if math.isfinite(ratio):
        title += f" ({ratio:.3g}A)"
    title += f": {verdict}" + (f" ({outcome})" if outcome and outcome != "ok" else "")
    ax_hw.set_title(safe_text(title), color="#B00020" if verdict == "FAIL" else "#1B5E20")
    if len(td):
        ax_ay.set_xlim(float(td[0]), float(td[-1]))
    return fig


def swd_time_history(ts: pd.DataFrame, row: dict, a_deg=None) -> str:
    """One SwD run: handwheel [deg]; yaw rate and desired yaw rate [deg/s]; lateral acc. [g].

    Vertical markers at BOS, COS, COS + 1.00 s, COS + 1.75 s, BOS + 1.07 s (from the run's
    ``swd`` table row: bos_s, cos_s), the first yaw-rate peak after the reversal marked
    (t_peak_s, peak_yaw_rate_deg_s), and the 35 % / 20 % limits at the evaluation times.
    """
    return render_svg(_draw_swd_run, f"swd-run-{row.get('run_id', 'run')}", ts, row, a_deg)
