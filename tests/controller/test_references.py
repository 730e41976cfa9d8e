"""Estimator, targets, bounds, stability index and adaptation gain (eqs. 4.1-4.8, Fig. 4.5)."""

import numpy as np
import pytest

from ivdc_bench.controller import references as ref
from ivdc_bench.units import DEG, G

M, LF, LR, CF, CR = 1300.0, 1.2247, 1.4373, 40000.0, 40000.0


def test_understeer_coefficient_eq_4_4():
    expected = 1300 * (1.4373 * 40000 - 1.2247 * 40000) / (2 * (1.2247 + 1.4373) * 40000 * 40000)
    assert ref.understeer_coefficient(M, LF, LR, CF, CR) == pytest.approx(expected)
    assert expected > 0  # the Appendix A car understeers slightly


def test_desired_yaw_rate_eq_4_3():
    vx, delta = 20.0, 0.02
    ku = ref.understeer_coefficient(M, LF, LR, CF, CR)
    assert ref.desired_yaw_rate(delta, vx, M, LF, LR, CF, CR) == pytest.approx(vx / (LF + LR + ku * vx ** 2) * delta)


def test_desired_side_slip_eq_4_5_is_the_angle_not_a_rate():
    vx, delta = 20.0, 0.02
    L = LF + LR
    ku = ref.understeer_coefficient(M, LF, LR, CF, CR)
    expected = (LR - LF * M * vx ** 2 / (2 * CR * L)) / (L + ku * vx ** 2) * delta
    assert ref.desired_side_slip(delta, vx, M, LF, LR, CF, CR) == pytest.approx(expected)
    # At low speed it tends to the kinematic l_r / L * delta.
    assert ref.desired_side_slip(delta, 0.1, M, LF, LR, CF, CR) == pytest.approx(LR / L * delta, rel=1e-3)


def test_bounds_eqs_4_6_4_7():
    assert ref.yaw_rate_bound(0.9, 22.0) == pytest.approx(0.85 * 0.9 * G / 22.0)
    # The thesis: 10 deg at mu = 0.9, 4 deg at mu = 0.35.
    assert ref.side_slip_bound(0.9) / DEG == pytest.approx(10.0, abs=0.05)
    assert ref.side_slip_bound(0.35) / DEG == pytest.approx(3.93, abs=0.05)
    assert [ref.bounded(v, 1.0) for v in (-2.0, 0.5, 3.0)] == [-1.0, 0.5, 1.0]


def test_side_slip_rate_estimate_eq_4_1():
    assert ref.side_slip_rate_estimate(4.0, 0.1, 20.0) == pytest.approx(4.0 / 20.0 - 0.1)


def test_stability_index_eq_4_8():
    # chi = |beta_dot/24 + 4 beta/24| in deg: boundary at beta = 6 deg when beta_dot = 0.
    assert ref.stability_index(6 * DEG, 0.0) == pytest.approx(1.0)
    assert ref.stability_index(3 * DEG, 0.0) == pytest.approx(0.5)
    assert ref.stability_index(0.0, -12 * DEG) == pytest.approx(0.5)
    assert ref.stability_index(20 * DEG, 0.0) == 1.0  # clipped
    lo, hi = ref.stable_region_boundary(np.array([0.0]))
    assert lo[0] / DEG == pytest.approx(24.0) and hi[0] / DEG == pytest.approx(-24.0)


def test_adaptation_gain_piecewise_linear():
    chi_bp, rho_v = (0.0, 0.6, 1.0), (1.0, 1.0, 0.0)
    chi_bp, rho_v = np.array(chi_bp), np.array(rho_v)
    got = [ref.adaptation_gain(chi, chi_bp, rho_v) for chi in (-0.1, 0.0, 0.3, 0.6, 0.8, 1.0, 1.5)]
    assert got == pytest.approx([1.0, 1.0, 1.0, 1.0, 0.5, 0.0, 0.0])
    assert got == pytest.approx(np.interp([-0.1, 0.0, 0.3, 0.6, 0.8, 1.0, 1.5], chi_bp, rho_v).tolist())
