"""The integrated vehicle dynamics controller: one ECU step, batched over runs.

Wires the pieces of thesis chapter 4 in the order of its block diagram (Fig. 4.7):
measurements -> road-wheel estimate (Fig. 3.4) -> side-slip estimator (4.1-4.2) -> targets
(4.3-4.7) -> stability index (4.8) and adaptation gain (Fig. 4.5) -> AFS (ITSM side slip
4.16-4.18, NFTSM yaw 4.22-4.24, blend 4.36 or 5.2) and DYC (NFTSM side slip 4.28-4.29,
threshold, wheel selection 4.30-4.33), integrated by 4.34.

The controller sees only :class:`Measurements`. Its outputs are commands; whether they act on
the plant is the simulation's business (``actuate_afs`` / ``actuate_dyc`` per run, false in
"observe only" runs, which still compute everything as the thesis's reference rows do).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..units import DEG
from . import references as ref
from . import sliding_mode as smc
from .brake_allocation import brake_torques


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


class Measurements(NamedTuple):
    """What the ECU reads: the car's sensors, ``(n,)`` arrays, SI."""

    handwheel_rad: np.ndarray
    yaw_rate_rad_s: np.ndarray
    ay_mps2: np.ndarray
    vx_mps: np.ndarray


class ControllerState(NamedTuple):
    """The ECU's memory, ``(n,)`` arrays."""

    side_slip_est_rad: np.ndarray    # integral of eq. 4.1 (eq. 4.2)
    yaw_angle_err_rad: np.ndarray    # psi_err = integral of (r - r_desired) (eq. 4.21)
    itsm_integral: np.ndarray        # the integral of eq. 4.16
    side_slip_des_prev_rad: np.ndarray  # for the rate of the desired side slip
    correction_prev_rad: np.ndarray  # last applied AFS correction (for the wheel angle of 4.32)

    @classmethod
    def zeros(cls, n):
        z = np.zeros(n)
        return cls(z, z.copy(), z.copy(), z.copy(), z.copy())


class ControllerOutput(NamedTuple):
    """Commands and every internal signal worth plotting, ``(n,)`` or ``(n, 4)``, SI."""

    afs_correction_rad: np.ndarray   # corrective road-wheel angle command
    brake_torque_nm: np.ndarray      # (n, 4) command LF, RF, LR, RR
    yaw_rate_des_rad_s: np.ndarray
    side_slip_des_rad: np.ndarray
    side_slip_est_rad: np.ndarray
    side_slip_rate_est_rad_s: np.ndarray
    chi: np.ndarray
    rho: np.ndarray
    s_yaw: np.ndarray
    s_side_slip_afs: np.ndarray
    s_side_slip_dyc: np.ndarray
    m_afs_nm: np.ndarray             # M_AFS* = rho M_AFS (eq. 4.34)
    m_dyc_nm: np.ndarray             # M_DYC* = (1 - rho) M_DYC
    delta_yaw_rad: np.ndarray        # delta_w_psi (4.24), a total road-wheel angle
    delta_side_slip_rad: np.ndarray  # delta_w_beta (4.18)
    dyc_active: np.ndarray           # threshold of section 4.4.2 exceeded


def controller_step(state: ControllerState, meas: Measurements, p: ControllerParams, dt_s: float):
    """Advance the ECU by one period ``dt_s`` [s]; returns ``(new_state, ControllerOutput)``."""
    f = lambda s: smc.sign_substitute(s, p.sign_kind, p.sign_b)  # noqa: E731 (eq. 4.35)
    vx = np.maximum(meas.vx_mps, ref.V_MIN_MPS)
    r = meas.yaw_rate_rad_s
    m, lf, lr, cf, cr = (p.model_mass_kg, p.model_lf_m, p.model_lr_m,
                         p.model_cf_n_per_rad, p.model_cr_n_per_rad)

    delta_est = meas.handwheel_rad / p.model_steering_ratio          # Fig. 3.4
    beta_dot = ref.side_slip_rate_estimate(meas.ay_mps2, r, vx)       # eq. 4.1
    beta = state.side_slip_est_rad + beta_dot * dt_s                 # eq. 4.2 (forward Euler)

    r_des = ref.bounded(ref.desired_yaw_rate(delta_est, vx, m, lf, lr, cf, cr),
                        ref.yaw_rate_bound(p.mu_estimate, vx))       # eqs. 4.3, 4.6
    if p.zero_side_slip_target:
        beta_des = np.zeros_like(beta)                               # section 5.2, case 2
    else:
        beta_des = ref.bounded(ref.desired_side_slip(delta_est, vx, m, lf, lr, cf, cr),
                               ref.side_slip_bound(p.mu_estimate))   # eqs. 4.5, 4.7
    beta_des_dot = (beta_des - state.side_slip_des_prev_rad) / dt_s

    chi = ref.stability_index(beta, beta_dot)                         # eq. 4.8
    rho = np.where(np.isnan(p.rho_override),
                   ref.adaptation_gain(chi, p.rho_chi, p.rho_values), p.rho_override)

    beta_err = beta - beta_des
    beta_err_dot = beta_dot - beta_des_dot
    yaw_err = r - r_des                                               # psi_err_dot (4.21)
    yaw_angle_err = state.yaw_angle_err_rad + yaw_err * dt_s

    # AFS, side slip: ITSM (eqs. 4.16-4.18), beta_err(0) = 0.
    itsm_int = state.itsm_integral + smc.itsm_integrand(beta_err, p.ss_alpha, p.ss_beta, p.ss_gamma) * dt_s
    s_b1 = smc.itsm_surface(beta_err, 0.0, itsm_int)
    fy_star = smc.itsm_lateral_force(beta_err, r, vx, s_b1, m, p.ss_alpha, p.ss_beta, p.ss_gamma,
                                     p.ss_k, f(s_b1))
    delta_b = smc.road_wheel_angle_for_lateral_force(fy_star, beta, r, vx, lf, lr, cf, cr)

    # AFS, yaw: NFTSM (eqs. 4.22-4.24) with M_AFS* = rho M_AFS (eq. 4.34, Fig. B.5).
    s_psi = smc.nftsm_surface(yaw_angle_err, yaw_err, p.yaw_alpha, p.yaw_beta, p.yaw_gamma1, p.yaw_gamma2)
    m_afs = -p.model_yaw_inertia_kgm2 * smc.nftsm_control(
        yaw_angle_err, yaw_err, s_psi, p.yaw_alpha, p.yaw_beta, p.yaw_gamma1, p.yaw_gamma2,
        p.yaw_k1, p.yaw_k2, f(yaw_err), f(s_psi))
    m_afs_star = rho * m_afs
    delta_psi = smc.road_wheel_angle_for_yaw_moment(m_afs_star, beta, r, vx, lf, lr, cf, cr)

    # Blend (eq. 4.36 fixed, or eq. 5.2 variable) and the correction of section 4.6.
    if p.variable_distribution:
        delta_w = (1.0 - chi) * delta_psi + chi * delta_b
    else:
        delta_w = p.weight_yaw * delta_psi + p.weight_side_slip * delta_b
    correction = delta_w - delta_est

    # DYC: NFTSM side slip (eqs. 4.28-4.29), M_DYC* = (1 - rho) M_DYC (eq. 4.34).
    s_b2 = smc.nftsm_surface(beta_err, beta_err_dot, p.dyc_alpha, p.dyc_beta, p.dyc_gamma1, p.dyc_gamma2)
    m_dyc = p.model_yaw_inertia_kgm2 * smc.nftsm_control(
        beta_err, beta_err_dot, s_b2, p.dyc_alpha, p.dyc_beta, p.dyc_gamma1, p.dyc_gamma2,
        p.dyc_k1, p.dyc_k2, f(beta_err_dot), f(s_b2))
    m_dyc_star = (1.0 - rho) * m_dyc
    oversteer = np.abs(r) - np.abs(r_des)                             # Appendix C u1
    dyc_active = np.abs(oversteer) > p.dyc_threshold_rad_s            # section 4.4.2
    wheel_angle = delta_est + state.correction_prev_rad               # mean front road-wheel angle
    torques = brake_torques(oversteer, wheel_angle, m_dyc_star, wheel_angle,
                            p.model_track_m, lf, p.model_wheel_radius_m)
    torques = np.where(dyc_active[:, None], np.minimum(torques, p.max_brake_torque_nm), 0.0)

    new_state = ControllerState(beta, yaw_angle_err, itsm_int, beta_des, correction)
    out = ControllerOutput(
        afs_correction_rad=correction, brake_torque_nm=torques, yaw_rate_des_rad_s=r_des,
        side_slip_des_rad=beta_des, side_slip_est_rad=beta, side_slip_rate_est_rad_s=beta_dot,
        chi=chi, rho=rho, s_yaw=s_psi, s_side_slip_afs=s_b1, s_side_slip_dyc=s_b2,
        m_afs_nm=m_afs_star, m_dyc_nm=m_dyc_star, delta_yaw_rad=delta_psi,
        delta_side_slip_rad=delta_b, dyc_active=dyc_active)
    return new_state, out


def params_from_config(c, mu_estimate, rho_override, n_runs) -> ControllerParams:
    """Build :class:`ControllerParams` (SI) from a validated controller config model.

    ``mu_estimate`` and ``rho_override`` are per-run (scalars broadcast to ``(n_runs,)``;
    ``rho_override`` nan = use the rho curve).
    """
    g = c.gains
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
        sign_kind=c.sign_function, sign_b=c.sign_function_b,
        dyc_threshold_rad_s=c.dyc.yaw_rate_threshold_deg_s * DEG,
        max_brake_torque_nm=c.dyc.max_brake_torque_nm,
        rho_chi=tuple(c.rho.chi), rho_values=tuple(c.rho.rho),
        rho_override=np.broadcast_to(np.asarray(rho_override, float), (n_runs,)).copy(),
        zero_side_slip_target=(c.target_side_slip == "zero"),
        mu_estimate=np.broadcast_to(np.asarray(mu_estimate, float), (n_runs,)).copy(),
    )
