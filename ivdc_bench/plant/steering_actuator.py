"""The AFS motor: a second-order position servo with a delay, inside the actuator's rate and angle limits.

The superimposed-steering actuator (an electric motor and a harmonic drive in the column or the
rack) follows its angle command ``u`` (the ECU's correction, delayed by the command's dead time:
the bus and the motor controller) as a second-order system of natural frequency
``w_n = 2 pi f_bw`` and damping ratio ``zeta``,
``theta'' = w_n^2 (u - theta) - 2 zeta w_n theta'``, its rate within ``+-rate_max`` and its angle
within ``+-angle_max`` (the authority of ``controller.afs``). The linear part is stepped exactly
(:func:`discretisation`: the matrix exponential of one step, the command held over it), the
limits after it. :mod:`ivdc_bench.sim.chain` wires the kernel into the loop.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .._kernels.jit import kernel


@functools.lru_cache(maxsize=64)
def discretisation(dt_s: float, bandwidth_hz: float, damping_ratio: float) -> tuple:
    """``(phi00, phi01, phi10, phi11, gamma0, gamma1)``: the exact one-step transition of
    ``(theta, theta')`` and the response to the command held over the step (zero-order hold).
    Memoised: every chunk of a batch builds its hardware record, and each matrix exponential is a
    BLAS call (docs/speed.md)."""
    from scipy.linalg import expm

    wn = 2.0 * math.pi * bandwidth_hz
    a = np.array([[0.0, 1.0], [-wn * wn, -2.0 * damping_ratio * wn]])
    m = expm(np.block([[a, np.array([[0.0], [wn * wn]])], [np.zeros((1, 3))]]) * dt_s)
    return m[0, 0], m[0, 1], m[1, 0], m[1, 1], m[0, 2], m[1, 2]


@kernel
def servo_step(angle_rad, rate_rad_s, command_rad, phi00, phi01, phi10, phi11, gamma0, gamma1, max_rate_rad_s,
               max_angle_rad, dt_s):
    """One step of the AFS motor: ``(angle [rad], rate [rad/s])`` after it, the linear servo's
    exact step from ``(angle, rate)`` towards the (delayed) ``command_rad``, then the rate limit
    (the angle moves at most ``max_rate dt``) and the angle limit (at the stop the rate is zero)."""
    new_angle = phi00 * angle_rad + phi01 * rate_rad_s + gamma0 * command_rad
    new_rate = phi10 * angle_rad + phi11 * rate_rad_s + gamma1 * command_rad
    step = max_rate_rad_s * dt_s
    if new_angle - angle_rad > step:
        new_angle, new_rate = angle_rad + step, max_rate_rad_s
    elif new_angle - angle_rad < -step:
        new_angle, new_rate = angle_rad - step, -max_rate_rad_s
    new_rate = min(max(new_rate, -max_rate_rad_s), max_rate_rad_s)
    if new_angle > max_angle_rad:
        new_angle, new_rate = max_angle_rad, 0.0
    elif new_angle < -max_angle_rad:
        new_angle, new_rate = -max_angle_rad, 0.0
    return new_angle, new_rate
