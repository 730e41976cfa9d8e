"""Tire curves against closed-form answers (slope, peak, sliding value, friction ellipse)."""

import numpy as np
import pytest

from ivdc_bench._kernels.jit import elementwise
from ivdc_bench.plant.tire import (
    cornering_stiffness,
    forces,
    magic_formula,
    make_tire_params,
    peak_argument,
    peak_friction,
    record,
)


@pytest.fixture
def tire(vehicle):
    return vehicle.tire


@pytest.fixture
def rec(tire):
    """The tire's parameter record, as the kernels read it."""
    return record(tire)[0]


def test_cornering_stiffness_at_nominal_load_is_the_controllers_40_kN(tire, rec):
    # p_Ky1 * Fz0 * sin(2 atan(1/2)) = 15.6 * 3200 * 0.8
    assert cornering_stiffness(tire.nominal_load_n, rec) == pytest.approx(15.6 * 3200 * 0.8, rel=1e-12)
    assert cornering_stiffness(tire.nominal_load_n, rec) == pytest.approx(40000, rel=0.01)


def test_cornering_stiffness_is_the_sin_2_atan_curve_of_load(tire, rec):
    """Pacejka eq. 4.E25: K_y = p_Ky1 Fz0 sin(2 atan(Fz / (p_Ky2 Fz0))), peak p_Ky1 Fz0 at p_Ky2 Fz0."""
    fz = np.array([500.0, 2000.0, 3200.0, 6400.0, 9000.0])
    want = tire.p_ky1 * tire.nominal_load_n * np.sin(2 * np.arctan(fz / (tire.p_ky2 * tire.nominal_load_n)))
    assert elementwise(cornering_stiffness, fz, rec) == pytest.approx(want, rel=1e-12)
    assert cornering_stiffness(tire.p_ky2 * tire.nominal_load_n, rec) == pytest.approx(tire.p_ky1 * tire.nominal_load_n)


def test_lateral_slope_at_zero_slip_is_minus_cornering_stiffness(tire, rec):
    fz = np.array([2000.0, 3200.0, 4500.0])
    a = 1e-5
    _, fy = forces(0.0, a, fz, 0.9, tire)
    assert np.allclose(fy / a, -elementwise(cornering_stiffness, fz, rec), rtol=1e-4)


def test_longitudinal_slope_at_zero_slip(tire):
    fz = np.array([2000.0, 3200.0, 4500.0])
    fx, _ = forces(1e-6, 0.0, fz, 0.9, tire)
    assert np.allclose(fx / 1e-6, tire.p_kx1 * fz, rtol=1e-4)


def test_pure_lateral_peak_is_mu_fz_at_the_predicted_slip(tire, rec):
    fz = tire.nominal_load_n  # no load-sensitivity change at Fz0
    mu = 0.9
    alpha = np.linspace(0, 0.6, 60001)
    _, fy = forces(0.0, alpha, fz, mu, tire)
    i = np.argmax(-fy)
    assert -fy[i] == pytest.approx(mu * fz, rel=1e-6)
    b = cornering_stiffness(fz, rec) / (tire.c_y * mu * fz)
    assert alpha[i] == pytest.approx(tire.u_peak_y / b, abs=2e-5)


def test_sliding_value_is_d_sin_c_pi_over_2():
    assert magic_formula(1e6, 10.0, 1.3, 1.0, -1.0) == pytest.approx(np.sin(1.3 * np.pi / 2), rel=1e-4)


def test_peak_argument_solves_the_peak_condition():
    for c, e in [(1.3, -1.0), (1.65, 0.0), (1.9, 0.5)]:
        u = peak_argument(c, e)
        assert c * np.arctan(u - e * (u - np.arctan(u))) == pytest.approx(np.pi / 2, abs=1e-10)


def test_load_sensitivity_lowers_peak_friction(tire, rec):
    assert peak_friction(2 * tire.nominal_load_n, 1.0, rec) == pytest.approx(1 + tire.load_sensitivity)
    assert peak_friction(tire.nominal_load_n, 0.7, rec) == pytest.approx(0.7)


def test_combined_slip_stays_inside_the_friction_circle(tire, rec):
    k, a = np.meshgrid(np.linspace(-1, 1, 81), np.linspace(-0.8, 0.8, 81))
    fz = 3500.0
    fx, fy = forces(k, a, fz, 0.9, tire)
    mu = peak_friction(fz, 0.9, rec)
    assert np.all(np.hypot(fx, fy) <= mu * fz * (1 + 1e-9))
    # Braking reduces the lateral force at a given slip angle.
    _, fy_pure = forces(0.0, 0.05, fz, 0.9, tire)
    _, fy_comb = forces(-0.1, 0.05, fz, 0.9, tire)
    assert abs(fy_comb) < abs(fy_pure)


def test_lifted_wheel_has_no_force(tire):
    fx, fy = forces(0.1, 0.1, -50.0, 0.9, tire)
    assert fx == 0 and fy == 0


def test_make_tire_params_roundtrip():
    p = make_tire_params(3000, 15, 2, 1.3, -1, 16, 1.65, 0, -0.1, 1)
    assert p.nominal_load_n == 3000 and p.u_peak_y > 0 and p.u_peak_x > 0


def test_non_finite_slips_give_non_finite_forces_not_the_last_ones(tire, rec):
    """A nan slip must show as nan forces (the loop's divergence check), never as whatever the
    output arrays held before."""
    from ivdc_bench.plant.tire import tire_forces

    fx, fy = np.full(4, 123.0), np.full(4, 456.0)
    kappa = np.array([0.01, np.nan, 0.0, 0.02])
    alpha = np.array([np.nan, 0.02, np.inf, 0.03])
    with np.errstate(invalid="ignore"):       # the plain kernels (IVDC_NO_JIT) compute on numpy scalars
        tire_forces(kappa, alpha, np.full(4, 3000.0), 1.0, rec, np.ones(4), fx, fy)
    assert np.isnan(fx[:3]).all() and np.isnan(fy[:3]).all()
    assert np.isfinite(fx[3]) and np.isfinite(fy[3]) and fx[3] != 123.0 and fy[3] != 456.0
