"""Config schema of the controller under test: the IVDC of thesis chapter 4.

Gain sets, the controller's own bicycle model, AFS and DYC settings and rho(chi) (eq. 4.34).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, ValidationInfo, field_validator

from .schema_base import ConfigModel, invalid
from .schema_hardware import HardwareConfig

# Tolerance of the fixed AFS distribution check w1 + w2 == 1 (eq. 4.36).
WEIGHT_SUM_TOLERANCE = 1e-9

UnitInterval = Annotated[float, Field(ge=0.0, le=1.0)]

#: The boundary-layer widths a controller config that names none gets (docs/model.md says why).
BOUNDARY_LAYER_DEFAULTS = {"yaw_rate_error_deg_s": 3.0, "yaw_surface_deg": 1.0, "side_slip_error_deg": 0.5,
                           "side_slip_surface_deg": 0.5, "dyc_side_slip_rate_error_deg_s": 3.0,
                           "dyc_surface_deg": 1.0}


def vehicle_or_number(value, words: tuple):
    """``value`` if it is one of ``words`` or a number (not a bool); one problem otherwise (the
    union of a choice and a number would report two)."""
    if value in words or (isinstance(value, (int, float)) and not isinstance(value, bool)):
        return value
    choices = ", ".join(f"'{w}'" for w in words)
    raise invalid(f"must be {choices} or a number (got {value!r})")


class AfsYawGains(ConfigModel):
    """NFTSM yaw-rate controller of the AFS, eqs. 4.22-4.23."""

    alpha: float = Field(gt=0, description="Sliding-surface gain alpha_psi [-].")
    beta: float = Field(gt=0, description="Sliding-surface gain beta_psi [-].")
    gamma1: float = Field(gt=1, description="Sliding-surface exponent gamma_psi1 (> 1) [-].")
    gamma2: float = Field(gt=1, lt=2, description="Sliding-surface exponent gamma_psi2 (1, 2) [-].")
    k1: float = Field(gt=0, description="Reaching-law gain k_psi1 [-].")
    k2: float = Field(gt=0, description="Reaching-law gain k_psi2 [-].")


class AfsSideSlipGains(ConfigModel):
    """ITSM side-slip controller of the AFS, eqs. 4.16-4.17."""

    alpha: float = Field(gt=0, description="Sliding-surface gain alpha_beta [-].")
    beta: float = Field(gt=0, description="Sliding-surface gain beta_beta [-].")
    gamma: float = Field(gt=0, lt=1, description="Terminal exponent gamma_beta (0, 1) [-].")
    k: float = Field(gt=0, description="Reaching-law gain k_beta [-].")


class DycSideSlipGains(ConfigModel):
    """NFTSM side-slip controller of the DYC, eqs. 4.28-4.29."""

    alpha: float = Field(gt=0, description="Sliding-surface gain alpha_beta [-].")
    beta: float = Field(gt=0, description="Sliding-surface gain beta_beta [-].")
    gamma1: float = Field(gt=1, description="Sliding-surface exponent gamma_beta1 (> 1) [-].")
    gamma2: float = Field(
        gt=1, lt=2, description="Sliding-surface exponent gamma_beta2 (1, 2) [-]."
    )
    k1: float = Field(gt=0, description="Reaching-law gain k_beta1 [-].")
    k2: float = Field(gt=0, description="Reaching-law gain k_beta2 [-].")


class Gains(ConfigModel):
    """A named set of sliding-mode gains (Appendix A, Table 4.1, or a set tuned for our plant)."""

    name: str = Field(
        "gains", min_length=1, description="Name of the gain set shown in the report."
    )
    afs_yaw: AfsYawGains = Field(description="AFS yaw-rate NFTSM gains, eqs. 4.22-4.23.")
    afs_side_slip: AfsSideSlipGains = Field(description="AFS side-slip ITSM gains, eqs. 4.16-4.17.")
    dyc_side_slip: DycSideSlipGains = Field(
        description="DYC side-slip NFTSM gains, eqs. 4.28-4.29."
    )


class ControllerModelConfig(ConfigModel):
    """The controller's own bicycle model: what the ECU believes about the car, not the plant."""

    mass_kg: float = Field(gt=0, description="Vehicle mass m [kg].")
    lf_m: float = Field(gt=0, description="Distance CG to front axle l_f [m].")
    lr_m: float = Field(gt=0, description="Distance CG to rear axle l_r [m].")
    track_m: float = Field(gt=0, description="Track width d [m].")
    yaw_inertia_kgm2: float = Field(gt=0, description="Yaw moment of inertia I_zz [kg*m^2].")
    wheel_radius_m: float = Field(gt=0, description="Effective rolling radius R_w [m].")
    cornering_stiffness_front_n_per_rad: float = Field(
        gt=0, description="Cornering stiffness C_f of each front tire [N/rad]."
    )
    cornering_stiffness_rear_n_per_rad: float = Field(
        gt=0, description="Cornering stiffness C_r of each rear tire [N/rad]."
    )
    steering_ratio: float = Field(gt=0, description="Handwheel angle per road-wheel angle [-].")
    understeer_gradient_deg_per_g: Literal["vehicle", "bicycle"] | float = Field(
        "vehicle",
        description="Understeer gradient of the reference (desired yaw rate eq. 4.3, desired side slip "
        "eq. 4.5): vehicle = the plant's linear-range gradient in closed form from the vehicle config "
        "(axle loads, tire cornering stiffness at static load, compliance and roll steer); bicycle = "
        "this bicycle model's eq. 4.4 (the thesis's); or a number [deg/g]. A reference that differs "
        "from the plant's by more than 0.3 deg/g is reported as a warning.",
    )

    @field_validator("understeer_gradient_deg_per_g", mode="before")
    @classmethod
    def _vehicle_bicycle_or_number(cls, value):
        return vehicle_or_number(value, ("vehicle", "bicycle"))


class SideSlipEstimatorConfig(ConfigModel):
    """The ECU's side-slip estimator (thesis eqs. 4.1-4.2, or a bounded one; docs/model.md)."""

    method: Literal["complementary", "integral"] = Field(
        "complementary",
        description="complementary: the kinematic rate (eq. 4.1, accelerometer roll-compensated) blended "
        "with the steady-state bicycle's side slip at the measured yaw rate and lateral acceleration by a "
        "complementary filter (bounded: a rate bias b, from a bank, leaves tau * b); integral: the thesis's pure "
        "integral of eq. 4.1 (eq. 4.2), which drifts without bound in a long turn.",
    )
    time_constant_s: float = Field(
        0.4, gt=0, le=10,
        description="The complementary filter's time constant tau in steady driving: the kinematic "
        "integral above 1/tau, the model below it; a steady rate bias b (a bank: g sin(bank) / v_x) "
        "leaves the error tau * b [s].",
    )
    transient_rate_deg_s: float | None = Field(
        3.0, gt=0,
        description="Side-slip rate at which the model's weight in the filter halves: tau / w with "
        "w = 1 / (1 + (beta_dot / this)^2), w >= 0.05, so that the kinematic integral carries fast "
        "transients (a sine with dwell, a spin); null = a fixed tau [deg/s].",
    )
    roll_gradient_deg_per_g: Literal["vehicle"] | float = Field(
        "vehicle",
        description="Roll gradient of the roll compensation (the roll angle from the accelerometer): "
        "vehicle = the plant's in closed form from the vehicle config, m_s h_s / (K_phi - m_s g h_s); or "
        "a number [deg/g].",
    )

    @field_validator("roll_gradient_deg_per_g", mode="before")
    @classmethod
    def _vehicle_or_number(cls, value):
        return vehicle_or_number(value, ("vehicle",))


class AfsConfig(ConfigModel):
    """Active front steering: blend of the yaw-rate and side-slip controllers and its authority."""

    enabled: bool = Field(True, description="Whether the AFS acts.")
    distribution: Literal["fixed", "variable"] = Field(
        "fixed",
        description="Blend of the two AFS controllers: fixed weights (eq. 4.36) or variable "
        "w = (1 - chi, chi) by the stability index (eq. 5.2).",
    )
    weight_yaw: float = Field(
        0.9, ge=0, le=1, description="w1: weight of the yaw-rate controller (section 4.7.3) [-]."
    )
    weight_side_slip: float = Field(
        0.1,
        ge=0,
        le=1,
        description="w2: weight of the side-slip controller; w1 + w2 = 1 for the fixed "
        "distribution [-].",
    )
    max_angle_deg: float = Field(
        30.0, gt=0, description="AFS authority: largest corrective road-wheel angle [deg]."
    )
    max_rate_deg_s: float = Field(
        300.0, gt=0, description="AFS authority: largest corrective road-wheel rate [deg/s]."
    )
    deadband_deg_s: float = Field(
        0.0,
        ge=0,
        le=90,
        description="Understeer deadband of the AFS: while the car turns less than the target "
        "(|r| < |r_des|) by less than this, the AFS does not correct, leaving the linear range to "
        "the driver; oversteer is always corrected (not in the thesis: 0 = always on) [deg/s].",
    )
    oversteer_deadband_deg_s: float = Field(
        0.0,
        ge=0,
        le=20,
        description="Oversteer deadband of the AFS: while the car turns more than the target by less "
        "than this, the AFS does not correct (an error its sensors' residual offsets can make; not in "
        "the thesis: 0 = every oversteer corrected) [deg/s].",
    )
    engagement_ramp_deg_s: float = Field(
        0.0, ge=0,
        description="Width of the AFS's fade-in [deg/s]: over the first this much of oversteer and "
        "the first this much of understeer beyond the deadband, so its command is continuous in "
        "the yaw-rate error instead of switching at |r| = |r_des| (0 = a switch; not in the thesis).",
    )
    anti_windup: bool = Field(
        True,
        description="Hold the AFS laws' integrators (yaw-angle error, ITSM integral) while the AFS "
        "is saturated in angle or rate, the brakes are at their torque cap (or the allocation's guard "
        "brakes nothing), or the AFS is idle in its deadband (not in the thesis, which has none).",
    )

    @field_validator("weight_side_slip")
    @classmethod
    def _weights_sum_to_one(cls, value: float, info: ValidationInfo) -> float:
        w1 = info.data.get("weight_yaw")
        if info.data.get("distribution") == "fixed" and w1 is not None:
            if abs(w1 + value - 1.0) > WEIGHT_SUM_TOLERANCE:
                raise invalid(
                    "weight_yaw + weight_side_slip must be 1 for the fixed distribution "
                    f"(got {w1:g} + {value:g} = {w1 + value:g})",
                    ("weight_yaw",),
                )
        return value


class DycConfig(ConfigModel):
    """Direct yaw-moment control by differential braking."""

    enabled: bool = Field(True, description="Whether the DYC acts.")
    yaw_rate_threshold_deg_s: float = Field(
        5.0,
        ge=0,
        description="The DYC acts only when | |r| - |r_des| | exceeds this (section 4.4.2) "
        "[deg/s].",
    )
    engagement_ramp_deg_s: float = Field(
        0.0, ge=0, le=90,
        description="Width of the DYC's fade-in past its threshold [deg/s]: its yaw moment grows from 0 "
        "to all of it over this much of | |r| - |r_des| | beyond yaw_rate_threshold_deg_s, instead of "
        "switching on there (0 = the thesis's switch).",
    )
    max_brake_torque_nm: float = Field(
        2000.0, gt=0, description="Command limit of the brake torque per wheel [N*m]."
    )
    wheel_selection: Literal["moment_sign", "appendix_c"] = Field(
        "moment_sign",
        description="Which side is braked: the sign of the requested yaw moment (corrected), or "
        "the steer sign as Appendix C's dfbrk does (the thesis's, wrong at the SwD reversal).",
    )
    afs_residual: bool = Field(
        False,
        description="While the AFS is saturated in angle, the brakes take the yaw moment it cannot "
        "make (not in the thesis, whose DYC controls side slip only; off by default: it makes the "
        "controlled peak yaw rate sensitive to the time step, see docs/model.md).",
    )
    front_lever: Literal["corrected", "thesis"] = Field(
        "corrected",
        description="Lever arm of a braked front wheel: each wheel's own (corrected), or the "
        "thesis's d/2 cos(delta) - l_f sin(delta) for both (eqs. 4.32-4.33, wrong in left turns).",
    )


class RhoConfig(ConfigModel):
    """Adaptation gain rho(chi) of Fig. 4.5 (eq. 4.34) as a piecewise-linear table."""

    chi: list[UnitInterval] = Field(
        [0.0, 0.6, 1.0],
        min_length=2,
        description="Stability-index breakpoints, strictly increasing, each in [0, 1] [-].",
    )
    rho: list[UnitInterval] = Field(
        [1.0, 1.0, 0.0],
        min_length=2,
        description="rho at each breakpoint, each in [0, 1]: 1 = AFS only, 0 = DYC only [-].",
    )

    @field_validator("chi")
    @classmethod
    def _chi_increasing(cls, value: list[float]) -> list[float]:
        if any(b <= a for a, b in zip(value, value[1:])):
            raise invalid(f"chi breakpoints must be strictly increasing (got {value})")
        return value

    @field_validator("rho")
    @classmethod
    def _rho_matches_chi(cls, value: list[float], info: ValidationInfo) -> list[float]:
        chi = info.data.get("chi")
        if chi is not None and len(chi) != len(value):
            raise invalid(
                f"rho must have one value per chi breakpoint ({len(chi)} breakpoints, "
                f"{len(value)} values)",
                ("chi",),
            )
        return value


class BoundaryLayerConfig(ConfigModel):
    """Widths of the boundary-layer law (``sliding_law: boundary_layer``; docs/model.md): each
    sgn of the sliding-mode laws becomes sat(x / width), and each odd power below one is linear
    inside its width, so the commands are continuous and their gain near zero error is bounded."""

    yaw_rate_error_deg_s: float = Field(
        BOUNDARY_LAYER_DEFAULTS["yaw_rate_error_deg_s"], gt=0, le=90,
        description="AFS yaw NFTSM (eq. 4.23): width on the yaw-rate error of the rate term "
        "|psi_err_dot|^(2 - gamma2) sgn(psi_err_dot) [deg/s].")
    yaw_surface_deg: float = Field(
        BOUNDARY_LAYER_DEFAULTS["yaw_surface_deg"], gt=0, le=90,
        description="AFS yaw NFTSM (eq. 4.23): width on the surface s_psi, in f(s_psi) [deg].")
    side_slip_error_deg: float = Field(
        BOUNDARY_LAYER_DEFAULTS["side_slip_error_deg"], gt=0, le=90,
        description="AFS side-slip ITSM (eqs. 4.16-4.17): width on the side-slip error of "
        "sig(beta_err, gamma) [deg].")
    side_slip_surface_deg: float = Field(
        BOUNDARY_LAYER_DEFAULTS["side_slip_surface_deg"], gt=0, le=90,
        description="AFS side-slip ITSM (eq. 4.17): width on the surface s_beta1, in f(s_beta1) [deg].")
    dyc_side_slip_rate_error_deg_s: float = Field(
        BOUNDARY_LAYER_DEFAULTS["dyc_side_slip_rate_error_deg_s"], gt=0, le=90,
        description="DYC side-slip NFTSM (eq. 4.29): width on the side-slip rate error of the rate term [deg/s].")
    dyc_surface_deg: float = Field(
        BOUNDARY_LAYER_DEFAULTS["dyc_surface_deg"], gt=0, le=90,
        description="DYC side-slip NFTSM (eq. 4.29): width on the surface s_beta2, in f(s_beta2) [deg].")


class TuningConditions(ConfigModel):
    """The conditions a controller setting was tuned on (its training set's)."""

    speed_kph: float = Field(gt=0, le=200, description="Entry speed of the training series [km/h].")
    mu: float = Field(gt=0, le=2, description="Road friction of the training series [-].")
    mass_kg: float = Field(gt=0, description="Vehicle mass of the training series [kg].")


class TuningRecord(ConfigModel):
    """How a controller setting was tuned: what searched it and which runs it saw (its training set),
    so the model card can tell a training-set result from a held-out one (docs/model.md, validation)."""

    summary: str = Field(min_length=1, max_length=1000, description="What was tuned, by what, for what.")
    command: str | None = Field(None, max_length=1000, description="The command that found it (null: by hand or "
                                "elsewhere, e.g. the thesis's own tuning on CarSim).")
    training_set: list[str] = Field(default_factory=list, max_length=50,
                                    description="The runs the tuning saw (constraints or objective), in words.")
    conditions: TuningConditions | None = Field(
        None, description="The training series' conditions (null: not tuned on this bench's plant).")


class ControllerConfig(ConfigModel):
    """The controller under test: the IVDC (thesis chapter 4, AFS + DYC integrated by rho(chi)),
    compiled; or a controller of the interface (:mod:`ivdc_bench.controller.interface`): a Python
    class or an FMU. The AFS and brake authority (``afs.max_angle_deg``, ``afs.max_rate_deg_s``,
    the plant's brake limit) and ``enabled``, ``mode``, ``afs.enabled``, ``dyc.enabled`` apply
    to every type; the IVDC's gains and settings are read by the IVDC only."""

    type: Literal["ivdc", "python", "fmu"] = Field(
        "ivdc",
        description="ivdc: the built-in IVDC (compiled); python: the class named by `class`; "
        "fmu: the FMI 2.0 co-simulation FMU of `fmu` (through FMPy).",
    )
    class_: str | None = Field(
        None,
        alias="class",
        validate_default=True,
        description="type python: the controller class, 'package.module:Class' or "
        "'path/to/file.py:Class' (relative to the working directory), built as Class(**params).",
    )
    params: dict[str, Any] = Field(
        default_factory=dict, description="type python: the keyword arguments of the class."
    )
    fmu: dict[str, Any] | None = Field(
        None,
        validate_default=True,
        description="type fmu: the FMU and the mapping of its variables to the interface's "
        "signals (ivdc_bench.controller.fmu.FmuControllerConfig).",
    )
    name: str = Field(
        "controller", min_length=1, description="Controller name shown in the report."
    )

    @field_validator("class_")
    @classmethod
    def _class_loads(cls, value, info: ValidationInfo):
        if info.data.get("type") != "python":
            if value is not None:
                raise invalid("is read with type: python only", ("type",))
            return value
        if value is None:
            raise invalid("type: python needs class: 'package.module:Class' or 'file.py:Class'", ("type",))
        from ..controller.interface import load_class

        try:
            load_class(value)
        except Exception as exc:  # noqa: BLE001 - any failure to import the user's class is this problem
            raise invalid(f"cannot load the controller class {value!r}: {type(exc).__name__}: "
                          f"{' '.join(str(exc).split())[:200]}") from None
        return value

    @field_validator("fmu")
    @classmethod
    def _fmu_for_fmu(cls, value, info: ValidationInfo):
        if info.data.get("type") == "fmu" and value is None:
            raise invalid("type: fmu needs fmu: {path: ..., inputs: ..., outputs: ...}", ("type",))
        if info.data.get("type") != "fmu" and value is not None:
            raise invalid("is read with type: fmu only", ("type",))
        if value is not None:
            from ..controller.fmu import check_fmu

            problems, _ = check_fmu(value)
            if problems:
                raise invalid("; ".join(f"{k}: {m}" for k, m in problems))
        return value
    hardware: HardwareConfig = Field(
        default_factory=HardwareConfig, description="The ESC's hardware chain: sensors, ECU period and bus latency, "
        "estimation (configs/hardware/ideal.yaml, production.yaml); the default is the ideal chain.")
    enabled: bool = Field(True, description="false = no controller at all (the bare car).")
    mode: Literal["actuate", "observe"] = Field(
        "actuate",
        description="actuate, or observe: compute everything, actuate nothing (the thesis's "
        "reference rows).",
    )
    gains: Gains = Field(description="Sliding-mode gain set.")
    model: ControllerModelConfig = Field(description="The controller's bicycle model.")
    afs: AfsConfig = Field(default_factory=AfsConfig, description="Active front steering.")
    dyc: DycConfig = Field(default_factory=DycConfig, description="Direct yaw-moment control.")
    sliding_law: Literal["boundary_layer", "thesis"] = Field(
        "boundary_layer",
        description="boundary_layer: the continuous laws (every sgn -> sat(x / width), odd powers "
        "below one linear inside their width; widths in `boundary_layer`), the bench's default; "
        "thesis: the thesis's laws with the sign substitute of eq. 4.35 (`sign_function`), kept "
        "for reproduction (it chatters, and the numerical verification reports it non-converged).",
    )
    boundary_layer: BoundaryLayerConfig = Field(
        default_factory=BoundaryLayerConfig,
        description="Widths of the boundary-layer law (read with sliding_law: boundary_layer).",
    )
    sign_function: Literal["sgn", "sat", "exp"] = Field(
        "exp",
        description="Substitute of sgn() in the thesis's sliding-mode laws (eq. 4.35; sliding_law: "
        "thesis): sgn, sat, or (e^bs - 1)/(e^bs + 1).",
    )
    sign_function_b: float = Field(
        100.0, gt=0, description="b of the sat/exp sign-function substitutes (section 4.7.1) [-]."
    )
    target_side_slip: Literal["steady_state", "zero"] = Field(
        "steady_state",
        description="Desired side slip: the bicycle model's steady state (eq. 4.5) or zero "
        "(section 5.2 case 2).",
    )
    rho: RhoConfig = Field(
        default_factory=RhoConfig, description="Adaptation gain rho(chi) of Fig. 4.5."
    )
    side_slip_estimator: SideSlipEstimatorConfig = Field(
        default_factory=SideSlipEstimatorConfig,
        description="The side-slip estimator: a bounded complementary filter (default) or the thesis's "
        "integral (eqs. 4.1-4.2).",
    )
    yaw_rate_target_filter_s: float = Field(
        0.0,
        ge=0,
        le=1,
        description="Time constant of a first-order filter on the desired yaw rate (not in the "
        "thesis: 0 = none) [s].",
    )
    side_slip_target_filter_s: float = Field(
        0.0, ge=0, le=1,
        description="Time constant of a first-order filter on the desired side slip (eq. 4.5) [s], so its rate "
        "(the DYC's error rate, eq. 4.28) is that of a filtered target; 0 = none, as the thesis.",
    )
    tuning: TuningRecord | None = Field(
        None, description="How this setting was tuned and on which runs (the model card's 'tuned' section); "
        "null: no record.")
    stability_index_filter_s: float = Field(
        0.0, ge=0, le=1,
        description="Time constant of a first-order filter on the stability index chi (eq. 4.8) before "
        "it schedules rho (Fig. 4.5) and the variable AFS blend (eq. 5.2) [s]; 0 = none, as the thesis.",
    )
    rho_override: float | None = Field(
        None,
        ge=0,
        le=1,
        description="null, or a constant rho in [0, 1] used instead of rho(chi) "
        "(section 5.4: 1 = AFS only, 0 = DYC only) [-].",
    )

