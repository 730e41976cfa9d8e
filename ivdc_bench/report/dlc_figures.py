"""The six DLC figures, one panel per case: yaw rate, side slip, phase plane, trajectory, brake
torques and AFS correction."""

from __future__ import annotations

import math

import numpy as np

from .._jit import plain
from ..controller.references import side_slip_bound, stable_region_boundary
from ..sim.signals import DESCRIPTIONS
from .labels import axis_label, case_title, display_values
from .plotting import (
    break_wraps,
    case_axes,
    decimate,
    empty_figure,
    new_figure,
    num,
    pick_colour,
    render_svg,
    safe_text,
)

#: Colours of the DLC cases (Okabe-Ito, colour-blind safe) and the styles of the four wheels.
_CASE_COLOURS = {"none": "#D55E00", "afs": "#0072B2", "dyc": "#009E73", "afs_dyc": "#CC79A7"}
_WHEEL_STYLES = (("brake_lf_nm", "left front", "#0072B2", "-"), ("brake_rf_nm", "right front", "#56B4E9", "--"),
                 ("brake_lr_nm", "left rear", "#D55E00", "-"), ("brake_rr_nm", "right rear", "#E69F00", "--"))


def _case_title(case, row):
    row = row or {}
    outcome = row.get("outcome")
    return safe_text(f"{case_title(case)} ({case})" + (f": {outcome}" if outcome else ""))


def _draw_dlc_yaw(cases, rows):
    if not cases:
        return empty_figure("no DLC runs")
    fig, flat, finish = case_axes(cases)
    for i, (ax, (case, ts)) in enumerate(zip(flat, cases.items())):
        t, r, rd = decimate(ts["time_s"], display_values(ts, "yaw_rate_rad_s"),
                            display_values(ts, "yaw_rate_des_rad_s"))
        ax.plot(t, r, color=pick_colour(_CASE_COLOURS, case, i), label=DESCRIPTIONS["yaw_rate_rad_s"])
        ax.plot(t, rd, color="#333333", ls="--", lw=1.0, label="desired yaw rate")
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_ylabel(axis_label("yaw_rate_rad_s"))
        ax.set_xlabel(axis_label("time_s"))
        ax.legend(loc="upper right", fontsize=7)
    finish()
    fig.suptitle("DLC: yaw rate vs desired yaw rate")
    return fig


def dlc_yaw_rate(cases: dict, rows: dict | None = None) -> str:
    """Yaw rate and desired yaw rate [deg/s] vs time, one panel per DLC case.

    ``cases``: case -> time-series DataFrame (SI); ``rows``: case -> its ``dlc`` table row.
    """
    return render_svg(_draw_dlc_yaw, "dlc-yaw-rate", cases, rows or {})


def _draw_dlc_side_slip(cases, rows, mu):
    if not cases:
        return empty_figure("no DLC runs")
    fig, flat, finish = case_axes(cases)
    bound = float(np.rad2deg(plain(side_slip_bound)(mu))) if mu is not None and math.isfinite(num(mu)) else None
    for i, (ax, (case, ts)) in enumerate(zip(flat, cases.items())):
        cols = [display_values(ts, "side_slip_rad")]
        has_des = "side_slip_des_rad" in ts
        if has_des:
            cols.append(display_values(ts, "side_slip_des_rad"))
        t, *ys = decimate(ts["time_s"], *cols)
        ax.plot(t, break_wraps(ys[0]), color=pick_colour(_CASE_COLOURS, case, i), label="side slip")
        if has_des:
            ax.plot(t, ys[1], color="#333333", ls="--", lw=1.0, label="desired side slip")
        if bound is not None:
            ax.axhspan(-bound, bound, color="#009E73", alpha=0.08, lw=0)
            for b in (bound, -bound):
                ax.axhline(b, color="#009E73", lw=1.0, ls=":")
            ax.plot([], [], color="#009E73", ls=":", label=f"+/- atan(0.02 mu g) = {bound:.2f} deg")
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_ylabel(axis_label("side_slip_rad", "side slip"))
        ax.set_xlabel(axis_label("time_s"))
        ax.legend(loc="upper right", fontsize=7)
    finish()
    fig.suptitle(safe_text(f"DLC: body side slip with the bounds of eq. 4.7 (mu = {num(mu):.3g})"))
    return fig


def dlc_side_slip(cases: dict, mu, rows: dict | None = None) -> str:
    """Body side slip (and the desired side slip) [deg] per case, bounds +/- atan(0.02 mu g) (eq. 4.7)."""
    return render_svg(_draw_dlc_side_slip, "dlc-side-slip", cases, rows or {}, mu)


def _draw_dlc_phase(cases, rows):
    if not cases:
        return empty_figure("no DLC runs")
    fig, flat, finish = case_axes(cases, height_per_row=3.0, sharex=False)
    for i, (ax, (case, ts)) in enumerate(zip(flat, cases.items())):
        _, b, bd = decimate(ts["time_s"], display_values(ts, "side_slip_rad"),
                            display_values(ts, "side_slip_rate_rad_s"))
        finite = np.isfinite(b) & np.isfinite(bd)
        bmax = max(8.0, float(np.max(np.abs(b[finite]))) * 1.1 if finite.any() else 8.0)
        bdmax = max(40.0, float(np.max(np.abs(bd[finite]))) * 1.1 if finite.any() else 40.0)
        grid = np.linspace(-bmax, bmax, 200)
        upper, lower = (np.rad2deg(v) for v in plain(stable_region_boundary)(np.deg2rad(grid)))
        ax.fill_between(grid, lower, upper, color="#009E73", alpha=0.10, lw=0, label="stable region (eq. 4.8)")
        ax.plot(grid, upper, color="#009E73", lw=1.0)
        ax.plot(grid, lower, color="#009E73", lw=1.0)
        gap = np.isnan(break_wraps(b))
        ax.plot(np.where(gap, np.nan, b), bd, color=pick_colour(_CASE_COLOURS, case, i), lw=1.0, label="trajectory")
        if finite.any():
            j = np.flatnonzero(finite)
            ax.plot([b[j[0]]], [bd[j[0]]], "o", ms=4, color="#333333")
            ax.plot([b[j[-1]]], [bd[j[-1]]], "s", ms=4, color="#333333", label="start (o) / end (s)")
        ax.set_xlim(-bmax, bmax)
        ax.set_ylim(-bdmax, bdmax)
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_xlabel(axis_label("side_slip_rad", "side slip"))
        ax.set_ylabel(axis_label("side_slip_rate_rad_s", "side-slip rate"))
        ax.legend(loc="upper right", fontsize=7)
    finish()
    fig.suptitle("DLC: phase plane, stable region |beta_dot/24 + 4 beta/24| < 1 (deg, deg/s)")
    return fig


def dlc_phase_plane(cases: dict, rows: dict | None = None) -> str:
    """Side slip [deg] vs side-slip rate [deg/s] per case with the stable region of eq. 4.8."""
    return render_svg(_draw_dlc_phase, "dlc-phase-plane", cases, rows or {})


def _draw_dlc_trajectory(cases, rows):
    if not cases:
        return empty_figure("no DLC runs")
    fig, axes = new_figure(8.0, 3.8)
    ax = axes[0, 0]
    for i, (case, ts) in enumerate(cases.items()):
        _, x, y = decimate(ts["time_s"], ts["x_m"], ts["y_m"])
        ax.plot(x, y, color=pick_colour(_CASE_COLOURS, case, i), label=_case_title(case, rows.get(case)))
        if len(x):
            ax.plot([x[-1]], [y[-1]], "s", ms=4, color=pick_colour(_CASE_COLOURS, case, i))
    ax.set_xlabel(axis_label("x_m", "x (global)"))
    ax.set_ylabel(axis_label("y_m", "y (global)"))
    ax.set_title("DLC: trajectory of the CG (end marked)")
    ax.legend(loc="upper right")
    return fig


def dlc_trajectory(cases: dict, rows: dict | None = None) -> str:
    """Trajectory of the CG, y vs x [m], all cases in one axes."""
    return render_svg(_draw_dlc_trajectory, "dlc-trajectory", cases, rows or {})


def _draw_dlc_brakes(cases, rows):
    if not cases:
        return empty_figure("no DLC runs")
    fig, flat, finish = case_axes(cases, sharey=True)
    for ax, (case, ts) in zip(flat, cases.items()):
        present = [w for w in _WHEEL_STYLES if w[0] in ts]
        t, *ys = decimate(ts["time_s"], *(ts[w[0]].to_numpy(float) for w in present))
        for (_, label, colour, ls), y in zip(present, ys):
            ax.plot(t, y, color=colour, ls=ls, lw=1.1, label=label)
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_ylabel(axis_label("brake_lf_nm", "brake torque"))
        ax.set_xlabel(axis_label("time_s"))
        ax.legend(loc="upper left", fontsize=7, ncols=2)
    finish()
    fig.suptitle("DLC: brake torques of the four wheels (DYC through the brake actuator)")
    return fig


def dlc_brake_torques(cases: dict, rows: dict | None = None) -> str:
    """Brake torques of the four wheels [N m] vs time, one panel per case."""
    return render_svg(_draw_dlc_brakes, "dlc-brakes", cases, rows or {})


def _draw_dlc_afs(cases, rows, max_angle_deg):
    if not cases:
        return empty_figure("no DLC runs")
    fig, flat, finish = case_axes(cases)
    limit = num(max_angle_deg)
    for i, (ax, (case, ts)) in enumerate(zip(flat, cases.items())):
        t, applied, command = decimate(ts["time_s"], display_values(ts, "afs_correction_rad"),
                                       display_values(ts, "afs_command_rad"))
        ax.plot(t, command, color="#333333", ls="--", lw=1.0, label="command")
        ax.plot(t, applied, color=pick_colour(_CASE_COLOURS, case, i), label="applied (after authority limits)")
        if math.isfinite(limit):
            for b in (limit, -limit):
                ax.axhline(b, color="#B00020", lw=0.8, ls=":")
            ax.plot([], [], color="#B00020", lw=0.8, ls=":", label=f"authority +/- {limit:g} deg")
        ax.set_title(_case_title(case, rows.get(case)))
        ax.set_ylabel(axis_label("afs_correction_rad", "AFS correction") + " (road wheel)")
        ax.set_xlabel(axis_label("time_s"))
        ax.legend(loc="upper right", fontsize=7)
    finish()
    fig.suptitle("DLC: AFS road-wheel angle correction")
    return fig


def dlc_afs_correction(cases: dict, rows: dict | None = None, max_angle_deg=None) -> str:
    """AFS correction [deg]: applied (solid) and commanded (dashed), one panel per case.

    ``max_angle_deg``: the configured AFS angle authority, drawn as limit lines when given.
    """
    return render_svg(_draw_dlc_afs, "dlc-afs", cases, rows or {}, max_angle_deg)
