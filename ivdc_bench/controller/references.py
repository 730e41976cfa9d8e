"""The IVDC's estimator, targets and stability measure (thesis sections 4.1-4.2, 4.5).

Everything here reads only what a production car measures (handwheel angle, yaw rate,
lateral acceleration, speed) and the controller's own bicycle model; never the plant's truth.
Angles in rad, rates in rad/s, except where the thesis defines a formula in degrees (eq. 4.8).

Scalar kernels (:func:`ivdc_bench._jit.kernel`); for arrays (tables, plots) apply them with
:func:`ivdc_bench._jit.elementwise`.

References
----------
[1] W. Jung, MASc thesis, University of Windsor, 2020, eqs. 4.1-4.8, Fig. 4.5.
[2] R. Rajamani, *Vehicle Dynamics and Control*, 2nd ed., Springer, 2012, s. 8.5 (bounds).
"""

import math

import numpy as np

from .._jit import kernel
from ..units import DEG, G

#: Speed below which the controller's divisions by v_x use this floor [m/s].
V_MIN_MPS = 1.0
#: The friction share of eq. 4.6's yaw-rate bound [-].
YAW_RATE_BOUND_FRICTION_SHARE = 0.85
#: The factor of eq. 4.7's side-slip bound ``atan(0.02 mu g)`` [s^2/m].
SIDE_SLIP_BOUND_FACTOR_S2_M = 0.02
#: The phase-plane constants of eq. 4.8 (beta in deg, beta_dot in deg/s).
STABILITY_B1, STABILITY_B2 = 4.0, 24.0


@kernel
def side_slip_rate_estimate(ay_mps2, yaw_rate_rad_s, vx_mps):
    """Estimated side-slip rate [rad/s]: ``beta_dot = a_y / v_x - r`` (eq. 4.1)."""
    return ay_mps2 / np.maximum(vx_mps, V_MIN_MPS) - yaw_rate_rad_s


@kernel
def side_slip_estimate(side_slip_prev_rad, side_slip_rate_rad_s, dt_s):
    """Side-slip estimate after one ECU period [rad]: the integral of eq. 4.1 by forward Euler
    (eq. 4.2), ``beta = beta_prev + beta_dot dt``."""
    return side_slip_prev_rad + side_slip_rate_rad_s * dt_s


@kernel
def first_order_filter(previous, value, time_constant_s, dt_s):
    """A first-order low-pass filter's next output: ``y + (u - y) dt / (tau + dt)`` (backward
    Euler of ``tau y' = u - y``, stable for any step)."""
    return previous + (value - previous) * dt_s / (time_constant_s + dt_s)


@kernel
def understeer_coefficient(mass_kg, lf_m, lr_m, cf_n_per_rad, cr_n_per_rad):
    """Understeer coefficient [rad*s^2/m] ``k_u = m (l_r C_r - l_f C_f) / (2 L C_f C_r)`` (eq. 4.4).

    C_f and C_r are per tire; the 2 accounts for two tires per axle.
    """
    wheelbase = lf_m + lr_m
    return mass_kg * (lr_m * cr_n_per_rad - lf_m * cf_n_per_rad) / (2.0 * wheelbase * cf_n_per_rad * cr_n_per_rad)


@kernel
def reference_yaw_rate(delta_rad, vx_mps, wheelbase_m, ku):
    """Steady-state yaw rate [rad/s] of a car of understeer gradient ``ku`` [rad s^2/m]:
    ``r = v_x / (L + k_u v_x^2) * delta`` (eq. 4.3; the thesis's ``k_u`` is eq. 4.4's)."""
    return vx_mps / (wheelbase_m + ku * vx_mps * vx_mps) * delta_rad


@kernel
def reference_side_slip(delta_rad, vx_mps, mass_kg, lf_m, lr_m, cr, ku):
    """Steady-state side slip [rad] (eq. 4.5, erratum: it is beta itself, not its rate) of a car
    of understeer gradient ``ku`` [rad s^2/m]:
    ``beta = (l_r - l_f m v_x^2 / (2 C_r L)) / (L + k_u v_x^2) * delta``, i.e. the rear axle's
    kinematics ``beta = (l_r - l_f m v_x^2 / (2 C_r L)) r / v_x`` at the yaw rate of
    :func:`reference_yaw_rate` (the thesis's ``k_u`` is eq. 4.4's)."""
    wheelbase = lf_m + lr_m
    vx2 = vx_mps * vx_mps
    return (lr_m - lf_m * mass_kg * vx2 / (2.0 * cr * wheelbase)) / (wheelbase + ku * vx2) * delta_rad


@kernel
def desired_yaw_rate(delta_rad, vx_mps, mass_kg, lf_m, lr_m, cf, cr):
    """Steady-state bicycle yaw rate [rad/s]: ``r = v_x / (L + k_u v_x^2) * delta`` (eq. 4.3)
    with the bicycle's own ``k_u`` (eq. 4.4)."""
    return reference_yaw_rate(delta_rad, vx_mps, lf_m + lr_m, understeer_coefficient(mass_kg, lf_m, lr_m, cf, cr))


@kernel
def desired_side_slip(delta_rad, vx_mps, mass_kg, lf_m, lr_m, cf, cr):
    """Steady-state bicycle side slip [rad] (eq. 4.5) with the bicycle's own ``k_u`` (eq. 4.4)."""
    return reference_side_slip(delta_rad, vx_mps, mass_kg, lf_m, lr_m, cr,
                               understeer_coefficient(mass_kg, lf_m, lr_m, cf, cr))


@kernel
def yaw_rate_bound(mu, vx_mps):
    """Friction bound of the desired yaw rate [rad/s]: ``0.85 mu g / v_x`` (eq. 4.6)."""
    return YAW_RATE_BOUND_FRICTION_SHARE * mu * G / np.maximum(vx_mps, V_MIN_MPS)


@kernel
def side_slip_bound(mu):
    """Friction bound of the desired side slip [rad]: ``atan(0.02 mu g)`` (eq. 4.7; 10 deg at mu 0.9)."""
    return math.atan(SIDE_SLIP_BOUND_FACTOR_S2_M * mu * G)


@kernel
def bounded(value, bound):
    """``value`` clipped to ``[-bound, bound]`` (the saturation the thesis applies after 4.6-4.7)."""
    return np.minimum(np.maximum(value, -bound), bound)


@kernel
def stability_index(side_slip_rad, side_slip_rate_rad_s):
    """Stability index chi of the beta-beta_dot phase plane (eq. 4.8), clipped to [0, 1].

    ``chi = | beta_dot / 24 + 4 beta / 24 |`` with beta in deg and beta_dot in deg/s, as the
    thesis (after He) defines it; chi < 1 is the stable region. Clipped to [0, 1] as the
    adaptation gain and the variable AFS blend (eq. 5.2) use it.
    """
    chi = np.abs((side_slip_rate_rad_s / DEG) / STABILITY_B2 + STABILITY_B1 * (side_slip_rad / DEG) / STABILITY_B2)
    return np.minimum(chi, 1.0)


def stable_region_boundary(side_slip_rad):
    """The two phase-plane lines chi = 1 [rad/s] for a given side slip [rad] (for plots)."""
    beta_deg = np.asarray(side_slip_rad) / DEG
    return (STABILITY_B2 - STABILITY_B1 * beta_deg) * DEG, (-STABILITY_B2 - STABILITY_B1 * beta_deg) * DEG


@kernel
def adaptation_gain(chi, chi_breakpoints, rho_values):
    """Adaptation gain rho(chi) of Fig. 4.5: piecewise linear through the breakpoints [-].

    ``chi`` a float; ``chi_breakpoints`` increasing, ``rho_values`` the same length (arrays);
    held constant beyond the first and last breakpoints. The thesis gives rho only as a
    figure, so the breakpoints are configuration (our reading of Fig. 4.5 by default); rho = 1
    puts the whole corrective moment on the AFS, rho = 0 on the DYC (eq. 4.34).
    """
    n = chi_breakpoints.shape[0]
    if chi <= chi_breakpoints[0]:
        return rho_values[0]
    for k in range(1, n):
        if chi <= chi_breakpoints[k]:
            x0, x1 = chi_breakpoints[k - 1], chi_breakpoints[k]
            return rho_values[k - 1] + (rho_values[k] - rho_values[k - 1]) * (chi - x0) / (x1 - x0)
    return rho_values[n - 1]
