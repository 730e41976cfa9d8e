"""The ISO 7401 figures: the step responses beside the linear bicycle's, and the Bode diagram of
the transfer functions (gain and phase of yaw rate and lateral acceleration over frequency)."""

from __future__ import annotations

import numpy as np

from ..units import G, rad2deg
from .plotting import empty_figure, new_figure, num, records, render_svg, safe_text

#: The signals of a step run the figure draws (the plant's and its bicycle's).
STEP_SIGNALS = ("time_s", "yaw_rate_rad_s", "ay_mps2", "bicycle_yaw_rate_rad_s", "bicycle_ay_mps2")
#: Colours of the vehicles (and the bicycle's line).
COLOURS = {"controlled": "#0072B2", "uncontrolled": "#D55E00", "bicycle": "#222222"}
#: Time shown after the time origin [s].
STEP_WINDOW_S = (-0.2, 2.0)


def _draw_step(runs, rows):
    rows = [r for r in records(rows) if r.get("time_origin_s") is not None and r.get("run_id") in runs]
    if not rows:
        return empty_figure("no ISO 7401 step run to draw")
    fig, axes = new_figure(9.0, 3.6, 1, 2)
    bicycle_drawn = False
    for r in rows:
        df, t0 = runs[r["run_id"]], num(r["time_origin_s"])
        t = np.asarray(df["time_s"], float) - t0
        sel = (t >= STEP_WINDOW_S[0]) & (t <= STEP_WINDOW_S[1])
        style = "-" if r.get("direction") == "ccw" else ":"
        for ax, key, steady, scale in ((axes[0, 0], "yaw_rate_rad_s", r.get("steady_yaw_rate_deg_s"), rad2deg(1.0)),
                                       (axes[0, 1], "ay_mps2", r.get("steady_ay_g"), 1.0 / G)):
            y = np.asarray(df[key], float) * scale / num(steady)
            ax.plot(t[sel], y[sel], style, lw=1.2, color=COLOURS.get(r.get("vehicle"), None),
                    label=safe_text(f"{r.get('vehicle')}, {r.get('direction')}"))
            if not bicycle_drawn and f"bicycle_{key}" in df:
                b = np.asarray(df[f"bicycle_{key}"], float) * scale / num(r.get(f"bicycle_{steady_key(key)}"))
                ax.plot(t[sel], b[sel], "--", lw=1.4, color=COLOURS["bicycle"], label="linear bicycle")
        bicycle_drawn = True
    for ax, what in ((axes[0, 0], "yaw rate"), (axes[0, 1], "lateral acceleration")):
        ax.axhline(0.9, color="#777777", lw=0.7, ls="-.")
        ax.axvline(0.0, color="#777777", lw=0.7)
        ax.set_xlabel("time from 50 % of the handwheel step [s]")
        ax.set_ylabel(f"{what} / steady state [-]")
        ax.set_title(f"ISO 7401 step: {what}")
    axes[0, 0].legend(loc="lower right", fontsize=8)
    return fig


def steady_key(signal: str) -> str:
    """The step row's steady-state column of a signal (deg/s or g)."""
    return "steady_yaw_rate_deg_s" if signal == "yaw_rate_rad_s" else "steady_ay_g"


def step_responses(runs: dict, rows) -> str:
    """Yaw rate and lateral acceleration over their steady states vs the time from the time origin,
    every step run and the linear bicycle's for the same handwheel. ``runs``: run_id -> signals
    (:data:`STEP_SIGNALS`); ``rows``: the ``iso7401_step`` table."""
    return render_svg(_draw_step, "iso7401-step", runs, rows)


def _draw_bode(curves):
    rows = records(curves)
    if not rows:
        return empty_figure("no ISO 7401 transfer function to draw")
    fig, axes = new_figure(9.0, 6.0, 2, 2, hgap=0.75)
    panels = ((axes[0, 0], "yaw_rate_gain_per_s", "yaw-rate gain [1/s]"),
              (axes[1, 0], "yaw_rate_phase_deg", "yaw-rate phase [deg]"),
              (axes[0, 1], "ay_gain_g_per_100deg", "a_y gain [g/100 deg]"),
              (axes[1, 1], "ay_phase_deg", "a_y phase [deg]"))
    for run_id in dict.fromkeys(r["run_id"] for r in rows):
        mine = [r for r in rows if r["run_id"] == run_id]
        vehicle = mine[0].get("vehicle")
        f = np.array([num(r["frequency_hz"]) for r in mine])
        bicycle = vehicle == "bicycle"
        style = "--" if bicycle else ("-" if mine[0].get("direction") == "ccw" else ":")
        label = "linear bicycle" if bicycle else f"{vehicle}, {mine[0].get('direction')}"
        for ax, key, _ in panels:
            ax.plot(f, [num(r.get(key)) for r in mine], style, lw=1.4 if bicycle else 1.1,
                    color=COLOURS.get(vehicle), label=safe_text(label))
    for ax, _, ylabel in panels:
        ax.axvline(1.0, color="#777777", lw=0.7, ls="-.")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(ylabel)
    axes[0, 0].set_title("ISO 7401 frequency response: yaw rate")
    axes[0, 1].set_title("lateral acceleration")
    axes[0, 0].legend(loc="lower left", fontsize=8)
    return fig


def bode(curves) -> str:
    """The Bode diagram: gain and phase of yaw rate and lateral acceleration over the handwheel
    angle vs frequency, every run and the linear bicycle (``curves``: the
    ``iso7401_frequency_response`` table)."""
    return render_svg(_draw_bode, "iso7401-bode", curves)
