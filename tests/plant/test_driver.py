"""The longitudinal driver kernel: coast, proportional speed hold, torque and power limits."""

import math

import pytest

from ivdc_bench.plant import vehicle as veh
from ivdc_bench.plant.driver import drive_torque


@pytest.fixture
def p(vehicle):
    return veh.record(vehicle, 1, 1e-3)[0]


def test_coast_gives_no_torque(p):
    assert drive_torque(30.0, math.nan, 80.0, 0.35, p) == 0.0


def test_speed_hold_is_proportional_below_the_limits(p):
    t = drive_torque(33.0, 33.1, 94.0, 0.35, p)
    assert t == pytest.approx(p.speed_gain_n_per_mps * 0.1 * 0.35)


def test_no_braking_by_the_driver_above_the_target(p):
    assert drive_torque(34.0, 33.0, 97.0, 0.35, p) == 0.0


def test_torque_and_power_limits(p):
    big = drive_torque(0.0, 100.0, 0.5, 0.35, p)          # standstill: the wheel-torque limit
    assert big == pytest.approx(min(p.max_wheel_torque_nm, p.max_power_w / 1.0))
    fast = drive_torque(30.0, 60.0, 100.0, 0.35, p)        # the engine's power at 100 rad/s
    assert fast == pytest.approx(min(p.max_wheel_torque_nm, p.max_power_w / 100.0))
    assert p.front_wheel_share + p.rear_wheel_share == pytest.approx(0.5)
