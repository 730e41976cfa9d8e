"""The integrated vehicle dynamics controller: its parameters and one ECU step of one run.

Wires the pieces of thesis chapter 4 in the order of its block diagram (Fig. 4.7):
measurements -> road-wheel estimate (Fig. 3.4) -> side-slip estimator (4.1-4.2) -> targets
(4.3-4.7) -> stability index (4.8) and adaptation gain (Fig. 4.5) -> AFS (ITSM side slip
4.16-4.18, NFTSM yaw 4.22-4.24, blend 4.36 or 5.2) and DYC (NFTSM side slip 4.28-4.29,
threshold, wheel selection 4.30-4.33), integrated by 4.34.

The controller sees only what a car measures. Its outputs are commands; whether they act on
the plant is the simulation's business (``actuate_afs`` / ``actuate_dyc`` per run, false in
"observe only" runs, which still compute everything as the thesis's reference rows do).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._kernels.jit import elementwise, kernel, plain
from .._kernels.records import memoised, record_array
from ..units import DEG, G
from . import references as ref
from . import sliding_mode as smc
from .brake_allocation import AS_CHOSEN, CLIPPED, FRONT_LEVERS, WHEEL_SELECTIONS, brake_torques


class ControllerParams(NamedTuple):
    """Controller parameters, SI. Per-run fields are ``(n,)`` arrays.

    The ``model_*`` fields are the controller's own bicycle model (Appendix A), not the plant.
    """

    model_mass_kg: float
    model_lf_m: float
    model_lr_m: float
    model_track_m: float
    model_yaw_inertia_kgm2: float
    model_wheel_radius_m: float
    model_cf_n_per_rad: float
    model_cr_n_per_rad: float
    model_steering_ratio: float
    # AFS yaw NFTSM (4.22-4.23)
    yaw_alpha: float
    yaw_beta: float
    yaw_gamma1: float
    yaw_gamma2: float
    yaw_k1: float
    yaw_k2: float
    # AFS side-slip ITSM (4.16-4.17)
    ss_alpha: float
    ss_beta: float
    ss_gamma: float
    ss_k: float
    # DYC side-slip NFTSM (4.28-4.29)
    dyc_alpha: float
    dyc_beta: float
    dyc_gamma1: float
    dyc_gamma2: float
    dyc_k1: float
    dyc_k2: float
    weight_yaw: float            # w1 (4.36)
    weight_side_slip: float      # w2
    variable_distribution: bool  # True: eq. 5.2, w = (1 - chi, chi)
    sign_kind: str
    sign_b: float
    dyc_threshold_rad_s: float
    max_brake_torque_nm: float
    rho_chi: tuple
    rho_values: tuple
    rho_override: np.ndarray     # (n,) nan = use rho(chi)
    zero_side_slip_target: bool
    mu_estimate: np.ndarray      # (n,) the friction the ECU assumes (bounds 4.6-4.7)
    wheel_selection: str = "moment_sign"   # brake_allocation.WHEEL_SELECTIONS
    front_lever: str = "corrected"         # brake_allocation.FRONT_LEVERS
    afs_deadband_rad_s: float = 0.0        # the AFS acts only while |r - r_des| exceeds it
    afs_engagement_ramp_rad_s: float = 0.0  # width of the AFS's fade in and out at its deadband's edges (0: a switch)
    anti_windup: bool = True               # hold the integrators while an actuator saturates or the AFS is idle
    yaw_rate_target_filter_s: float = 0.0  # time constant of a first-order filter on r_des (0: none)
    side_slip_target_filter_s: float = 0.0  # time constant of a first-order filter on beta_des (0: none)
    afs_residual_to_dyc: bool = False      # the brakes take the yaw moment a saturated AFS cannot make
    afs_max_angle_rad: float = np.inf      # the AFS actuator's angle authority, as the ECU knows it
    afs_max_rate_rad_s: float = np.inf     # the AFS actuator's rate authority, as the ECU knows it
    reference_understeer_rad_per_mps2: float = np.nan   # the reference's k_u (eqs. 4.3, 4.5); nan = eq. 4.4's
    side_slip_complementary: bool = False  # the bounded estimator (references.side_slip_estimator); False: eq. 4.2
    side_slip_time_constant_s: float = 0.4  # its complementary filter's time constant
    side_slip_transient_rate_rad_s: float = np.inf  # the side-slip rate at which the model's weight halves
    roll_gradient_rad_per_mps2: float = 0.0  # its roll compensation's roll gradient
    stability_index_filter_s: float = 0.0  # time constant of a first-order filter on chi (0: none)
    dyc_engagement_ramp_rad_s: float = 0.0  # width of the DYC's fade-in past its threshold (0: a switch)
    # Widths of the boundary-layer law (sign_kind "boundary_layer"; sliding_mode.SIGN_BOUNDARY), SI:
    bl_yaw_rate_rad_s: float = 0.0         # AFS yaw NFTSM: the yaw-rate error's rate term (4.23)
    bl_yaw_surface_rad: float = 0.0        # AFS yaw NFTSM: f(s_psi) (4.23)
    bl_side_slip_rad: float = 0.0          # AFS ITSM: sig(beta_err, gamma) (4.16-4.17)
    bl_side_slip_surface_rad: float = 0.0  # AFS ITSM: f(s_beta1) (4.17)
    bl_dyc_rate_rad_s: float = 0.0         # DYC NFTSM: the side-slip rate error's rate term (4.29)
    bl_dyc_surface_rad: float = 0.0        # DYC NFTSM: f(s_beta2) (4.29)


#: Fields of the controller record (:func:`record`), SI; the gains keep the config's names.
GAIN_FIELDS = ("yaw_alpha", "yaw_beta", "yaw_gamma1", "yaw_gamma2", "yaw_k1", "yaw_k2",
               "ss_alpha", "ss_beta", "ss_gamma", "ss_k",
               "dyc_alpha", "dyc_beta", "dyc_gamma1", "dyc_gamma2", "dyc_k1", "dyc_k2")


#: The boundary-layer widths of :class:`ControllerParams` (record fields of the same names, SI).
BOUNDARY_FIELDS = ("bl_yaw_rate_rad_s", "bl_yaw_surface_rad", "bl_side_slip_rad", "bl_side_slip_surface_rad",
                   "bl_dyc_rate_rad_s", "bl_dyc_surface_rad")


def record(p: ControllerParams, n: int) -> np.recarray:
    """The ``(n,)`` parameter record of the ECU (fields: :func:`_record`); the part that does not
    depend on the per-run ``mu_estimate`` and ``rho_override`` is built once per parameter set."""
    rec = _fixed_record(p._replace(mu_estimate=0.9, rho_override=0.0), n)
    rec["rho_override"] = p.rho_override
    rec["mu_estimate"] = p.mu_estimate
    rec["side_slip_bound_rad"] = elementwise(plain(ref.side_slip_bound), p.mu_estimate)
    return rec


@memoised
def _fixed_record(p: ControllerParams, n: int) -> np.recarray:
    return _record(p, n)


def _record(p: ControllerParams, n: int) -> np.recarray:
    """The ``(n,)`` parameter record of the ECU.

    Model fields (``mass_kg``, ``lf_m``, ``lr_m``, ``half_track_m``, ``yaw_inertia_kgm2``,
    ``wheel_radius_m``, ``cf_n_per_rad``, ``cr_n_per_rad``, ``steering_ratio``), the gains
    (:data:`GAIN_FIELDS`) and ``ss_power_gain``
    (:func:`~ivdc_bench.controller.sliding_mode.itsm_power_gain`), the blend (``weight_yaw``, ``weight_side_slip``,
    ``variable_distribution`` 0/1), ``sign_kind`` (a code of
    :data:`ivdc_bench.controller.sliding_mode.SIGN_KINDS`), ``sign_b``, ``dyc_threshold_rad_s``,
    ``max_brake_torque_nm``, ``rho_override`` (nan: rho(chi)), ``zero_side_slip_target`` 0/1,
    ``mu_estimate`` and the bound it gives, ``side_slip_bound_rad`` (eq. 4.7, computed once);
    the variants ``wheel_selection`` and ``front_lever`` (codes of
    :mod:`ivdc_bench.controller.brake_allocation`), ``afs_deadband_rad_s``, ``anti_windup`` 0/1,
    ``yaw_rate_target_filter_s``, the AFS authority as the ECU knows it, ``afs_max_angle_rad``
    and ``afs_max_rate_rad_s``, and ``reference_understeer_rad_per_mps2``, the understeer gradient
    k_u of the reference (eqs. 4.3, 4.5): the parameters' value, or eq. 4.4's of the bicycle model;
    the side-slip estimator's ``side_slip_complementary`` 0/1, ``side_slip_time_constant_s``,
    ``side_slip_transient_rate_rad_s`` and ``roll_gradient_rad_per_mps2``
    (:func:`ivdc_bench.controller.references.side_slip_estimator`).
    The boundary-layer widths (:data:`BOUNDARY_FIELDS`) and the slopes of the linear parts of the
    odd powers inside them (``bl_yaw_rate_slope``, ``bl_side_slip_slope``, ``bl_dyc_rate_slope``;
    :func:`~ivdc_bench.controller.sliding_mode.linear_slope`), ``stability_index_filter_s`` and
    ``dyc_engagement_ramp_rad_s``.
    """
    fields = {
        "mass_kg": p.model_mass_kg, "lf_m": p.model_lf_m, "lr_m": p.model_lr_m,
        "half_track_m": 0.5 * np.asarray(p.model_track_m, float), "yaw_inertia_kgm2": p.model_yaw_inertia_kgm2,
        "wheel_radius_m": p.model_wheel_radius_m, "cf_n_per_rad": p.model_cf_n_per_rad,
        "cr_n_per_rad": p.model_cr_n_per_rad, "steering_ratio": p.model_steering_ratio,
        **{name: getattr(p, name) for name in GAIN_FIELDS},
        "ss_power_gain": smc.itsm_power_gain(p.ss_beta, p.ss_gamma),
        "weight_yaw": p.weight_yaw, "weight_side_slip": p.weight_side_slip,
        "variable_distribution": float(p.variable_distribution), "sign_kind": float(smc.sign_kind_code(p.sign_kind)),
        "sign_b": p.sign_b, "dyc_threshold_rad_s": p.dyc_threshold_rad_s, "max_brake_torque_nm": p.max_brake_torque_nm,
        "rho_override": p.rho_override, "zero_side_slip_target": float(p.zero_side_slip_target),
        "wheel_selection": float(WHEEL_SELECTIONS[p.wheel_selection]),
        "front_lever": float(FRONT_LEVERS[p.front_lever]),
        "afs_deadband_rad_s": p.afs_deadband_rad_s, "anti_windup": float(p.anti_windup),
        "afs_engagement_ramp_rad_s": p.afs_engagement_ramp_rad_s,
        "yaw_rate_target_filter_s": p.yaw_rate_target_filter_s, "afs_residual_to_dyc": float(p.afs_residual_to_dyc),
        "side_slip_target_filter_s": p.side_slip_target_filter_s,
        "afs_max_angle_rad": p.afs_max_angle_rad, "afs_max_rate_rad_s": p.afs_max_rate_rad_s,
        "reference_understeer_rad_per_mps2": _reference_ku(p),
        "side_slip_complementary": float(p.side_slip_complementary),
        "side_slip_time_constant_s": p.side_slip_time_constant_s,
        "side_slip_transient_rate_rad_s": p.side_slip_transient_rate_rad_s,
        "roll_gradient_rad_per_mps2": p.roll_gradient_rad_per_mps2,
        "stability_index_filter_s": p.stability_index_filter_s,
        "dyc_engagement_ramp_rad_s": p.dyc_engagement_ramp_rad_s,
        **{f"{name}": getattr(p, name) for name in BOUNDARY_FIELDS},
        "bl_yaw_rate_slope": smc.linear_slope(p.bl_yaw_rate_rad_s, 2.0 - p.yaw_gamma2),
        "bl_side_slip_slope": smc.linear_slope(p.bl_side_slip_rad, p.ss_gamma),
        "bl_dyc_rate_slope": smc.linear_slope(p.bl_dyc_rate_rad_s, 2.0 - p.dyc_gamma2),
        "mu_estimate": p.mu_estimate, "side_slip_bound_rad": elementwise(plain(ref.side_slip_bound), p.mu_estimate),
    }
    return record_array(fields, n)


def _reference_ku(p: ControllerParams):
    """The reference's understeer gradient [rad s^2/m]: ``p.reference_understeer_rad_per_mps2``, or
    where it is nan the bicycle model's eq. 4.4."""
    ku = np.asarray(p.reference_understeer_rad_per_mps2, float)
    bicycle = elementwise(plain(ref.understeer_coefficient), p.model_mass_kg, p.model_lf_m, p.model_lr_m,
                          p.model_cf_n_per_rad, p.model_cr_n_per_rad)
    return np.where(np.isnan(ku), bicycle, ku)


# The ECU's memory (a (N_MEMORY,) array per run).
(M_BETA_EST, M_YAW_ANGLE_ERR, M_ITSM, M_BETA_DES_PREV, M_CORRECTION_PREV, M_R_DES_FILTERED, M_BRAKES_SHORT,
 M_CHI_FILTERED, N_MEMORY) = range(9)
"""side-slip estimate (eq. 4.2), yaw-angle error (integral of eq. 4.21), the integral of
eq. 4.16, the previous desired side slip (for its rate), the last applied AFS correction
(written by the loop), the filtered desired yaw rate, 1 when the last brake allocation did not
deliver its moment (at the torque cap, or clipped by its guard), the filtered stability index."""

#: The AFS counts as saturated when its command exceeds its angle authority, or the applied
#: correction lags the command by more than one period's rate step, by more than this [rad].
AFS_SATURATION_RAD = 1e-6

# The ECU's outputs (a (N_OUTPUTS,) array per run): commands, then internal signals.
(O_AFS, O_BRAKE) = (0, 1)        # AFS correction command [rad]; brake commands LF..RR [N m] (4)
(O_R_DES, O_BETA_DES, O_BETA_EST, O_BETA_RATE_EST, O_CHI, O_RHO, O_S_YAW, O_S_B1, O_S_B2,
 O_M_AFS, O_M_DYC, O_DELTA_YAW, O_DELTA_B, O_DYC_ACTIVE, O_BRAKE_REALLOCATED, N_OUTPUTS) = range(5, 21)


@kernel
def afs_share(m_afs_nm, rho):
    """The AFS's share of its corrective yaw moment, ``M_AFS* = rho M_AFS`` (eq. 4.34, Fig. B.5)."""
    return rho * m_afs_nm


@kernel
def dyc_share(m_dyc_nm, rho):
    """The brakes' share of the DYC's corrective yaw moment, ``M_DYC* = (1 - rho) M_DYC`` (eq. 4.34)."""
    return (1.0 - rho) * m_dyc_nm


@kernel
def afs_residual_moment(shortfall_rad, lf_m, cf_n_per_rad):
    """The yaw moment a saturated AFS falls short of [N m]: its unapplied road-wheel correction
    through the front axle of the linear bicycle, ``2 l_f C_f (delta_cmd - delta_applied)`` (the
    steer term of eq. 4.24). Not in the thesis: the allocation the bench adds so the brakes take
    over the yaw moment the steering cannot make."""
    return 2.0 * lf_m * cf_n_per_rad * shortfall_rad


@kernel
def afs_engagement(oversteer_rad_s, deadband_rad_s, ramp_rad_s):
    """How much of its correction the AFS applies, in [0, 1] (not in the thesis: the bench's
    understeer deadband). ``oversteer_rad_s`` is ``|r| - |r_des|``. The AFS corrects oversteer,
    and understeer only beyond ``deadband_rad_s``: the linear range of an understeering car is
    left to the driver (and A, measured with the controller on, is the car's). With
    ``ramp_rad_s`` > 0 it fades in over the first ``ramp_rad_s`` of oversteer and over the
    ``ramp_rad_s`` past the deadband, so its command is continuous in the yaw-rate error
    (a switch chatters at ``|r| = |r_des|``); with 0 it switches."""
    if oversteer_rad_s > 0.0:
        return 1.0 if ramp_rad_s <= 0.0 else min(1.0, oversteer_rad_s / ramp_rad_s)
    beyond = -oversteer_rad_s - deadband_rad_s
    if beyond <= 0.0:
        return 0.0
    return 1.0 if ramp_rad_s <= 0.0 else min(1.0, beyond / ramp_rad_s)


@kernel
def dyc_engagement(oversteer_rad_s, threshold_rad_s, ramp_rad_s):
    """How much of its yaw moment the DYC applies, in [0, 1]: 0 while ``| |r| - |r_des| |``
    (``oversteer_rad_s``'s magnitude) is within the threshold of section 4.4.2, then 1 (the
    thesis's switch, ``ramp_rad_s`` = 0), or fading in over the ``ramp_rad_s`` past the threshold
    (not in the thesis: the bench's boundary layer on the switch, so the brake command is
    continuous in the yaw-rate error and does not chatter at the threshold)."""
    beyond = abs(oversteer_rad_s) - threshold_rad_s
    if beyond <= 0.0:
        return 0.0
    return 1.0 if ramp_rad_s <= 0.0 else min(1.0, beyond / ramp_rad_s)


@kernel
def afs_blend(delta_yaw_rad, delta_side_slip_rad, chi, variable, weight_yaw, weight_side_slip):
    """The AFS's road-wheel angle from its two laws [rad]: fixed weights ``w1 delta_psi + w2
    delta_beta`` (eq. 4.36) or, with ``variable``, by the stability index ``(1 - chi)
    delta_psi + chi delta_beta`` (eq. 5.2)."""
    if variable:
        return (1.0 - chi) * delta_yaw_rad + chi * delta_side_slip_rad
    return weight_yaw * delta_yaw_rad + weight_side_slip * delta_side_slip_rad


@kernel
def controller_step(mem, handwheel_rad, yaw_rate_rad_s, ay_mps2, vx_mps, dt_s, c, rho_chi, rho_values, out,
                    afs_acts, afs_due, dyc_acts, record_due):
    """Advance the ECU of one run by one period ``dt_s`` [s]: the wiring of chapter 4's kernels.

    Reads what a car measures (handwheel angle, yaw rate, lateral acceleration, speed) and
    the controller record ``c`` (:func:`record`); advances the memory ``mem`` in place and
    writes the commands and internal signals into ``out`` (indices ``O_*``).

    Only what is observable is evaluated: the AFS laws when ``afs_due`` (the AFS acts, or an
    output is recorded before the next period), the DYC law when it acts above its threshold
    or ``record_due``. Outputs not evaluated keep their last values: they act on nothing and
    are not recorded.

    Beyond the thesis (config, stated in the report): an optional first-order filter on the
    desired yaw rate; an AFS deadband for understeer (no correction while the car turns less
    than the target, ``|r| < |r_des|``, by less than the deadband: the linear range of an
    understeering car is left to the driver, while any oversteer is corrected); anti-windup
    (below); and while the AFS is saturated in angle, the yaw moment it cannot make
    (:func:`afs_residual_moment`) is added to the DYC's moment (``afs_residual_to_dyc``).

    Anti-windup (``anti_windup``): the AFS laws' integrators, the yaw-angle error and the ITSM
    integral, hold their values this period when any of these holds (each judged on what the
    ECU knows at the start of the period; ``u`` the last command ``out[O_AFS]``, ``u_lim`` it
    clipped to ``+-afs_max_angle_rad``, ``a`` the applied correction ``mem[M_CORRECTION_PREV]``,
    ``eps`` = :data:`AFS_SATURATION_RAD`):

    * the AFS acts and is **angle-saturated**: ``|u - u_lim| > eps``;
    * the AFS acts and is **rate-limited**: the applied correction cannot reach the command
      within one period's rate step, ``|u_lim - a| > afs_max_rate_rad_s * dt_s + eps``;
    * the DYC acts and its **brakes fell short** at the last period: the allocation's torque for
      the requested moment exceeded ``max_brake_torque_nm`` (the moment was not delivered), or
      its guard braked nothing (``mem[M_BRAKES_SHORT]``);
    * the AFS is idle in its deadband (engagement 0).
    """
    vx = max(vx_mps, ref.V_MIN_MPS)
    r = yaw_rate_rad_s
    m, lf, lr, cf, cr = c.mass_kg, c.lf_m, c.lr_m, c.cf_n_per_rad, c.cr_n_per_rad
    ku = c.reference_understeer_rad_per_mps2
    kind = int(c.sign_kind)

    delta_est = handwheel_rad / c.steering_ratio                     # Fig. 3.4
    beta, beta_dot = ref.side_slip_estimator(mem[M_BETA_EST], ay_mps2, r, vx, dt_s, c.side_slip_complementary != 0.0,
                                             c.side_slip_time_constant_s, c.side_slip_transient_rate_rad_s,
                                             c.roll_gradient_rad_per_mps2, m, lf, lr, cr)
    r_des = ref.bounded(ref.reference_yaw_rate(delta_est, vx, lf + lr, ku), ref.yaw_rate_bound(c.mu_estimate, vx))
    if c.yaw_rate_target_filter_s > 0.0:
        r_des = ref.first_order_filter(mem[M_R_DES_FILTERED], r_des, c.yaw_rate_target_filter_s, dt_s)
    mem[M_R_DES_FILTERED] = r_des
    if c.zero_side_slip_target != 0.0:
        beta_des = 0.0                                               # section 5.2, case 2
    else:
        beta_des = ref.bounded(ref.reference_side_slip(delta_est, vx, m, lf, lr, cr, ku), c.side_slip_bound_rad)
    if c.side_slip_target_filter_s > 0.0:
        # The reference's lag on its side slip too: its rate, below, is then that of a filtered target.
        beta_des = ref.first_order_filter(mem[M_BETA_DES_PREV], beta_des, c.side_slip_target_filter_s, dt_s)
    beta_des_dot = (beta_des - mem[M_BETA_DES_PREV]) / dt_s

    chi = ref.stability_index(beta, beta_dot)
    if c.stability_index_filter_s > 0.0:
        # A gain schedule's variable must vary slowly against the loop it schedules: chi, through
        # the accelerometer, answers the AFS within a period (docs/model.md).
        chi = ref.first_order_filter(mem[M_CHI_FILTERED], chi, c.stability_index_filter_s, dt_s)
    mem[M_CHI_FILTERED] = chi
    rho = c.rho_override
    if math.isnan(rho):
        rho = ref.adaptation_gain(chi, rho_chi, rho_values)

    beta_err = beta - beta_des
    beta_err_dot = beta_dot - beta_des_dot
    yaw_err = r - r_des                                              # the yaw-rate error psi_err_dot
    oversteer = abs(r) - abs(r_des)                                  # Appendix C u1
    engagement = afs_engagement(oversteer, c.afs_deadband_rad_s, c.afs_engagement_ramp_rad_s)
    afs_on = engagement > 0.0
    # Saturations (the docstring's anti-windup): the part of the AFS's last command beyond its
    # angle authority, the applied correction's lag behind it beyond one period's rate step, and
    # the brakes' shortfall at the last allocation.
    within = min(max(out[O_AFS], -c.afs_max_angle_rad), c.afs_max_angle_rad)
    shortfall = out[O_AFS] - within
    saturated = afs_acts and abs(shortfall) > AFS_SATURATION_RAD
    rate_limited = afs_acts and (abs(within - mem[M_CORRECTION_PREV])
                                 > c.afs_max_rate_rad_s * dt_s + AFS_SATURATION_RAD)
    brakes_short = dyc_acts and mem[M_BRAKES_SHORT] != 0.0
    hold = c.anti_windup != 0.0 and (saturated or rate_limited or brakes_short or not afs_on)
    integrand = smc.itsm_integrand(beta_err, c.ss_alpha, c.ss_power_gain, c.ss_gamma, kind, c.bl_side_slip_rad,
                                   c.bl_side_slip_slope)
    yaw_angle_err = mem[M_YAW_ANGLE_ERR] + (0.0 if hold else yaw_err * dt_s)
    itsm_int = mem[M_ITSM] + (0.0 if hold else integrand * dt_s)     # the ITSM integral, beta_err(0) = 0
    wheel_angle = delta_est + mem[M_CORRECTION_PREV]                 # mean front road-wheel angle
    mem[M_BETA_EST] = beta
    mem[M_YAW_ANGLE_ERR] = yaw_angle_err
    mem[M_ITSM] = itsm_int
    mem[M_BETA_DES_PREV] = beta_des

    s_b1 = smc.itsm_surface(beta_err, 0.0, itsm_int)
    dyc_weight = dyc_engagement(oversteer, c.dyc_threshold_rad_s, c.dyc_engagement_ramp_rad_s)  # section 4.4.2
    dyc_active = dyc_weight > 0.0
    out[O_R_DES] = r_des
    out[O_BETA_DES] = beta_des
    out[O_BETA_EST] = beta
    out[O_BETA_RATE_EST] = beta_dot
    out[O_CHI] = chi
    out[O_RHO] = rho
    out[O_S_B1] = s_b1
    out[O_DYC_ACTIVE] = dyc_weight

    if afs_due:
        # AFS, side slip: the ITSM lateral force and its road-wheel angle.
        fy_star = smc.itsm_lateral_force(integrand, r, vx, s_b1, m, c.ss_alpha, c.ss_beta, c.ss_k,
                                         smc.sign_substitute(s_b1, kind, c.sign_b, c.bl_side_slip_surface_rad))
        delta_b = smc.road_wheel_angle_for_lateral_force(fy_star, beta, r, vx, lf, lr, cf, cr)
        # AFS, yaw: the NFTSM yaw moment, its share for the AFS, and its road-wheel angle.
        e_pow, e_dot_pow = smc.nftsm_powers(yaw_angle_err, yaw_err, c.yaw_gamma1, c.yaw_gamma2)
        s_psi = smc.nftsm_surface(yaw_angle_err, yaw_err, c.yaw_alpha, c.yaw_beta, e_pow, e_dot_pow)
        m_afs = -c.yaw_inertia_kgm2 * smc.nftsm_control(
            s_psi, c.yaw_alpha, c.yaw_beta, c.yaw_gamma1, c.yaw_gamma2, c.yaw_k1, c.yaw_k2,
            smc.nftsm_rate_term(yaw_err, e_dot_pow, kind, c.sign_b, c.bl_yaw_rate_rad_s, c.bl_yaw_rate_slope),
            smc.sign_substitute(s_psi, kind, c.sign_b, c.bl_yaw_surface_rad), e_pow)
        m_afs_star = afs_share(m_afs, rho)
        delta_psi = smc.road_wheel_angle_for_yaw_moment(m_afs_star, beta, r, vx, lf, lr, cf, cr)
        # The blend of the two road-wheel angles; the AFS adds the difference to the driver's.
        delta_w = afs_blend(delta_psi, delta_b, chi, c.variable_distribution != 0.0, c.weight_yaw, c.weight_side_slip)
        out[O_AFS] = (delta_w - delta_est) * engagement
        out[O_S_YAW] = s_psi
        out[O_M_AFS] = m_afs_star
        out[O_DELTA_YAW] = delta_psi
        out[O_DELTA_B] = delta_b

    # The yaw moment a saturated AFS could not make goes to the brakes (when configured).
    m_residual = afs_residual_moment(shortfall, lf, cf) if (saturated and c.afs_residual_to_dyc != 0.0) else 0.0
    dyc_active = dyc_active or m_residual != 0.0
    if record_due or (dyc_acts and dyc_active):
        # DYC: the NFTSM side-slip yaw moment and its share for the brakes.
        e_pow, e_dot_pow = smc.nftsm_powers(beta_err, beta_err_dot, c.dyc_gamma1, c.dyc_gamma2)
        s_b2 = smc.nftsm_surface(beta_err, beta_err_dot, c.dyc_alpha, c.dyc_beta, e_pow, e_dot_pow)
        m_dyc = c.yaw_inertia_kgm2 * smc.nftsm_control(
            s_b2, c.dyc_alpha, c.dyc_beta, c.dyc_gamma1, c.dyc_gamma2, c.dyc_k1, c.dyc_k2,
            smc.nftsm_rate_term(beta_err_dot, e_dot_pow, kind, c.sign_b, c.bl_dyc_rate_rad_s, c.bl_dyc_rate_slope),
            smc.sign_substitute(s_b2, kind, c.sign_b, c.bl_dyc_surface_rad), e_pow)
        m_dyc_star = dyc_weight * dyc_share(m_dyc, rho) + m_residual
        out[O_S_B2] = s_b2
        out[O_M_DYC] = m_dyc_star
    if dyc_active and (record_due or dyc_acts):
        lf_t, rf_t, lr_t, rr_t, guard, capped = brake_torques(
            oversteer, out[O_M_DYC], wheel_angle, c.half_track_m, lf, c.wheel_radius_m, c.max_brake_torque_nm,
            int(c.wheel_selection), int(c.front_lever))
    else:
        lf_t = rf_t = lr_t = rr_t = 0.0
        guard, capped = AS_CHOSEN, 0.0
    out[O_BRAKE_REALLOCATED] = 0.0 if guard == AS_CHOSEN else 1.0
    mem[M_BRAKES_SHORT] = 1.0 if (capped != 0.0 or guard == CLIPPED) else 0.0
    out[O_BRAKE + 0] = lf_t
    out[O_BRAKE + 1] = rf_t
    out[O_BRAKE + 2] = lr_t
    out[O_BRAKE + 3] = rr_t


#: A reference whose understeer gradient differs from the plant's by more than this is
#: reported (:func:`reference_understeer_note`) [deg/g].
REFERENCE_UNDERSTEER_WARN_DEG_PER_G = 0.3


def reference_understeer(c, plant_understeer_rad_per_mps2=None) -> float:
    """The understeer gradient of the reference of the controller config ``c`` [rad s^2/m]
    (``model.understeer_gradient_deg_per_g``): the plant's (``vehicle``; then
    ``plant_understeer_rad_per_mps2``, :func:`ivdc_bench.plant.vehicle.plant_understeer_gradient`, is
    needed), the bicycle model's eq. 4.4 (``bicycle``), or the number [deg/g]."""
    setting = c.model.understeer_gradient_deg_per_g
    if setting == "bicycle":
        m = c.model
        return float(plain(ref.understeer_coefficient)(m.mass_kg, m.lf_m, m.lr_m, m.cornering_stiffness_front_n_per_rad,
                                                       m.cornering_stiffness_rear_n_per_rad))
    if setting == "vehicle":
        if plant_understeer_rad_per_mps2 is None or not np.isfinite(plant_understeer_rad_per_mps2):
            raise ValueError("model.understeer_gradient_deg_per_g: vehicle needs the plant's understeer gradient")
        return float(plant_understeer_rad_per_mps2)
    return float(setting) * DEG / G


def reference_understeer_note(c, plant_understeer_rad_per_mps2):
    """The run's warning when the IVDC's reference understeers differently from the plant: its
    gradient set by the user (``bicycle`` or a number) more than
    :data:`REFERENCE_UNDERSTEER_WARN_DEG_PER_G` away from the plant's; None otherwise (the plant's
    own, or no IVDC)."""
    if not c.enabled or c.type != "ivdc" or c.model.understeer_gradient_deg_per_g == "vehicle":
        return None
    ours = reference_understeer(c) * G / DEG
    plant = plant_understeer_rad_per_mps2 * G / DEG
    if abs(ours - plant) <= REFERENCE_UNDERSTEER_WARN_DEG_PER_G:
        return None
    what = ("the thesis's bicycle model, eq. 4.4" if c.model.understeer_gradient_deg_per_g == "bicycle"
            else "controller.model.understeer_gradient_deg_per_g")
    return (f"warning: the controller's reference understeers {ours:.2f} deg/g ({what}), the plant "
            f"{plant:.2f} deg/g (closed form from the vehicle config): more than "
            f"{REFERENCE_UNDERSTEER_WARN_DEG_PER_G:g} deg/g apart, so in plain cornering the desired yaw rate "
            f"{'exceeds' if ours < plant else 'falls short of'} the car's and the yaw-rate error is not zero")


def estimator_roll_gradient(c, plant_roll_gradient_rad_per_mps2=None) -> float:
    """The roll gradient of the side-slip estimator's roll compensation [rad per m/s^2]
    (``side_slip_estimator.roll_gradient_deg_per_g``): the plant's (``vehicle``; then
    ``plant_roll_gradient_rad_per_mps2``, :func:`ivdc_bench.plant.vehicle.plant_roll_gradient`, is needed
    by the complementary estimator), or the number [deg/g]. 0 for the thesis's integral, which has none."""
    e = c.side_slip_estimator
    if e.method == "integral":
        return 0.0
    if e.roll_gradient_deg_per_g == "vehicle":
        if plant_roll_gradient_rad_per_mps2 is None or not np.isfinite(plant_roll_gradient_rad_per_mps2):
            raise ValueError("side_slip_estimator.roll_gradient_deg_per_g: vehicle needs the plant's roll gradient")
        return float(plant_roll_gradient_rad_per_mps2)
    return float(e.roll_gradient_deg_per_g) * DEG / G


def params_from_config(c, mu_estimate, rho_override, n_runs, plant_understeer_rad_per_mps2=None,
                       plant_roll_gradient_rad_per_mps2=None) -> ControllerParams:
    """Build :class:`ControllerParams` (SI) from a validated controller config model.

    ``mu_estimate`` and ``rho_override`` are per-run (scalars broadcast to ``(n_runs,)``;
    ``rho_override`` nan = use the rho curve); ``plant_understeer_rad_per_mps2`` and
    ``plant_roll_gradient_rad_per_mps2`` the plant's linear-range understeer and roll gradients
    (:func:`ivdc_bench.plant.vehicle.plant_understeer_gradient`, :func:`~ivdc_bench.plant.vehicle.plant_roll_gradient`),
    which the reference and the estimator take where the config says ``vehicle``.
    """
    g, bl = c.gains, c.boundary_layer
    return ControllerParams(
        model_mass_kg=c.model.mass_kg, model_lf_m=c.model.lf_m, model_lr_m=c.model.lr_m,
        model_track_m=c.model.track_m, model_yaw_inertia_kgm2=c.model.yaw_inertia_kgm2,
        model_wheel_radius_m=c.model.wheel_radius_m,
        model_cf_n_per_rad=c.model.cornering_stiffness_front_n_per_rad,
        model_cr_n_per_rad=c.model.cornering_stiffness_rear_n_per_rad,
        model_steering_ratio=c.model.steering_ratio,
        yaw_alpha=g.afs_yaw.alpha, yaw_beta=g.afs_yaw.beta, yaw_gamma1=g.afs_yaw.gamma1,
        yaw_gamma2=g.afs_yaw.gamma2, yaw_k1=g.afs_yaw.k1, yaw_k2=g.afs_yaw.k2,
        ss_alpha=g.afs_side_slip.alpha, ss_beta=g.afs_side_slip.beta,
        ss_gamma=g.afs_side_slip.gamma, ss_k=g.afs_side_slip.k,
        dyc_alpha=g.dyc_side_slip.alpha, dyc_beta=g.dyc_side_slip.beta,
        dyc_gamma1=g.dyc_side_slip.gamma1, dyc_gamma2=g.dyc_side_slip.gamma2,
        dyc_k1=g.dyc_side_slip.k1, dyc_k2=g.dyc_side_slip.k2,
        weight_yaw=c.afs.weight_yaw, weight_side_slip=c.afs.weight_side_slip,
        variable_distribution=(c.afs.distribution == "variable"),
        sign_kind="boundary_layer" if c.sliding_law == "boundary_layer" else c.sign_function,
        sign_b=c.sign_function_b,
        dyc_threshold_rad_s=c.dyc.yaw_rate_threshold_deg_s * DEG,
        max_brake_torque_nm=c.dyc.max_brake_torque_nm,
        rho_chi=tuple(c.rho.chi), rho_values=tuple(c.rho.rho),
        rho_override=np.broadcast_to(np.asarray(rho_override, float), (n_runs,)).copy(),
        zero_side_slip_target=(c.target_side_slip == "zero"),
        mu_estimate=np.broadcast_to(np.asarray(mu_estimate, float), (n_runs,)).copy(),
        wheel_selection=c.dyc.wheel_selection, front_lever=c.dyc.front_lever,
        afs_deadband_rad_s=c.afs.deadband_deg_s * DEG, anti_windup=c.afs.anti_windup,
        afs_engagement_ramp_rad_s=c.afs.engagement_ramp_deg_s * DEG,
        yaw_rate_target_filter_s=c.yaw_rate_target_filter_s, afs_residual_to_dyc=c.dyc.afs_residual,
        side_slip_target_filter_s=c.side_slip_target_filter_s,
        afs_max_angle_rad=c.afs.max_angle_deg * DEG, afs_max_rate_rad_s=c.afs.max_rate_deg_s * DEG,
        reference_understeer_rad_per_mps2=reference_understeer(c, plant_understeer_rad_per_mps2),
        side_slip_complementary=(c.side_slip_estimator.method == "complementary"),
        side_slip_time_constant_s=c.side_slip_estimator.time_constant_s,
        side_slip_transient_rate_rad_s=(np.inf if c.side_slip_estimator.transient_rate_deg_s is None
                                        else c.side_slip_estimator.transient_rate_deg_s * DEG),
        roll_gradient_rad_per_mps2=estimator_roll_gradient(c, plant_roll_gradient_rad_per_mps2),
        stability_index_filter_s=c.stability_index_filter_s,
        dyc_engagement_ramp_rad_s=c.dyc.engagement_ramp_deg_s * DEG,
        bl_yaw_rate_rad_s=bl.yaw_rate_error_deg_s * DEG, bl_yaw_surface_rad=bl.yaw_surface_deg * DEG,
        bl_side_slip_rad=bl.side_slip_error_deg * DEG, bl_side_slip_surface_rad=bl.side_slip_surface_deg * DEG,
        bl_dyc_rate_rad_s=bl.dyc_side_slip_rate_error_deg_s * DEG, bl_dyc_surface_rad=bl.dyc_surface_deg * DEG,
    )
