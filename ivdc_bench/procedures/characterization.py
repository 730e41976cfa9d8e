"""The plant's open-loop characterization: the steady-state circle test (ISO 4138, constant radius).

ISO 4138 measures steady-state cornering on a circle of constant radius at increasing speeds;
the understeer gradient is the slope of the mean front road-wheel angle (handwheel over the
steering ratio) against the lateral acceleration, ``K = d(delta_H / i_s) / d a_y``, beyond the
Ackermann angle ``L / R`` that the constant radius keeps fixed [1]. The bench runs it without a
driver model: for each speed ``v = sqrt(a_y R)`` it holds a constant handwheel angle (controller
off, speed held), reads the run's steady yaw rate, and solves for the handwheel angle at which
the car turns on the circle, ``r = v / R``, by the secant method: two angles around the linear
estimate in one batch, then one run per unsolved point and iteration until the steady yaw rate is
within :data:`TOLERANCE` of ``v / R`` (a point whose yaw rate stops growing with the angle is
beyond the car's limit and has no angle). The gradient is the least-squares slope over the
accelerations [deg/g].

References
----------
[1] ISO 4138:2021, Passenger cars -- Steady-state circular driving behaviour -- Open-loop test
    methods, constant-radius method.
"""

from __future__ import annotations

import numpy as np

from ..sim import outcomes as oc
from ..units import DEG, G
from . import maneuvers
from .context import BenchContext, make_batch, simulate

#: Circle radius of the constant-radius method [m] (ISO 4138 recommends 100 m or more).
CIRCLE_RADIUS_M = 100.0
#: Lateral accelerations of the test points [g] (the linear range, below about 0.4 g).
CIRCLE_AY_G = (0.1, 0.15, 0.2, 0.25, 0.3, 0.35)
#: Length of each constant-steer run, and the averaging window at its end [s]. The steer ramp
#: ends at 1.5 s; on the default plant the yaw rate averaged over 4-5 s equals the one over
#: 5-6 s within 2e-7 of v / R at every point (50 times inside :data:`TOLERANCE`; the gradient
#: moved by 1.4e-6 deg/g from 6 s runs), while over 3-4 s it is off by up to 4e-6.
SETTLE_S, AVERAGE_S = 5.0, 1.0
#: The first two handwheel angles of each point, as fractions of the linear estimate.
_START = (0.9, 1.1)
#: A point is solved when its steady yaw rate is within this fraction of v / R.
TOLERANCE = 1e-5
#: Most secant iterations (after the first two angles) before a point counts as unsolved.
MAX_ITERATIONS = 10


def _steady_yaw_rates(ctx: BenchContext, speeds_mps, handwheel_rad, incomplete=None):
    """Steady yaw rate [rad/s] of every (speed, handwheel) pair, controller off, speed held (nan
    for a run that could not be completed; it is added to the list ``incomplete``)."""
    n = len(speeds_mps)
    hw = maneuvers.Profile(maneuvers.constant_handwheel, {"angle_rad": handwheel_rad}, t_start_s=0.5, ramp_s=1.0)
    batch, params = make_batch(ctx, hw, [f"circle_{i}" for i in range(n)], speed_mps=speeds_mps, hold_speed=True,
                               mu=ctx.road_mu, afs=False, dyc=False, t_end_s=SETTLE_S)
    resp = simulate(ctx, batch, params)
    if incomplete is not None:
        incomplete.extend(oc.incomplete_runs(resp, "characterization"))
    t = resp.signals["time_s"]
    tail = t >= SETTLE_S - AVERAGE_S
    r = resp.signals["yaw_rate_rad_s"][:, tail].mean(axis=1)
    v = np.hypot(resp.signals["vx_mps"][:, tail], resp.signals["vy_mps"][:, tail]).mean(axis=1)
    return r, v


def circle_test(ctx: BenchContext, radius_m: float = CIRCLE_RADIUS_M, ay_g=CIRCLE_AY_G, incomplete=None) -> dict:
    """Run the constant-radius circle test; returns the points and the understeer gradient.

    ``{"radius_m", "points": [{"ay_g", "speed_kph", "handwheel_deg", "road_wheel_deg"}],
    "understeer_gradient_deg_per_g", "ackermann_deg"}``; the road-wheel angle is the handwheel
    over the steering ratio (the kinematic angle, compliance steer included in the car's
    response, as on a test track). Runs that could not be completed leave their point unsolved
    and are added to the list ``incomplete``.
    """
    v = ctx.vehicle
    ay = np.asarray(ay_g, float) * G
    speeds = np.sqrt(ay * radius_m)
    wheelbase = float(v.lf_m + v.lr_m)
    ratio = float(v.steering_ratio)
    estimate = ratio * (wheelbase / radius_m + 0.04 * DEG * ay)     # ~2.3 deg/g: a start only
    target = speeds / radius_m
    n = len(speeds)
    d_prev, d = estimate * _START[0], estimate * _START[1]
    r_both, _ = _steady_yaw_rates(ctx, np.concatenate([speeds, speeds]), np.concatenate([d_prev, d]), incomplete)
    r_prev, r = r_both[:n], r_both[n:]
    found = np.full(n, np.nan)
    open_ = np.ones(n, bool)
    for _ in range(MAX_ITERATIONS + 1):
        solved = open_ & (np.abs(r - target) <= TOLERANCE * target)
        found[solved] = d[solved]
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = (r - r_prev) / (d - d_prev)
        open_ &= ~solved & np.isfinite(r) & (slope > 0.0)     # no growth with the angle: past the limit
        if not open_.any():
            break
        step = np.where(open_, (target - r) / np.where(open_, slope, 1.0), 0.0)
        d_next = np.clip(d + step, 0.25 * estimate, 4.0 * estimate)
        r_next = r.copy()
        r_next[open_] = _steady_yaw_rates(ctx, speeds[open_], d_next[open_], incomplete)[0]
        d_prev, r_prev, d, r = d, r, np.where(open_, d_next, d), r_next
    road = found / ratio
    ok = np.isfinite(road)
    slope = float(np.polyfit(ay[ok], road[ok], 1)[0]) if ok.sum() >= 2 else float("nan")
    return {"radius_m": radius_m, "ackermann_deg": wheelbase / radius_m / DEG,
            "understeer_gradient_deg_per_g": slope * G / DEG,
            "points": [{"ay_g": float(a / G), "speed_kph": float(s * 3.6), "handwheel_deg": float(h / DEG),
                        "road_wheel_deg": float(d / DEG)} for a, s, h, d in zip(ay, speeds, found, road)]}
