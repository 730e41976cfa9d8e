"""The actuator kernels: AFS rate and angle limits, brake limit and first-order lag."""

import math

import numpy as np
import pytest

from ivdc_bench.plant.actuators import afs_actuator, brake_actuator, brake_lag_factor


def test_afs_rate_limit_then_angle_limit():
    step, limit = 0.3 * 1e-3, 0.5            # 0.3 rad/s at 1 ms, 0.5 rad
    assert afs_actuator(0.0, 1.0, step, limit) == pytest.approx(step)          # rate-limited
    assert afs_actuator(0.1, 0.1001, step, limit) == pytest.approx(0.1001)     # within the rate limit
    assert afs_actuator(0.4999, 2.0, step, limit) == limit                     # angle-limited
    assert afs_actuator(-0.4999, -2.0, step, limit) == -limit
    # A held command is reached after |command| / rate steps.
    c = 0.0
    for _ in range(1000):
        c = afs_actuator(c, 0.15, step, limit)
    assert c == pytest.approx(0.15)


def test_brake_lag_is_the_exact_first_order_response():
    dt, tau = 1e-3, 0.05
    a = brake_lag_factor(dt, tau)
    assert a == pytest.approx(1 - math.exp(-dt / tau))
    t = 0.0
    for _ in range(50):                        # one time constant
        t = brake_actuator(t, 1000.0, a, 2500.0)
    assert t == pytest.approx(1000.0 * (1 - math.exp(-1.0)), rel=1e-12)
    assert brake_lag_factor(dt, 0.0) == 1.0    # no lag
    assert np.allclose(brake_lag_factor(dt, np.array([0.05, 0.1])), 1 - np.exp(-dt / np.array([0.05, 0.1])))


def test_brake_torque_is_limited_and_never_negative():
    assert brake_actuator(0.0, 1e6, 1.0, 2500.0) == 2500.0
    assert brake_actuator(100.0, -50.0, 1.0, 2500.0) == 0.0
