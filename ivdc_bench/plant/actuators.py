"""The controller's actuators: the AFS steering actuator and the four brake actuators.

What the ECU commands is not what the plant gets: the active front steering adds its
correction to the road-wheel angle through a rate and an angle limit (its authority, a config
value), and each brake builds its torque through a first-order lag up to the actuator's limit.
Commands of a subsystem that does not act (observe only, or switched off in a case) are zero
before they reach these kernels.
"""

from __future__ import annotations

import numpy as np

from .._kernels.jit import kernel


def brake_lag_factor(dt_s, time_constant_s):
    """Exact discretisation of the first-order brake lag over one step: ``1 - exp(-dt / tau)``
    (1 for tau = 0: no lag). ``time_constant_s`` a float or ``(n,)`` array [s]."""
    tau = np.asarray(time_constant_s, float)
    with np.errstate(divide="ignore"):
        return np.where(tau > 0.0, 1.0 - np.exp(-dt_s / np.where(tau > 0.0, tau, 1.0)), 1.0)


@kernel
def afs_actuator(correction_rad, command_rad, max_step_rad, max_angle_rad):
    """AFS road-wheel correction after one step [rad]: rate limit, then angle limit.

    ``max_step_rad`` is the rate limit times the step; ``max_angle_rad`` the angle limit.
    """
    step = min(max(command_rad - correction_rad, -max_step_rad), max_step_rad)
    return min(max(correction_rad + step, -max_angle_rad), max_angle_rad)


@kernel
def brake_actuator(torque_nm, command_nm, lag_factor, max_torque_nm):
    """Brake torque of one wheel after one step [N m]: the command, limited to
    ``[0, max_torque_nm]``, through the first-order lag (``lag_factor`` of :func:`brake_lag_factor`).
    """
    target = min(max(command_nm, 0.0), max_torque_nm)
    return torque_nm + (target - torque_nm) * lag_factor
