"""Sign substitutes (eq. 4.35) and the ITSM / NFTSM laws (eqs. 4.16-4.29, errata applied)."""

import numpy as np
import pytest

from ivdc_bench._kernels.jit import elementwise
from ivdc_bench.controller import sliding_mode as smc

EXP, SAT, SGN, BL = (smc.sign_kind_code(k) for k in ("exp", "sat", "sgn", "boundary_layer"))


def test_exp_substitute_is_the_thesis_formula():
    s = np.linspace(-0.05, 0.05, 101)
    b = 100.0
    expected = (np.exp(b * s) - 1) / (np.exp(b * s) + 1)
    assert np.allclose(elementwise(smc.sign_substitute, s, EXP, b, 0.0), expected, atol=1e-14)
    assert smc.sign_substitute(1e6, EXP, b, 0.0) == 1.0  # no overflow


def test_sat_and_sgn():
    s = np.array([-3.0, -0.5, 0.0, 0.5, 3.0])
    assert elementwise(smc.sign_substitute, s, SAT, 100.0, 0.0).tolist() == [-1.0, -0.5, 0.0, 0.5, 1.0]
    assert elementwise(smc.sign_substitute, s, SGN, 100.0, 0.0).tolist() == [-1.0, -1.0, 0.0, 1.0, 1.0]
    with pytest.raises(ValueError, match="unknown sign substitute"):
        smc.sign_kind_code("tanh")


def test_boundary_layer_is_sat_of_s_over_its_width():
    s = np.array([-3.0, -0.5, -0.25, 0.0, 0.25, 0.5, 3.0])
    assert elementwise(smc.sign_substitute, s, BL, 100.0, 0.5).tolist() == [-1.0, -1.0, -0.5, 0.0, 0.5, 1.0, 1.0]


@pytest.mark.parametrize("power", [0.6, 0.715, 0.99, 1.3])
def test_signed_power_is_linear_inside_its_layer_and_continuous_at_its_edge(power):
    """Slotine's boundary layer applied to an odd power: |x|^p sgn(x) outside |x| < w, w^(p-1) x inside,
    so the two meet at |x| = w and the gain near zero is w^(p-1), not unbounded (p < 1)."""
    w = 0.05
    slope = float(smc.linear_slope(w, power))
    assert slope == pytest.approx(w ** (power - 1.0))

    def f(x):
        return smc.signed_power(x, abs(x) ** power, BL, w, slope)

    for x in (-0.2, -0.06, 0.07, 0.3):                       # outside: the pure power
        assert f(x) == pytest.approx(np.sign(x) * abs(x) ** power, rel=1e-14)
    for x in (-0.04, -1e-9, 0.0, 0.01, 0.049):               # inside: the line
        assert f(x) == pytest.approx(slope * x, rel=1e-14, abs=0.0)
    assert f(w * (1 - 1e-12)) == pytest.approx(f(w * (1 + 1e-12)), rel=1e-9)   # continuous at the edge
    # The thesis's law keeps the power whatever the width.
    assert smc.signed_power(0.01, 0.01 ** power, EXP, w, slope) == pytest.approx(0.01 ** power)
    assert float(smc.linear_slope(0.0, power)) == 0.0


def test_nftsm_rate_term_of_both_laws():
    g2, w = 1.285, 0.05
    slope = float(smc.linear_slope(w, 2.0 - g2))
    for e_dot in (-0.3, -0.01, 0.0, 0.02, 0.4):
        p = abs(e_dot) ** g2
        thesis = smc.nftsm_rate_term(e_dot, p, EXP, 100.0, w, slope)
        assert thesis == pytest.approx(abs(e_dot) ** (2 - g2) * np.tanh(50.0 * e_dot), abs=1e-15)
        bl = smc.nftsm_rate_term(e_dot, p, BL, 100.0, w, slope)
        want = slope * e_dot if abs(e_dot) < w else np.sign(e_dot) * abs(e_dot) ** (2 - g2)
        assert bl == pytest.approx(want, rel=1e-13, abs=1e-300)


def test_sig_is_odd():
    assert [smc.sig(-2.0, 2.5), smc.sig(2.0, 2.5)] == pytest.approx([-(2 ** 2.5), 2 ** 2.5])
    assert smc.sig(0.0, 0.6) == 0.0


def _nftsm(e, e_dot, s, alpha, beta, gamma1, gamma2, k1, k2, f_e_dot, f_s):
    e_pow, e_dot_pow = smc.nftsm_powers(e, e_dot, gamma1, gamma2)
    rate = (e_dot * e_dot / e_dot_pow if e_dot_pow > 0 else 0.0) * f_e_dot
    return smc.nftsm_control(s, alpha, beta, gamma1, gamma2, k1, k2, rate, f_s, e_pow)


def test_nftsm_control_has_the_error_rate_factor():
    """Erratum of 4.23/4.29: the first term scales with |e_dot|^(2-gamma2) sgn(e_dot)."""
    args = dict(alpha=2.1, beta=0.009, gamma1=1.305, gamma2=1.285, k1=0.0, k2=0.0)
    e, s = 0.1, 0.0
    u1 = _nftsm(e, 0.2, s, f_e_dot=1.0, f_s=0.0, **args)
    u2 = _nftsm(e, 0.4, s, f_e_dot=1.0, f_s=0.0, **args)
    assert u2 / u1 == pytest.approx(2 ** (2 - 1.285))
    assert _nftsm(e, 0.0, s, f_e_dot=0.0, f_s=0.0, **args) == 0.0
    expected = (1 + 2.1 * 1.305 * 0.1 ** 0.305) / (0.009 * 1.285) * 0.2 ** (2 - 1.285)
    assert u1 == pytest.approx(expected, rel=1e-14)
    # the reaching terms
    reaching = _nftsm(e, 0.0, 0.3, f_e_dot=0.0, f_s=0.5, **dict(args, k1=2.0, k2=3.0))
    assert reaching == pytest.approx(2.0 * 0.5 + 3.0 * 0.3)


def test_nftsm_surface():
    for e, e_dot in ((0.1, -0.2), (-0.1, 0.2), (0.0, 0.0), (0.3, 0.0)):
        e_pow, e_dot_pow = smc.nftsm_powers(e, e_dot, 1.3, 1.2)
        want = e + 2.0 * np.sign(e) * abs(e) ** 1.3 + 0.5 * np.sign(e_dot) * abs(e_dot) ** 1.2
        assert smc.nftsm_surface(e, e_dot, 2.0, 0.5, e_pow, e_dot_pow) == pytest.approx(want, rel=1e-14, abs=1e-300)


def test_itsm_law_drives_the_error_dynamics_eq_4_13():
    """With F_y* of 4.17, eq. 4.13 gives e_dot = -(a/2 e + b/2^g sig(e,g)) - a/2 s - (b/sqrt2 + k) f(s)."""
    m, vx, r, e, s = 1300.0, 20.0, 0.1, 0.02, 0.01
    a, b, g, k = 1.5, 0.045, 0.6, 0.05
    fs = smc.sign_substitute(s, EXP, 100.0, 0.0)
    integrand = smc.itsm_integrand(e, a, smc.itsm_power_gain(b, g), g, EXP, 0.0, 0.0)
    assert integrand == pytest.approx(a / 2 * e + b / 2 ** g * e ** g)   # eq. 4.16
    fy = smc.itsm_lateral_force(integrand, r, vx, s, m, a, b, k, fs)
    e_dot = -r + fy / (m * vx)
    assert e_dot == pytest.approx(-(integrand + a / 2 * s + (b / np.sqrt(2) + k) * fs))


def test_wheel_angles_invert_the_linear_bicycle():
    lf, lr, cf, cr, vx = 1.2247, 1.4373, 40000.0, 40000.0, 20.0
    beta, r, delta = 0.01, 0.2, 0.03
    a_f = beta + lf * r / vx - delta  # eq. 4.11
    a_r = beta - lr * r / vx          # eq. 4.12
    fy = -2 * cf * a_f - 2 * cr * a_r  # eqs. 4.9-4.10
    mz = -2 * cf * a_f * lf + 2 * cr * a_r * lr
    assert smc.road_wheel_angle_for_lateral_force(fy, beta, r, vx, lf, lr, cf, cr) == pytest.approx(delta)
    assert smc.road_wheel_angle_for_yaw_moment(mz, beta, r, vx, lf, lr, cf, cr) == pytest.approx(delta)
