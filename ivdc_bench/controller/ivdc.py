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

from .._kernels.jit import kernel
from . import references as ref
from . import sliding_mode as smc
from .brake_allocation import AS_CHOSEN, CLIPPED, brake_torques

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
def afs_engagement(oversteer_rad_s, deadband_rad_s, ramp_rad_s, oversteer_deadband_rad_s):
    """How much of its correction the AFS applies, in [0, 1] (not in the thesis: the bench's
    deadbands). ``oversteer_rad_s`` is ``|r| - |r_des|``. The AFS corrects oversteer beyond
    ``oversteer_deadband_rad_s`` (an error the size of the sensors' residual offsets is not the
    car's; 0: every oversteer), and understeer only beyond ``deadband_rad_s``: the linear range of
    an understeering car is left to the driver (and A, measured with the controller on, is the
    car's). With ``ramp_rad_s`` > 0 it fades in over the first ``ramp_rad_s`` of oversteer past its
    deadband and over the ``ramp_rad_s`` past the understeer deadband, so its command is continuous
    in the yaw-rate error (a switch chatters at ``|r| = |r_des|``); with 0 it switches."""
    if oversteer_rad_s > 0.0:
        beyond_oversteer = oversteer_rad_s - oversteer_deadband_rad_s
        if beyond_oversteer <= 0.0:
            return 0.0
        return 1.0 if ramp_rad_s <= 0.0 else min(1.0, beyond_oversteer / ramp_rad_s)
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
    engagement = afs_engagement(oversteer, c.afs_deadband_rad_s, c.afs_engagement_ramp_rad_s,
                                c.afs_oversteer_deadband_rad_s)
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


