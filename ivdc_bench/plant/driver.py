"""The drivers: the longitudinal one (coast, or hold a target speed within the engine's limits) and
the lateral one of the closed-loop lane changes (a preview path follower, below).

SwD runs coast (the regulation releases the throttle); the DLC cases and the studies at
120 km/h hold the speed with a proportional speed controller whose drive torque is limited by
the wheel-torque limit and the engine's power (150 kW on the default vehicle), split between
the axles by the front torque fraction. Aerodynamic drag is off, as in the thesis.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._kernels.jit import kernel


def fields(p) -> dict:
    """The driver's constants of a :class:`ivdc_bench.plant.vehicle.VehicleParams` (floats or (n,)).

    speed_gain_n_per_mps : force demanded per m/s of speed error [N s/m]
    max_wheel_torque_nm : total drive torque limit [N m]
    max_power_w : engine power [W]
    front_wheel_share, rear_wheel_share : share of the total drive torque at each front / rear
        wheel [-] (half the axle's)
    """
    ff = np.asarray(p.front_torque_fraction, float)
    return {"speed_gain_n_per_mps": p.speed_gain_n_per_mps, "max_wheel_torque_nm": p.max_wheel_torque_nm,
            "max_power_w": p.max_power_w, "front_wheel_share": 0.5 * ff, "rear_wheel_share": 0.5 * (1.0 - ff)}


@kernel
def drive_torque(vx_mps, target_speed_mps, omega_mean_rad_s, wheel_radius_m, p):
    """Total drive torque [N m]: proportional speed hold, or 0 when coasting (nan target).

    ``T = clip(K (v_target - v_x) R_w, 0, min(T_max, P_max / max(omega_mean, 1 rad/s)))``.
    """
    if math.isnan(target_speed_mps):
        return 0.0
    demand = p.speed_gain_n_per_mps * (target_speed_mps - vx_mps) * wheel_radius_m
    limit = min(p.max_wheel_torque_nm, p.max_power_w / max(omega_mean_rad_s, 1.0))
    return min(max(demand, 0.0), limit)


# --- The lateral driver: a single-point preview path follower (closed-loop lane changes) ------
#
# The driver looks one preview distance ``L_p = max(v_x T_p, L_min)`` ahead along the path and
# steers the car onto the arc through that point: the point's offset ``e`` across the car's
# heading and its distance ``d`` give the arc's curvature ``kappa = 2 e / d^2`` (pure pursuit).
# The road-wheel angle the driver asks for is what a car with his internal model needs on that
# arc, ``delta = G (l + K_us v_x^2) kappa`` (``K_us``: the understeer gradient he expects, ``G``:
# his gain), the handwheel ``i_s delta``. His hands follow with a first-order (neuromuscular)
# lag and within the handwheel rate and angle a human reaches. Sign convention ISO 8855: a
# point to the left (``e > 0``) steers left (positive handwheel).
#
# References: [1] C. C. MacAdam, "Application of an optimal preview control for simulation of
# closed-loop automobile driving", IEEE Trans. SMC 11(6), 1981 (preview, neuromuscular lag).
# [2] R. C. Coulter, "Implementation of the pure pursuit path tracking algorithm", CMU-RI-TR-92-01,
# 1992 (the arc through the preview point).


class PathDriverParams(NamedTuple):
    """The preview driver, SI (the config's ``driver`` section in degrees and g).

    preview_time_s : preview time T_p [s]
    min_preview_m : shortest preview distance L_min [m]
    gain : G [-] (1: steers exactly onto the arc his internal model predicts)
    understeer_rad_per_mps2 : understeer gradient of his internal model K_us [rad/(m/s^2)]
    lag_s : neuromuscular lag of his hands [s] (0: none)
    max_rate_rad_s : largest handwheel rate he reaches [rad/s]
    max_angle_rad : largest handwheel angle he reaches [rad]
    """

    preview_time_s: float
    min_preview_m: float
    gain: float
    understeer_rad_per_mps2: float
    lag_s: float
    max_rate_rad_s: float
    max_angle_rad: float


def path_fields(driver: PathDriverParams, dt_s: float, wheelbase_m, steering_ratio) -> dict:
    """The preview driver's constants (a :class:`PathDriverParams`) for the loop's per-run record.

    preview_time_s [s], min_preview_m [m], driver_gain [-], driver_understeer_rad_per_mps2
    [rad/(m/s^2)], driver_wheelbase_m [m], driver_steering_ratio [-], driver_lag_factor
    (``1 - exp(-dt / lag)``, the lag's exact step for a target held over the step; 1 without a
    lag) [-], driver_max_step_rad (the rate limit times dt) [rad],
    driver_max_angle_rad [rad].
    """
    return {"preview_time_s": driver.preview_time_s, "min_preview_m": driver.min_preview_m,
            "driver_gain": driver.gain, "driver_understeer_rad_per_mps2": driver.understeer_rad_per_mps2,
            "driver_wheelbase_m": wheelbase_m, "driver_steering_ratio": steering_ratio,
            "driver_lag_factor": 1.0 - math.exp(-dt_s / driver.lag_s) if driver.lag_s > 0 else 1.0,
            "driver_max_step_rad": driver.max_rate_rad_s * dt_s, "driver_max_angle_rad": driver.max_angle_rad}


@kernel
def path_nearest(path, i0, x_m, y_m):
    """Index of the point of ``path`` ((2, m): x, y [m] at equal arc-length spacing) nearest to
    ``(x_m, y_m)``, searched from index ``i0`` (the car moves along the path: a local search)."""
    m = path.shape[1]
    i = min(max(i0, 0), m - 1)
    d = (path[0, i] - x_m) ** 2 + (path[1, i] - y_m) ** 2
    while i + 1 < m:
        dn = (path[0, i + 1] - x_m) ** 2 + (path[1, i + 1] - y_m) ** 2
        if dn > d:
            break
        i, d = i + 1, dn
    while i > 0:
        dp = (path[0, i - 1] - x_m) ** 2 + (path[1, i - 1] - y_m) ** 2
        if dp >= d:
            break
        i, d = i - 1, dp
    return i


@kernel
def path_arc_position(path, ds_m, i, x_m, y_m):
    """Arc length [m] of the projection of ``(x_m, y_m)`` on the path near point ``i``: the
    point's arc length plus the projection on the chord to the next point (the one before at
    the end), within one spacing either way."""
    m = path.shape[1]
    j = i + 1 if i + 1 < m else i - 1
    if j < 0:
        return 0.0
    tx, ty = path[0, j] - path[0, i], path[1, j] - path[1, i]
    t = ((x_m - path[0, i]) * tx + (y_m - path[1, i]) * ty) / (tx * tx + ty * ty)
    t = min(max(t, -1.0), 1.0)
    return (i + (t if j > i else -t)) * ds_m


@kernel
def path_point(path, ds_m, s_m):
    """The path's point at arc length ``s_m`` [m] (linear between points, clamped to the ends)."""
    m = path.shape[1]
    u = min(max(s_m / ds_m, 0.0), m - 1.0)
    k = min(int(u), m - 2) if m > 1 else 0
    f = u - k if m > 1 else 0.0
    k1 = k + 1 if m > 1 else k
    return path[0, k] + f * (path[0, k1] - path[0, k]), path[1, k] + f * (path[1, k1] - path[1, k])


@kernel
def preview_handwheel(path, ds_m, s_m, x_m, y_m, psi_rad, vx_mps, d):
    """Handwheel angle [rad] the driver aims for: the arc through the preview point (see above).

    ``s_m`` arc length of the car's CG on the path [m]; ``d`` the driver's record row
    (:func:`path_fields`).
    """
    preview_m = max(vx_mps * d.preview_time_s, d.min_preview_m)
    px, py = path_point(path, ds_m, s_m + preview_m)
    dxp, dyp = px - x_m, py - y_m
    offset_m = -dxp * math.sin(psi_rad) + dyp * math.cos(psi_rad)
    curvature = 2.0 * offset_m / max(dxp * dxp + dyp * dyp, 1e-6)
    delta = d.driver_gain * (d.driver_wheelbase_m + d.driver_understeer_rad_per_mps2 * vx_mps * vx_mps) * curvature
    return d.driver_steering_ratio * delta


@kernel
def human_handwheel(hw_rad, target_rad, lag_factor, max_step_rad, max_angle_rad):
    """The next handwheel angle [rad]: a first-order lag toward ``target_rad`` (``lag_factor`` =
    1 - exp(-dt / lag), its exact step), at most ``max_step_rad`` a step, within +/- ``max_angle_rad``."""
    step = lag_factor * (target_rad - hw_rad)
    step = min(max(step, -max_step_rad), max_step_rad)
    return min(max(hw_rad + step, -max_angle_rad), max_angle_rad)
