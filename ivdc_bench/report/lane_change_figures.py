"""Figures of the closed-loop lane changes: the track from above with its cones, the runs'
trajectories and the car's outline at intervals; handwheel, yaw rate and side slip over distance."""

from __future__ import annotations

import numpy as np

from .labels import axis_label, display_values
from .plotting import decimate, empty_figure, new_figure, pick_colour, render_svg, safe_text

#: Colours of the controller cases (the DLC's, Okabe-Ito).
CASE_COLOURS = {"none": "#D55E00", "afs": "#0072B2", "dyc": "#009E73", "afs_dyc": "#CC79A7"}
#: The car's outline is drawn every this many metres along the track.
OUTLINE_EVERY_M = 6.0


def _outline_polygon(outline, x, y, psi):
    """The outline's corners (front left, rear left, rear right, front right, closed) in ground axes."""
    pts = np.asarray(outline, float)
    n = len(pts) // 2
    corners = np.array([pts[0], pts[n - 1], pts[-1], pts[n], pts[0]])
    c, s = np.cos(psi), np.sin(psi)
    return x + corners[:, 0] * c - corners[:, 1] * s, y + corners[:, 0] * s + corners[:, 1] * c


def _draw_track(lc, runs):
    track = lc["track"]
    mus = sorted({mu for (_, mu, _) in runs}, reverse=True) or lc.get("mu") or [None]
    fig, axes = new_figure(9.0, 0.9 + 2.4 * len(mus), len(mus), 1, sharex=True, top=0.55, bottom=0.75, hgap=0.55)
    path = np.asarray(lc["path"], float)
    cones = np.asarray(track["cones"], float)
    for ax, mu in zip(axes[:, 0], mus):
        for lane in track["lanes"]:
            for edge in ("right_m", "left_m"):
                ax.plot([lane["x_start_m"], lane["x_end_m"]], [lane[edge]] * 2, color="#E69F00", lw=1.0)
        if cones.size:
            ax.plot(cones[:, 0], cones[:, 1], ls="none", marker="^", ms=5, color="#E69F00", label="cones")
        ax.plot(path[0], path[1], color="#777777", ls=":", lw=1.0, label="driver's line")
        k = 0
        for (case, run_mu, kind), (ts, _row) in runs.items():
            if run_mu != mu:
                continue
            colour = pick_colour(CASE_COLOURS, case, k)
            k += 1
            x, y, psi = (ts[c].to_numpy(float) for c in ("x_m", "y_m", "heading_rad"))
            style = "-" if kind == "best" else "--"
            xs, ys = decimate(x, y)
            verdict = "passed" if _row["passed"] else "failed"
            ax.plot(xs, ys, color=colour, ls=style, lw=1.2,
                    label=safe_text(f"{case}, {_row['speed_kph']:g} km/h ({verdict})"))
            if kind == "best":
                for xm in np.arange(0.0, track["length_m"] + 1e-9, OUTLINE_EVERY_M):
                    j = int(np.searchsorted(x, xm))
                    if j < len(x):
                        px, py = _outline_polygon(lc["outline"], x[j], y[j], psi[j])
                        ax.plot(px, py, color=colour, lw=0.6, alpha=0.6)
        ax.set_xlim(-10.0, track["length_m"] + 15.0)
        ax.set_ylabel("y [m] (stretched)")
        ax.set_title(safe_text(f"{track['name']}, mu = {mu:g}" if mu is not None else track["name"]))
        ax.legend(loc="upper left", fontsize=6.5, ncols=2)
    axes[-1, 0].set_xlabel("x along the track from the entry gate [m]")
    return fig


def lane_change_track(lc: dict, runs: dict) -> str:
    """The track from above per road: lane edges and cones, the driver's line, each case's
    highest passed run (solid, with the car's outline every :data:`OUTLINE_EVERY_M`) and its
    first failure (dashed). ``runs``: (case, mu, "best" | "failure") -> (time series, row)."""
    return render_svg(_draw_track, "lane-change-track", lc, runs)


def _draw_over_distance(lc, runs):
    if not runs:
        return empty_figure("no lane-change runs kept")
    mus = sorted({mu for (_, mu, _) in runs}, reverse=True)
    names = ("handwheel_rad", "yaw_rate_rad_s", "side_slip_rad")
    fig, axes = new_figure(9.0, 0.9 + 2.0 * len(names), len(names), len(mus), sharex=True, top=0.55, bottom=0.75,
                           hgap=0.45, wgap=0.75)
    length = lc["track"]["length_m"]
    for c, mu in enumerate(mus):
        k = 0
        for (case, run_mu, kind), (ts, row) in runs.items():
            if run_mu != mu or kind != "best":
                continue
            colour = pick_colour(CASE_COLOURS, case, k)
            k += 1
            for r, name in enumerate(names):
                x, v = decimate(ts["x_m"].to_numpy(float), display_values(ts, name))
                axes[r, c].plot(x, v, color=colour, lw=1.1, label=safe_text(f"{case}, {row['speed_kph']:g} km/h"))
        for r, name in enumerate(names):
            ax = axes[r, c]
            for lane in lc["track"]["lanes"]:
                ax.axvspan(lane["x_start_m"], lane["x_end_m"], color="#E69F00", alpha=0.08, lw=0)
            ax.set_xlim(-10.0, length + 15.0)
            if c == 0:
                ax.set_ylabel(axis_label(name), fontsize=8)
        axes[0, c].set_title(f"highest passed runs, mu = {mu:g}")
        axes[0, c].legend(loc="upper right", fontsize=6.5)
        axes[-1, c].set_xlabel("x from the entry gate [m]")
    return fig


def lane_change_over_distance(lc: dict, runs: dict) -> str:
    """Handwheel angle, yaw rate and side slip over distance of each case's highest passed run,
    one column per road; the lanes shaded."""
    return render_svg(_draw_over_distance, "lane-change-distance", lc, runs)
