"""The longitudinal driver: coast, or hold a target speed within the engine's limits.

SwD runs coast (the regulation releases the throttle); the DLC cases and the studies at
120 km/h hold the speed with a proportional speed controller whose drive torque is limited by
the wheel-torque limit and the engine's power (150 kW on the default vehicle), split between
the axles by the front torque fraction. Aerodynamic drag is off, as in the thesis.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel


def fields(p) -> dict:
    """The driver's constants of a :class:`ivdc_bench.vehicle.VehicleParams` (floats or (n,)).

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
