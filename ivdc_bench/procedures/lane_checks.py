"""The checks of a closed-loop lane-change run: cone strikes, peak side slip and yaw rate, path
error, spin; a run passes when it strikes no cone and does not spin.

Cone strike: some point of the vehicle's outline (a rectangle seen from above, its corners and
points along its sides) lies outside a lane's edges while it is within the lane's length. The
lane's edges are the tangents to the cones' bases (ISO 3888-1/-2, 4.2), so a point on the edge
touches a cone. Between two recorded samples a point's position is taken as linear: its
crossings of a lane's entry and exit lines are interpolated, so a corner that clips a gate's
first cone between samples is not missed.
"""

from __future__ import annotations

import numpy as np

from ..units import DEG, KPH

#: Points along each long side of the outline, corners included (the side between corners
#: bulges nowhere, but a yawing car's side can touch a cone between its corners).
POINTS_PER_SIDE = 9


def outline(length_m: float, width_m: float, front_overhang_m: float, lf_m: float,
            points_per_side: int = POINTS_PER_SIDE) -> np.ndarray:
    """(P, 2) points of the body's outline in body axes from the CG, x forward, y left [m]:
    both long sides from the front corner to the rear corner."""
    front = lf_m + front_overhang_m
    xs = np.linspace(front, front - length_m, points_per_side)
    half = 0.5 * width_m
    return np.concatenate([np.stack([xs, np.full_like(xs, half)], 1), np.stack([xs, np.full_like(xs, -half)], 1)])


def outline_in_ground(x_m, y_m, heading_rad, points) -> tuple:
    """Ground positions of the outline's points: X, Y each (P, N) [m] for N samples of the CG's
    position and heading."""
    c, s = np.cos(heading_rad), np.sin(heading_rad)
    px, py = points[:, :1], points[:, 1:]
    return x_m[None, :] + px * c[None, :] - py * s[None, :], y_m[None, :] + px * s[None, :] + py * c[None, :]


def _crossings(X, Y, x_line):
    """y [m] where the points' tracks cross the line x = ``x_line`` (linear between samples)."""
    a, b = X[:, :-1] - x_line, X[:, 1:] - x_line
    k = (a * b <= 0.0) & (a != b)
    f = np.where(k, a / np.where(k, a - b, 1.0), 0.0)
    return (Y[:, :-1] + f * (Y[:, 1:] - Y[:, :-1]))[k]


def lane_excursion(X, Y, lane) -> float:
    """How far [m] the outline gets outside ``lane``'s edges while within its length (> 0: a
    cone strike; <= 0: the closest approach to an edge, negated); nan if the car never reaches
    the lane."""
    inside = (X >= lane.x_start_m) & (X <= lane.x_end_m)
    ys = np.concatenate([Y[inside], _crossings(X, Y, lane.x_start_m), _crossings(X, Y, lane.x_end_m)])
    if ys.size == 0:
        return float("nan")
    return float(max(np.max(ys) - lane.left_m, lane.right_m - np.min(ys)))


def cone_strikes(x_m, y_m, heading_rad, points, lanes) -> list:
    """One dict per lane: its name, ``excursion_m`` (:func:`lane_excursion`) and ``struck``."""
    X, Y = outline_in_ground(np.asarray(x_m, float), np.asarray(y_m, float), np.asarray(heading_rad, float), points)
    out = []
    for lane in lanes:
        e = lane_excursion(X, Y, lane)
        out.append({"lane": lane.name, "excursion_m": e, "struck": bool(np.isfinite(e) and e > 0.0)})
    return out


def path_error(x_m, y_m, path) -> np.ndarray:
    """Lateral error [m] of the CG from the path, ``y - y_path(x)`` (the tracks' paths are
    functions of x; positive: left of the path)."""
    return np.asarray(y_m, float) - np.interp(np.asarray(x_m, float), path[0], path[1])


def lane_change_checks(run: dict, track, points, path, until_x_m: float, outcome: str) -> dict:
    """The checks of one run (recorded signals, SI) over the samples from the entry gate to
    ``until_x_m`` (cone strikes over the whole record): cone strikes, each lane's excursion
    (``excursion_lane<k>_m``, the k-th coned lane's :func:`lane_excursion`), peaks, path error,
    spin, ``passed``. Table units (deg, deg/s, km/h, m)."""
    x, y, psi = (np.asarray(run[k], float) for k in ("x_m", "y_m", "heading_rad"))
    strikes = cone_strikes(x, y, psi, points, track.lanes)
    on = (x >= 0.0) & (x <= until_x_m)
    err = path_error(x[on], y[on], path)
    struck = [s["lane"] for s in strikes if s["struck"]]
    spun = outcome != "ok"
    speed = np.hypot(np.asarray(run["vx_mps"], float), np.asarray(run["vy_mps"], float))
    reached_exit = bool(x.size and np.nanmax(x) >= track.length_m)
    return {
        "passed": (not struck) and (not spun) and reached_exit,
        "cone_strikes": len(struck), "struck_lanes": ", ".join(struck),
        "max_excursion_m": float(max((s["excursion_m"] for s in strikes if np.isfinite(s["excursion_m"])),
                                     default=float("nan"))),
        **{f"excursion_lane{k + 1}_m": st["excursion_m"] for k, st in enumerate(strikes)},
        "spin": spun, "reached_exit": reached_exit,
        "peak_side_slip_deg": float(np.nanmax(np.abs(np.asarray(run["side_slip_rad"])[on])) / DEG) if on.any()
        else float("nan"),
        "peak_yaw_rate_deg_s": float(np.nanmax(np.abs(np.asarray(run["yaw_rate_rad_s"])[on])) / DEG) if on.any()
        else float("nan"),
        "rms_path_error_m": float(np.sqrt(np.mean(err ** 2))) if err.size else float("nan"),
        "max_path_error_m": float(np.max(np.abs(err))) if err.size else float("nan"),
        "entry_speed_kph": float(np.interp(0.0, x, speed) / KPH) if x.size > 1 and x[-1] > 0 else float("nan"),
        "exit_speed_kph": float(np.interp(track.length_m, x, speed) / KPH) if reached_exit else float("nan"),
    }
