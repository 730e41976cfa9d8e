"""The IVDC's estimator, targets and stability measure (thesis sections 4.1-4.2, 4.5).

Everything here reads only what a production car measures (handwheel angle, yaw rate,
lateral acceleration, speed) and the controller's own bicycle model; never the plant's truth.
Angles in rad, rates in rad/s, except where the thesis defines a formula in degrees (eq. 4.8).

Scalar kernels (:func:`ivdc_bench._kernels.jit.kernel`); for arrays (tables, plots) apply them with
:func:`ivdc_bench._kernels.jit.elementwise`.

References
----------
[1] W. Jung, MASc thesis, University of Windsor, 2020, eqs. 4.1-4.8, Fig. 4.5.
[2] R. Rajamani, *Vehicle Dynamics and Control*, 2nd ed., Springer, 2012, s. 8.5 (bounds).
"""

import math

import numpy as np

from .._kernels.jit import kernel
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
def roll_angle_estimate(ay_sensor_mps2, roll_gradient_rad_per_mps2):
    """Quasi-static roll angle [rad] from the body-fixed lateral accelerometer and the roll
    gradient ``R`` [rad per m/s^2]: the sensor reads ``a cos(phi) + g sin(phi)``, about ``a + g phi``
    with ``phi = R a``, so ``phi = R a_s / (1 + g R)``. (It reads the specific force, so on a bank
    too the body's roll relative to the road.)"""
    return roll_gradient_rad_per_mps2 * ay_sensor_mps2 / (1.0 + G * roll_gradient_rad_per_mps2)


@kernel
def roll_compensated_ay(ay_sensor_mps2, roll_rad):
    """The lateral acceleration in the road plane [m/s^2] from the rolled accelerometer:
    ``(a_s - g sin(phi)) / cos(phi)`` (the gravity the roll tilts into the sensor removed)."""
    return (ay_sensor_mps2 - G * math.sin(roll_rad)) / math.cos(roll_rad)


@kernel
def steady_state_side_slip(yaw_rate_rad_s, vx_mps, ay_mps2, mass_kg, lf_m, lr_m, cr):
    """Steady-state side slip of the linear bicycle [rad]: the rear axle's kinematics,
    ``beta = l_r r / v_x + alpha_r``, with the rear slip ``alpha_r = -m l_f a_y / (2 C_r L)`` that
    carries the rear axle's share ``l_f / L`` of the lateral tire force ``m a_y`` (C_r per tire).
    At ``a_y = v_x r`` (a level road) it is ``beta = (l_r - l_f m v_x^2 / (2 C_r L)) r / v_x``:
    at the desired yaw rate, eq. 4.5. The estimator's model-based side slip takes the measured
    yaw rate and lateral acceleration (on a bank the tires carry gravity's share too)."""
    return lr_m * yaw_rate_rad_s / vx_mps - lf_m * mass_kg * ay_mps2 / (2.0 * cr * (lf_m + lr_m))


@kernel
def complementary_side_slip(side_slip_prev_rad, kinematic_rate_rad_s, model_side_slip_rad, time_constant_s, dt_s):
    """One ECU period of the complementary filter [rad]: ``beta' = beta_dot_kin + (beta_model - beta) / tau``,
    backward Euler (stable for any period), ``beta = (beta_prev + dt beta_dot_kin + (dt / tau)
    beta_model) / (1 + dt / tau)``. The kinematic rate passes above ``1 / tau`` (its integral, high
    pass), the model's side slip below it (low pass); a constant bias b of the rate leaves the
    steady error ``tau b``."""
    k = dt_s / time_constant_s
    return (side_slip_prev_rad + dt_s * kinematic_rate_rad_s + k * model_side_slip_rad) / (1.0 + k)


#: The least weight of the model in the complementary filter (:func:`estimator_time_constant`):
#: however fast the side slip moves, the filter's time constant stays below 20 tau.
MODEL_MIN_WEIGHT = 0.05


@kernel
def estimator_time_constant(time_constant_s, kinematic_rate_rad_s, transient_rate_rad_s):
    """The complementary filter's time constant this period [s]: ``tau / w`` with the model's
    weight ``w = 1 / (1 + (beta_dot_kin / beta_dot_0)^2)``, at least :data:`MODEL_MIN_WEIGHT`.
    While the side slip moves fast (a sine with dwell, a spin: ``|beta_dot_kin|`` well above
    ``beta_dot_0``) the kinematic integral carries the estimate, whose error grows only with
    the time; while it is steady (a long turn, a bank: a bias of a few deg/s at most) the model
    bounds it. ``transient_rate_rad_s`` inf: a fixed ``tau``."""
    x = kinematic_rate_rad_s / transient_rate_rad_s
    return time_constant_s / max(1.0 / (1.0 + x * x), MODEL_MIN_WEIGHT)


@kernel
def side_slip_estimator(side_slip_prev_rad, ay_sensor_mps2, yaw_rate_rad_s, vx_mps, dt_s, complementary,
                        time_constant_s, transient_rate_rad_s, roll_gradient_rad_per_mps2, mass_kg, lf_m, lr_m, cr):
    """The ECU's side slip and side-slip rate after one period, ``(beta, beta_dot)`` [rad, rad/s].

    ``complementary`` False: the thesis's estimator, the pure integral of eq. 4.1 (eq. 4.2) with
    the roll-tilted accelerometer as it reads. True: the bounded estimator: the kinematic rate of
    eq. 4.1 with the accelerometer roll-compensated (:func:`roll_angle_estimate`,
    :func:`roll_compensated_ay`), blended with the steady-state bicycle's side slip at the
    measured yaw rate and lateral acceleration (:func:`steady_state_side_slip`) by the
    complementary filter (:func:`complementary_side_slip`) of time constant
    :func:`estimator_time_constant`. Its rate is the roll-compensated kinematic rate (the
    filter's correction term is a drift correction, not a rate)."""
    vx = max(vx_mps, V_MIN_MPS)
    if not complementary:
        rate = side_slip_rate_estimate(ay_sensor_mps2, yaw_rate_rad_s, vx)
        return side_slip_estimate(side_slip_prev_rad, rate, dt_s), rate
    ay = roll_compensated_ay(ay_sensor_mps2, roll_angle_estimate(ay_sensor_mps2, roll_gradient_rad_per_mps2))
    rate = side_slip_rate_estimate(ay, yaw_rate_rad_s, vx)
    model = steady_state_side_slip(yaw_rate_rad_s, vx, ay, mass_kg, lf_m, lr_m, cr)
    tau = estimator_time_constant(time_constant_s, rate, transient_rate_rad_s)
    return complementary_side_slip(side_slip_prev_rad, rate, model, tau, dt_s), rate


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
    :func:`reference_yaw_rate` (:func:`steady_state_side_slip`; the thesis's ``k_u`` is eq. 4.4's)."""
    r = reference_yaw_rate(delta_rad, vx_mps, lf_m + lr_m, ku)
    return steady_state_side_slip(r, vx_mps, vx_mps * r, mass_kg, lf_m, lr_m, cr)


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
