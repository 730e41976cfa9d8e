"""The IVDC's parameters: :class:`ControllerParams` (the config's gains and its own model, SI),
the ECU's parameter record (:func:`record`), the reference's understeer gradient and the side-slip
estimator's roll gradient taken from the vehicle, and :func:`params_from_config`.

The ECU step that reads the record is :func:`ivdc_bench.controller.ivdc.controller_step`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._kernels.jit import elementwise, plain
from .._kernels.records import memoised, record_array
from ..units import DEG, G
from . import references as ref
from . import sliding_mode as smc
from .brake_allocation import FRONT_LEVERS, WHEEL_SELECTIONS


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
    afs_oversteer_deadband_rad_s: float = 0.0  # the AFS corrects oversteer only beyond it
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
        "afs_oversteer_deadband_rad_s": p.afs_oversteer_deadband_rad_s,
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
        afs_oversteer_deadband_rad_s=c.afs.oversteer_deadband_deg_s * DEG,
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
