"""Tire model: Pacejka Magic Formula with load sensitivity and combined slip.

Sign convention (ISO 8855, as CarSim and thesis eq. 3.3): the slip angle of a wheel is
``alpha = atan(v_lat / |v_long|)`` of its contact-point velocity in the wheel frame, and the
lateral force opposes it, ``Fy = -MF(alpha)``, so in the linear range ``Fy = -C_alpha * alpha``
(thesis eqs. 3.3, 4.9, 4.10). The slip ratio is ``kappa = (omega*R - v_long) / |v_long|``;
``Fx > 0`` drives the wheel forward.

Pure functions on numpy arrays; every argument broadcasts. Units in brackets.

References
----------
[1] H. B. Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., Butterworth-Heinemann, 2012,
    ch. 4 (Magic Formula, eq. 4.49; load-dependent cornering stiffness, eq. 4.E25).
[2] W. Jung, *Development of an Electronic Stability Control for Improved Vehicle Handling
    using Co-Simulation*, MASc thesis, University of Windsor, 2020, Table 3.1, eq. 3.3.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq


class TireParams(NamedTuple):
    """Parameters of one tire (all four tires share them).

    nominal_load_n : Fz0 [N]
    p_ky1 : cornering stiffness per nominal load [1/rad]
    p_ky2 : load at which the cornering stiffness peaks, in units of Fz0 [-]
    c_y, e_y : lateral shape and curvature factors [-]
    p_kx1 : longitudinal slip stiffness per load [-] (dFx/dkappa = p_kx1 * Fz)
    c_x, e_x : longitudinal shape and curvature factors [-]
    load_sensitivity : peak friction change per Fz0 of extra load [-]
    peak_friction_scale : tire peak friction = road mu * this [-]
    u_peak_y, u_peak_x : B*slip at the peak of the pure-slip curves [-], derived from (C, E)
        by :func:`peak_argument`; they do not depend on load, so they are computed once.
    """

    nominal_load_n: float
    p_ky1: float
    p_ky2: float
    c_y: float
    e_y: float
    p_kx1: float
    c_x: float
    e_x: float
    load_sensitivity: float
    peak_friction_scale: float
    u_peak_y: float
    u_peak_x: float


def peak_argument(c: float, e: float) -> float:
    """B*x at which ``sin(C*atan(Bx - E*(Bx - atan(Bx))))`` peaks [-].

    The peak is where ``C*atan(phi) = pi/2``, i.e. ``phi = tan(pi/(2C))``; solve
    ``u - E*(u - atan(u)) = phi`` for ``u = B*x`` (Pacejka [1] eq. 4.49). Valid for 1 < C < 2,
    E <= 1.
    """
    phi = np.tan(np.pi / (2.0 * c))
    return float(brentq(lambda u: u - e * (u - np.arctan(u)) - phi, 1e-9, 1e3))


def make_tire_params(
    nominal_load_n,
    cornering_stiffness_per_load,
    cornering_stiffness_load_shape,
    lateral_shape_c,
    lateral_curvature_e,
    longitudinal_slip_stiffness_per_load,
    longitudinal_shape_c,
    longitudinal_curvature_e,
    load_sensitivity,
    peak_friction_scale,
) -> TireParams:
    """Build :class:`TireParams` from the vehicle config's ``tire`` section (same names)."""
    return TireParams(
        float(nominal_load_n),
        float(cornering_stiffness_per_load),
        float(cornering_stiffness_load_shape),
        float(lateral_shape_c),
        float(lateral_curvature_e),
        float(longitudinal_slip_stiffness_per_load),
        float(longitudinal_shape_c),
        float(longitudinal_curvature_e),
        float(load_sensitivity),
        float(peak_friction_scale),
        peak_argument(lateral_shape_c, lateral_curvature_e),
        peak_argument(longitudinal_shape_c, longitudinal_curvature_e),
    )


def magic_formula(x, b, c, d, e):
    """Pacejka's Magic Formula ``D sin(C atan(Bx - E(Bx - atan Bx)))`` ([1] eq. 4.49)."""
    bx = b * x
    return d * np.sin(c * np.arctan(bx - e * (bx - np.arctan(bx))))


def cornering_stiffness(fz_n, p: TireParams):
    """Cornering stiffness of one tire [N/rad] at vertical load ``fz_n`` [N].

    ``K_y = p_Ky1 * Fz0 * sin(2 atan(Fz / (p_Ky2 Fz0)))`` ([1] eq. 4.E25, camber terms
    dropped), evaluated as the identical ``p_Ky1 Fz0 * 2u / (1 + u^2)`` with
    ``u = Fz / (p_Ky2 Fz0)`` (``sin(2 atan u) = 2u / (1 + u^2)``: no transcendental call in the
    per-step hot path). With the default vehicle it is 40 kN/rad at Fz0, the C_f = C_r of
    Table 3.1.
    """
    u = np.maximum(fz_n, 0.0) / (p.p_ky2 * p.nominal_load_n)
    return p.p_ky1 * p.nominal_load_n * (2.0 * u / (1.0 + u * u))


def peak_friction(fz_n, mu_road, p: TireParams):
    """Peak friction coefficient of one tire [-]: road mu, scaled, falling with load.

    ``mu = mu_road * scale * (1 + load_sensitivity * (Fz - Fz0) / Fz0)`` ([1] eq. 4.E13 form).
    """
    dfz = (np.maximum(fz_n, 0.0) - p.nominal_load_n) / p.nominal_load_n
    return mu_road * p.peak_friction_scale * np.maximum(1.0 + p.load_sensitivity * dfz, 0.05)


def tire_forces(kappa, alpha_rad, fz_n, mu_road, p: TireParams):
    """Longitudinal and lateral force of one tire [N] under combined slip.

    Parameters
    ----------
    kappa : slip ratio [-]
    alpha_rad : slip angle [rad] (see the module's sign convention)
    fz_n : vertical load [N] (negative = wheel lifted, treated as 0)
    mu_road : road friction coefficient [-]
    p : :class:`TireParams`

    Returns
    -------
    fx_n, fy_n : forces in the wheel frame [N]; ``fy_n = -C_alpha*alpha`` for small slip.

    Combined slip by normalised slips: with the pure-slip peak slips ``kappa_m`` and
    ``alpha_m``, ``s = hypot(kappa/kappa_m, alpha/alpha_m)``; each force is its pure-slip
    curve evaluated at ``s`` times its share ``(slip/slip_m)/s``. The resultant stays inside
    the friction ellipse and each force keeps its linear slope at small slip.
    """
    fz = np.maximum(fz_n, 0.0)
    mu = peak_friction(fz, mu_road, p)
    d = mu * fz
    d_safe = np.maximum(d, 1e-6)
    k_y = np.maximum(cornering_stiffness(fz, p), 1e-6)
    k_x = np.maximum(p.p_kx1 * fz, 1e-6)
    b_y = k_y / (p.c_y * d_safe)
    b_x = k_x / (p.c_x * d_safe)
    alpha_m = p.u_peak_y / b_y
    kappa_m = p.u_peak_x / b_x
    sx = kappa / kappa_m
    sy = alpha_rad / alpha_m
    s = np.sqrt(sx * sx + sy * sy)
    small = s < 1e-9
    s_safe = np.where(small, 1.0, s)
    # Pure-slip curve at the combined slip, per unit normalised slip; linear limit for s -> 0.
    fx_per_s = np.where(small, k_x * kappa_m, magic_formula(s_safe * kappa_m, b_x, p.c_x, d, p.e_x) / s_safe)
    fy_per_s = np.where(small, k_y * alpha_m, magic_formula(s_safe * alpha_m, b_y, p.c_y, d, p.e_y) / s_safe)
    return fx_per_s * sx, -fy_per_s * sy


def longitudinal_slip_stiffness(fz_n, p: TireParams):
    """Initial slope dFx/dkappa of one tire [N] (the upper bound of the true slope)."""
    return p.p_kx1 * np.maximum(fz_n, 0.0)
