"""The preview path follower (ivdc_bench.plant.driver) in the compiled loop: its kernels on known
geometry, and the closed loop on a straight lane and on a constant-radius path."""

import math

import numpy as np
import pytest

from ivdc_bench._kernels.records import record_array
from ivdc_bench.plant.driver import (
    PathDriverParams,
    human_handwheel,
    path_arc_position,
    path_fields,
    path_nearest,
    path_point,
    preview_handwheel,
)
from ivdc_bench.sim import simulate as sim

DS = 0.1
DRIVER = PathDriverParams(preview_time_s=1.0, min_preview_m=3.0, gain=1.0,
                          understeer_rad_per_mps2=math.radians(2.0) / 9.80665, lag_s=0.1,
                          max_rate_rad_s=math.radians(800.0), max_angle_rad=math.radians(540.0))


def _straight(length_m=400.0, x0=-10.0):
    s = np.arange(0.0, length_m, DS)
    return np.stack([s + x0, np.zeros_like(s)])


def _circle(radius_m, lead_m=20.0, length_m=400.0):
    """A straight lead-in along x ending at the origin, then a left turn of ``radius_m``."""
    s = np.arange(0.0, length_m, DS)
    a = np.clip(s - lead_m, 0.0, None) / radius_m
    x = np.where(s < lead_m, s - lead_m, radius_m * np.sin(a))
    y = np.where(s < lead_m, 0.0, radius_m * (1.0 - np.cos(a)))
    return np.stack([x, y])


def _row(wheelbase=2.662, ratio=18.4):
    """The driver's record row (internal model K_us = 0), as the loop reads it."""
    driver = DRIVER._replace(understeer_rad_per_mps2=0.0)
    return record_array(path_fields(driver, 1e-3, wheelbase, ratio), 1)[0]


def test_path_search_projection_and_point():
    path = _straight()
    i = path_nearest(path, 0, 12.34, 1.0)
    assert path[0, i] == pytest.approx(12.3)
    assert path_arc_position(path, DS, i, 12.34, 1.0) == pytest.approx(22.34)
    assert path_point(path, DS, 22.34) == pytest.approx((12.34, 0.0))


def test_preview_steer_is_the_pure_pursuit_arc():
    """A car on the lane 1 m to its right at 20 m/s, T_p 1 s: the preview point is 20 m ahead
    and 1 m to the left, the arc's curvature 2 e / d^2 and the handwheel i_s l kappa (K_us = 0)."""
    path, row = _straight(), _row()
    hw = preview_handwheel(path, DS, 10.0, 0.0, -1.0, 0.0, 20.0, row)
    assert hw == pytest.approx(18.4 * 2.662 * 2.0 * 1.0 / (20.0 ** 2 + 1.0), rel=1e-9)
    assert preview_handwheel(path, DS, 10.0, 0.0, 1.0, 0.0, 20.0, row) == pytest.approx(-hw)   # to the right


def test_human_limits_rate_angle_and_lag():
    assert human_handwheel(0.0, 1.0, 1.0, 0.01, 9.0) == pytest.approx(0.01)     # rate limit
    assert human_handwheel(0.0, 1.0, 0.1, 1.0, 9.0) == pytest.approx(0.1)       # lag
    assert human_handwheel(9.0, 20.0, 1.0, 5.0, 9.0) == pytest.approx(9.0)      # angle limit
    assert human_handwheel(0.0, -1.0, 1.0, 0.01, 9.0) == pytest.approx(-0.01)


def _follow(vehicle, controller_factory, path, speed, t_end, y0=0.0):
    b = sim.Batch(handwheel=lambda t: 0.0 * t, initial_speed_mps=np.array([speed]),
                  target_speed_mps=np.array([speed]), mu=np.array([0.9]), actuate_afs=np.zeros(1, bool),
                  actuate_dyc=np.zeros(1, bool), t_end_s=t_end, labels=("follow",),
                  path_following=sim.PathFollowing(path, DS, DRIVER, np.array([np.inf]), 0.0, y0))
    r = sim.simulate(vehicle, controller_factory(1), b)
    assert r.outcome == ("ok",)
    return r.run(0)


def test_driver_brings_the_car_onto_a_straight_lane(vehicle, controller_factory):
    """From 0.5 m beside the lane at 25 m/s the car is on the lane within 1 cm after 8 s."""
    run = _follow(vehicle, controller_factory, _straight(), 25.0, 10.0, y0=0.5)
    late = run["time_s"] > 8.0
    assert np.abs(run["y_m"][late]).max() < 0.01
    assert np.abs(run["y_m"]).max() <= 0.5 + 1e-9           # no overshoot beyond the start


def test_driver_holds_a_constant_radius_with_a_bounded_steady_error(vehicle, controller_factory):
    """100 m radius at 20 m/s (0.41 g): pure pursuit with the driver's 2 deg/g internal model of
    an understeering car keeps a steady radial error; bound 0.5 m (outside the circle: the car
    understeers a little more than 2 deg/g at 0.4 g), steady to 1 cm."""
    radius = 100.0
    run = _follow(vehicle, controller_factory, _circle(radius), 20.0, 12.0)
    late = run["time_s"] > 9.0
    err = np.hypot(run["x_m"][late], run["y_m"][late] - radius) - radius
    assert 0.0 < err.mean() < 0.5
    assert np.ptp(err) < 0.01
