"""The IVDC's sliding-mode laws (thesis sections 4.3-4.4, 4.7.1).

* AFS side-slip control, integral terminal sliding mode (ITSM), eqs. 4.13-4.18;
* AFS yaw-rate control, nonsingular fast terminal sliding mode (NFTSM), eqs. 4.19-4.24;
* DYC side-slip control, NFTSM, eqs. 4.25-4.29;
* sign-function substitutes of eq. 4.35, and the continuous boundary-layer law that replaces
  them by default (:data:`SIGN_BOUNDARY`, :func:`signed_power`).

Scalar kernels, angles in rad. Errata handled
(``docs/model.md``):

* eq. 4.23 drops the factor ``|psi_err_dot|^(2 - gamma_psi2)`` that its twin 4.29 has; the
  standard NFTSM law has it, and so does :func:`nftsm_control` here.
* eq. 4.28 writes the exponent ``beta_beta2`` for ``gamma_beta2``; eq. 4.29 writes
  ``|beta_err|^(2-gamma) sgn(beta_err)`` where the NFTSM law has the error *rate*. Both laws
  here use one NFTSM function with the error rate.

References
----------
[1] W. Jung, MASc thesis, University of Windsor, 2020, ch. 4.
[2] S. Mousavinejad et al., "Integrated control of ground vehicles dynamics via advanced
    terminal sliding mode control", Vehicle System Dynamics 55(2), 2017.
[3] Y. Feng, X. Yu, F. Han, "On nonsingular terminal sliding-mode control of nonlinear
    systems", Automatica 49(6), 2013 (the NFTSM law).
[4] J.-J. E. Slotine, W. Li, *Applied Nonlinear Control*, Prentice Hall, 1991, s. 7.2 (the
    boundary layer: sgn(s) -> sat(s / phi) inside a layer of width phi).
"""

import math

import numpy as np

from .._kernels.elementary import tanh
from .._kernels.jit import kernel

#: Codes of the sign-function substitutes of eq. 4.35 (the compiled kernels take the code), and
#: of the boundary-layer law (:data:`SIGN_BOUNDARY`: sat(s / phi) with a width phi per signal,
#: the odd powers below one made linear inside their layer, :func:`signed_power`).
SIGN_EXP, SIGN_SAT, SIGN_SGN, SIGN_BOUNDARY = 0, 1, 2, 3
SIGN_KINDS = {"exp": SIGN_EXP, "sat": SIGN_SAT, "sgn": SIGN_SGN, "boundary_layer": SIGN_BOUNDARY}


def sign_kind_code(kind: str) -> int:
    """The code of a sign substitute named ``"exp"``, ``"sat"`` or ``"sgn"``."""
    try:
        return SIGN_KINDS[kind]
    except KeyError:
        raise ValueError(f"unknown sign substitute {kind!r} (expected one of {', '.join(SIGN_KINDS)})") from None


@kernel
def sign_substitute(s, kind, b, width):
    """Substitute for sgn(s) (eq. 4.35); ``kind`` a code of :data:`SIGN_KINDS`.

    ``SIGN_EXP``: ``(e^{bs} - 1) / (e^{bs} + 1)``, evaluated as the identical ``tanh(b s / 2)``
    so that large ``|b s|`` cannot overflow (the thesis uses it with b = 100), computed in line
    (:func:`ivdc_bench._kernels.elementary.tanh`);
    ``SIGN_SAT``: s clipped to [-1, 1]; ``SIGN_SGN``: sgn(s);
    ``SIGN_BOUNDARY``: the boundary layer ``sat(s / width)`` [4], ``width`` > 0 in the units of s.
    ``b`` is read by ``SIGN_EXP`` only, ``width`` by ``SIGN_BOUNDARY`` only.
    """
    if kind == SIGN_BOUNDARY:
        return min(max(s / width, -1.0), 1.0)
    if kind == SIGN_EXP:
        return tanh(0.5 * b * s)
    if kind == SIGN_SAT:
        return min(max(s, -1.0), 1.0)
    return (1.0 if s > 0.0 else 0.0) - (1.0 if s < 0.0 else 0.0)


@kernel
def sig(x, power):
    """``|x|^power * sgn(x)``: the odd power of the thesis's footnote to eq. 4.22."""
    return np.abs(x) ** power * np.sign(x)


def linear_slope(width, power):
    """The slope ``width^(power - 1)`` of :func:`signed_power` inside its layer, computed once
    per parameter set (floats or arrays; 0 where ``width`` is 0, where it is not used)."""
    width = np.asarray(width, float)
    with np.errstate(divide="ignore"):
        return np.where(width > 0.0, np.abs(np.where(width > 0.0, width, 1.0)) ** (np.asarray(power, float) - 1.0), 0.0)


@kernel
def signed_power(x, x_abs_pow, kind, width, slope):
    """The odd power ``|x|^p sgn(x)`` of a law, ``x_abs_pow`` = ``|x|^p`` computed by the caller.

    The boundary-layer law (``kind`` :data:`SIGN_BOUNDARY`) makes it linear inside
    ``|x| < width``: ``slope * x`` with ``slope = width^(p - 1)`` (:func:`linear_slope`), so it
    is continuous at the layer's edge and, for p < 1, its gain near x = 0 is bounded by
    ``slope`` instead of growing without bound (a power below one has an infinite slope at
    zero: with any sampling delay the loop then chatters at the amplitude where its gain meets
    the delay, whatever the sign substitute). The thesis's law (other kinds) keeps the pure
    power with the true sign.
    """
    if kind == SIGN_BOUNDARY and abs(x) < width:
        return slope * x
    return x_abs_pow if x > 0.0 else (-x_abs_pow if x < 0.0 else 0.0)


def itsm_power_gain(beta, gamma):
    """The coefficient ``beta / 2^gamma`` of the ITSM surface's power term (eq. 4.16), computed
    once per parameter set (floats or arrays)."""
    return np.asarray(beta, float) / 2.0 ** np.asarray(gamma, float)


@kernel
def itsm_integrand(beta_err, alpha, power_gain, gamma, kind, width, slope):
    """Integrand of the ITSM surface (eq. 4.16): ``alpha/2 e + beta/2^gamma sig(e, gamma)``,
    with ``power_gain`` = beta / 2^gamma (:func:`itsm_power_gain`); ``sig(e, gamma)`` (0 < gamma
    < 1) by :func:`signed_power`, linear inside ``width`` in the boundary-layer law."""
    return 0.5 * alpha * beta_err + power_gain * signed_power(beta_err, abs(beta_err) ** gamma, kind, width, slope)


@kernel
def itsm_surface(beta_err, beta_err_0, integral):
    """ITSM surface ``s = e - e(0) + integral`` (eq. 4.16); ``integral`` of :func:`itsm_integrand`."""
    return beta_err - beta_err_0 + integral


@kernel
def itsm_lateral_force(integrand, yaw_rate, vx, s, mass_kg, alpha, beta, k, f_s):
    """Lateral force command F_y* [N] of the ITSM side-slip law (eq. 4.17).

    ``F_y* = -m v_x (alpha/2 e + beta/2^gamma sig(e,gamma) - r + alpha/2 s
    + beta/sqrt(2) f(s) + k f(s))``: ``integrand`` is the first two terms
    (:func:`itsm_integrand` of the error), ``f_s`` the sign substitute evaluated at s.
    """
    return -mass_kg * vx * (integrand - yaw_rate + 0.5 * alpha * s + beta / math.sqrt(2.0) * f_s + k * f_s)


@kernel
def road_wheel_angle_for_lateral_force(fy, side_slip, yaw_rate, vx, lf, lr, cf, cr):
    """Road-wheel angle [rad] at which the linear bicycle makes lateral force ``fy`` (eq. 4.18).

    ``delta = (F_y + 2 (C_f + C_r) beta - 2 (l_r C_r - l_f C_f) r / v_x) / (2 C_f)``.
    """
    return (fy + 2.0 * (cf + cr) * side_slip - 2.0 * (lr * cr - lf * cf) * yaw_rate / vx) / (2.0 * cf)


@kernel
def road_wheel_angle_for_yaw_moment(mz, side_slip, yaw_rate, vx, lf, lr, cf, cr):
    """Road-wheel angle [rad] at which the linear bicycle makes yaw moment ``mz`` (eq. 4.24).

    ``delta = (M_z - 2 (l_r C_r - l_f C_f) beta + 2 (l_f^2 C_f + l_r^2 C_r) r / v_x) / (2 l_f C_f)``.
    """
    return (mz - 2.0 * (lr * cr - lf * cf) * side_slip
            + 2.0 * (lf * lf * cf + lr * lr * cr) * yaw_rate / vx) / (2.0 * lf * cf)


@kernel
def nftsm_powers(e, e_dot, gamma1, gamma2):
    """The two powers of an NFTSM surface and law: ``(|e|^(gamma1-1), |e_dot|^gamma2)``.

    The others follow from them without another power: ``sig(e, gamma1) = e |e|^(gamma1-1)``,
    ``sig(e_dot, gamma2) = sgn(e_dot) |e_dot|^gamma2`` and ``|e_dot|^(2-gamma2) =
    e_dot^2 / |e_dot|^gamma2`` (NFTSM needs 1 < gamma2 < 2, so it is 0 at e_dot = 0).
    """
    return abs(e) ** (gamma1 - 1.0), abs(e_dot) ** gamma2


@kernel
def nftsm_surface(e, e_dot, alpha, beta, e_pow, e_dot_pow):
    """NFTSM surface ``s = e + alpha sig(e, gamma1) + beta sig(e_dot, gamma2)`` (eqs. 4.22, 4.28);
    ``e_pow``, ``e_dot_pow`` of :func:`nftsm_powers`."""
    return e + alpha * e * e_pow + beta * np.sign(e_dot) * e_dot_pow


@kernel
def nftsm_rate_term(e_dot, e_dot_pow, kind, b, width, slope):
    """The error-rate factor of the NFTSM law, ``|e_dot|^(2-gamma2) f(e_dot)`` (eqs. 4.23, 4.29);
    ``e_dot_pow`` = ``|e_dot|^gamma2`` of :func:`nftsm_powers`, so ``|e_dot|^(2-gamma2) =
    e_dot^2 / e_dot_pow`` (0 at e_dot = 0, since 1 < gamma2 < 2).

    The thesis's law: f the sign substitute of eq. 4.35 (``kind``, ``b``). The boundary-layer
    law: the odd power ``|e_dot|^(2-gamma2) sgn(e_dot)``, linear inside ``|e_dot| < width``
    (:func:`signed_power`; ``slope`` = ``width^(1-gamma2)``).
    """
    e_dot_2mg2 = e_dot * e_dot / e_dot_pow if e_dot_pow > 0.0 else 0.0
    if kind == SIGN_BOUNDARY:
        return signed_power(e_dot, e_dot_2mg2, kind, width, slope)
    return e_dot_2mg2 * sign_substitute(e_dot, kind, b, width)


@kernel
def nftsm_control(s, alpha, beta, gamma1, gamma2, k1, k2, rate_term, f_s, e_pow):
    """NFTSM reaching law, per unit inertia (eqs. 4.23 and 4.29, errata applied).

    ``(1 + alpha gamma1 |e|^(gamma1-1)) / (beta gamma2) |e_dot|^(2-gamma2) f(e_dot)
    + k1 f(s) + k2 s``; ``rate_term`` is ``|e_dot|^(2-gamma2) f(e_dot)``
    (:func:`nftsm_rate_term`), ``f_s`` the sign substitute of s, ``e_pow`` of
    :func:`nftsm_powers`. M_AFS = -I_zz * this (eq. 4.23, yaw angle error e); M_DYC = +I_zz *
    this (eq. 4.29, side-slip error e, whose second derivative has -M/I_zz by eq. 4.25).
    """
    return (1.0 + alpha * gamma1 * e_pow) / (beta * gamma2) * rate_term + k1 * f_s + k2 * s
