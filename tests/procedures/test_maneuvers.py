"""Closed-form checks of the handwheel profiles in ivdc_bench.procedures.maneuvers."""

import numpy as np
import pytest

from ivdc_bench.procedures.maneuvers import (
    constant_handwheel,
    dlc_end_of_steer,
    dlc_handwheel,
    sis_handwheel,
    swd_cos_time,
    swd_dwell_start_time,
    swd_handwheel,
    swd_reversal_time,
)
from ivdc_bench.units import DEG

F = 0.7
T0 = 1.5
A = 100.0 * DEG


def test_swd_key_points_ccw():
    # first peak at t0 + 0.25/f, zero at 0.5/f, second peak at 0.75/f, dwell 0.5 s, COS 1/f + 0.5
    assert swd_handwheel(T0 - 0.01, A, t_start_s=T0) == 0.0
    assert swd_handwheel(T0 + 0.25 / F, A, t_start_s=T0) == pytest.approx(A)
    assert swd_handwheel(T0 + 0.5 / F, A, t_start_s=T0) == pytest.approx(0.0, abs=1e-12)
    for tau in (0.75 / F, 0.75 / F + 0.2, 0.75 / F + 0.499):
        assert swd_handwheel(T0 + tau, A, t_start_s=T0) == pytest.approx(-A)
    # after the dwell the sine resumes: a quarter of the way back (1/8 period after the dwell)
    v = swd_handwheel(T0 + 0.75 / F + 0.5 + 0.125 / F, A, t_start_s=T0)
    assert v == pytest.approx(-A * np.cos(np.pi / 4))
    cos = T0 + 1.0 / F + 0.5
    assert cos == pytest.approx(T0 + 1.9286, abs=1e-4)
    assert swd_handwheel(cos - 1e-6, A, t_start_s=T0) == pytest.approx(0.0, abs=1e-4)
    assert swd_handwheel(cos + 0.3, A, t_start_s=T0) == 0.0


def test_swd_clockwise_is_the_mirror_image():
    t = np.linspace(0.0, 5.0, 2001)
    np.testing.assert_allclose(swd_handwheel(t, A, -1, t_start_s=T0), -swd_handwheel(t, A, +1, t_start_s=T0))
    assert swd_handwheel(T0 + 0.25 / F, A, -1, t_start_s=T0) == pytest.approx(-A)


def test_swd_is_continuous_and_bounded():
    t = np.arange(0.0, 5.0, 1e-4)
    d = swd_handwheel(t, A, t_start_s=T0)
    assert np.max(np.abs(np.diff(d))) < A * 2 * np.pi * F * 1e-4 * 1.01
    assert np.max(np.abs(d)) == pytest.approx(A, rel=1e-6)
    # time spent at -A is the dwell
    dwell = np.count_nonzero(np.isclose(d, -A, rtol=0, atol=1e-9)) * 1e-4
    assert dwell == pytest.approx(0.5, abs=2e-4)


def test_swd_timing_helpers():
    assert swd_cos_time(T0) == pytest.approx(T0 + 1.0 / 0.7 + 0.5)
    assert swd_cos_time(0.0, 0.7, 0.5) == pytest.approx(1.928571, abs=1e-6)
    assert swd_reversal_time(T0) == pytest.approx(T0 + 0.5 / 0.7)
    assert swd_dwell_start_time(T0) == pytest.approx(T0 + 0.75 / 0.7)
    np.testing.assert_allclose(swd_cos_time(np.array([1.0, 2.0])), np.array([1.0, 2.0]) + 1.0 / 0.7 + 0.5)


def test_swd_broadcasting_scalar_time_batch_of_runs():
    amps = np.array([30.0, 100.0, 270.0]) * DEG
    dirs = np.array([1, -1, 1])
    t = T0 + 0.25 / F
    out = swd_handwheel(t, amps, dirs, t_start_s=T0)
    assert out.shape == (3,)
    np.testing.assert_allclose(out, amps * dirs)


def test_swd_broadcasting_history_of_a_batch():
    amps = np.array([30.0, 100.0]) * DEG
    t = np.linspace(0.0, 4.0, 401)
    out = swd_handwheel(t[:, None], amps, t_start_s=T0)
    assert out.shape == (401, 2)
    np.testing.assert_allclose(out[:, 1], swd_handwheel(t, amps[1], t_start_s=T0))
    assert isinstance(swd_handwheel(2.0, A, t_start_s=T0), float)


def test_sis_ramp_direction_and_cap():
    rate = 13.5 * DEG
    assert sis_handwheel(0.9, rate, t_start_s=1.0) == 0.0
    assert sis_handwheel(3.0, rate, t_start_s=1.0) == pytest.approx(27.0 * DEG)
    assert sis_handwheel(3.0, rate, -1, t_start_s=1.0) == pytest.approx(-27.0 * DEG)
    assert sis_handwheel(10.0, rate, t_start_s=1.0, max_angle_rad=60 * DEG) == pytest.approx(60.0 * DEG)
    out = sis_handwheel(3.0, rate, np.array([1, -1]), t_start_s=1.0)
    np.testing.assert_allclose(out, [27.0 * DEG, -27.0 * DEG])


def test_dlc_profile_reconstruction():
    a = 200.0 * DEG
    assert dlc_end_of_steer() == pytest.approx(7.22)
    assert dlc_handwheel(0.99, a) == 0.0
    assert dlc_handwheel(1.0 + 2.5 / 4, a) == pytest.approx(a)  # left lobe of the first change
    assert dlc_handwheel(1.0 + 3 * 2.5 / 4, a) == pytest.approx(-a)  # right lobe
    for t in (3.6, 4.0, 4.7):  # straight hold 3.5 .. 4.72 s
        assert dlc_handwheel(t, a) == 0.0
    assert dlc_handwheel(4.72 + 2.5 / 4, a) == pytest.approx(-a)  # second change starts right
    assert dlc_handwheel(4.72 + 3 * 2.5 / 4, a) == pytest.approx(a)
    assert dlc_handwheel(7.3, a) == 0.0
    t = np.arange(0.0, 10.0, 1e-3)
    d = dlc_handwheel(t, a)
    assert np.max(np.abs(np.diff(d))) < a * 2 * np.pi / 2.5 * 1e-3 * 1.01  # continuous
    assert np.all(d[t >= 7.22 + 1e-9] == 0.0)
    np.testing.assert_allclose(dlc_handwheel(t, -a), -d)


def test_constant_handwheel_smooth_ramp():
    ang = 45.0 * DEG
    assert constant_handwheel(0.4, ang) == 0.0
    assert constant_handwheel(0.75, ang) == pytest.approx(ang / 2)
    assert constant_handwheel(1.0, ang) == pytest.approx(ang)
    assert constant_handwheel(5.0, ang) == pytest.approx(ang)
    eps = 1e-4
    assert abs(constant_handwheel(0.5 + eps, ang)) < 1e-6  # zero slope at the start
    assert constant_handwheel(0.6, ang, ramp_s=0.0) == pytest.approx(ang)


def test_scalar_time_fast_path_equals_array_path():
    amps = np.array([30.0, 100.0, 270.0]) * DEG
    dirs = np.array([1, -1, 1])
    for t in np.linspace(0.0, 10.0, 397):
        full = np.full(3, t)
        np.testing.assert_allclose(swd_handwheel(float(t), amps, dirs, t_start_s=T0),
                                   swd_handwheel(full, amps, dirs, t_start_s=T0), atol=1e-12)
        np.testing.assert_allclose(dlc_handwheel(float(t), amps), dlc_handwheel(full, amps), atol=1e-12)
        np.testing.assert_allclose(sis_handwheel(float(t), 0.2, dirs), sis_handwheel(full, 0.2, dirs), atol=1e-12)
