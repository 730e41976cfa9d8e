"""The bench configuration schema: one typed, documented field per YAML key.

The schema keeps the YAML's units (degrees, km/h, g appear here and only here, each named in the
key: ``speed_kph``, ``amplitude_deg``); conversion to SI happens in :mod:`ivdc_bench.units` when the
configuration is turned into simulation inputs.

Every model forbids unknown keys and is frozen. Physical-validity constraints sit on the fields
(``gt=0`` ...); rules that relate two fields are field validators on the later field, so an error
names the key that has to change. :func:`ivdc_bench.config.loader.load_config` turns every
validation error into a ``(file, key path, message)`` problem.

Models, top down::

    BenchConfig
        vehicle: VehicleConfig (tire: TireConfig, brake: BrakeConfig, powertrain: PowertrainConfig)
        controller: ControllerConfig (gains: Gains, model: ControllerModelConfig, afs: AfsConfig,
                                      dyc: DycConfig, rho: RhoConfig)
        road: RoadConfig
        simulation: SimulationConfig
        procedures: ProceduresConfig (sis: SisConfig, swd: SwdConfig, dlc: DlcConfig)
        output: OutputConfig
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from ..regulation.rules import (
    SIS_REGRESSION_WINDOW_G,
    SIS_RUNS_PER_DIRECTION,
    SIS_SPEED_MPS,
    SIS_SPEED_TOLERANCE_MPS,
    SIS_STEER_RATE_RAD_S,
    SIS_TARGET_G,
    SPINOUT_HEADING_CHANGE_RAD,
    SWD_AMPLITUDE_CAP_RAD,
    SWD_DWELL_S,
    SWD_FREQUENCY_HZ,
    SWD_SPEED_MPS,
)
from ..units import mps2kph, rad2deg

# The regulation's numbers (ivdc_bench.regulation.rules) in the config's units (deg, km/h).
#: No SwD run is steered beyond this handwheel amplitude [deg] (49 CFR 571.126 S7.9.4).
SWD_AMPLITUDE_CAP_DEG = float(rad2deg(SWD_AMPLITUDE_CAP_RAD))
_SIS_SPEED_KPH = float(mps2kph(SIS_SPEED_MPS))
_SIS_SPEED_TOLERANCE_KPH = float(mps2kph(SIS_SPEED_TOLERANCE_MPS))
_SWD_SPEED_KPH = float(mps2kph(SWD_SPEED_MPS))

# Largest road friction coefficient the bench accepts (dry asphalt with a racing tire is about 1.2).
MAX_ROAD_MU = 1.5

# Tolerance of the fixed AFS distribution check w1 + w2 == 1 (eq. 4.36).
WEIGHT_SUM_TOLERANCE = 1e-9

# Relative tolerance of "controller_period_s is a whole number of dt_s steps".
PERIOD_MULTIPLE_TOLERANCE = 1e-9


def _invalid(reason: str, related: tuple[str, ...] = ()) -> PydanticCustomError:
    """A validation error whose message is ``reason`` verbatim (no template expansion).

    ``related`` names the sibling keys the rule compares against, so the loader can charge the
    problem to the file that set whichever of them the user wrote last.
    """
    return PydanticCustomError(
        "cross_field", "{reason}", {"reason": reason, "related": tuple(related)}
    )


def _unique(values: list) -> list:
    """Reject repeated entries in a list of choices."""
    repeated = sorted({str(v) for v in values if values.count(v) > 1})
    if repeated:
        raise _invalid(f"must not repeat entries (repeated: {', '.join(repeated)})")
    return values


def _within_swd_cap(amplitude_deg: float) -> float:
    """A fixed SwD amplitude may not exceed the regulation's cap (``SWD_AMPLITUDE_CAP_DEG``)."""
    if amplitude_deg > SWD_AMPLITUDE_CAP_DEG:
        raise _invalid(
            f"must be <= {SWD_AMPLITUDE_CAP_DEG:g} deg, the regulation's cap on the SwD steering "
            f"amplitude (49 CFR 571.126 S7.9.4) (got {amplitude_deg:g})"
        )
    return amplitude_deg


_FROZEN_STRICT = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

SwdAmplitudeDeg = Annotated[float, Field(gt=0), AfterValidator(_within_swd_cap)]
UnitInterval = Annotated[float, Field(ge=0.0, le=1.0)]
Direction = Literal["ccw", "cw"]
SwdVehicle = Literal["controlled", "uncontrolled"]
DlcCase = Literal["none", "afs", "dyc", "afs_dyc"]


class _Model(BaseModel):
    """Base of every config model: unknown keys are errors, instances are immutable."""

    model_config = _FROZEN_STRICT


# --------------------------------------------------------------------------------------------
# Vehicle (the plant)
# --------------------------------------------------------------------------------------------


class TireConfig(_Model):
    """Magic Formula tire of the plant (lateral and longitudinal, load dependent, combined slip)."""

    nominal_load_n: float = Field(gt=0, description="Nominal wheel load Fz0 [N].")
    cornering_stiffness_per_load: float = Field(
        gt=0,
        description="p_Ky1: peak cornering stiffness per nominal load, K_y,max / Fz0 [1/rad].",
    )
    cornering_stiffness_load_shape: float = Field(
        gt=0,
        description="p_Ky2: load at the cornering-stiffness peak in units of Fz0 [-]; "
        "K_y = p_Ky1*Fz0*sin(2*atan(Fz/(p_Ky2*Fz0))).",
    )
    lateral_shape_c: float = Field(gt=1, lt=2, description="Lateral shape factor C_y [-].")
    lateral_curvature_e: float = Field(le=1, description="Lateral curvature factor E_y [-].")
    longitudinal_slip_stiffness_per_load: float = Field(
        gt=0, description="Longitudinal slip stiffness per wheel load, (dFx/dkappa) / Fz [-]."
    )
    longitudinal_shape_c: float = Field(
        gt=1, lt=2, description="Longitudinal shape factor C_x [-]."
    )
    longitudinal_curvature_e: float = Field(
        le=1, description="Longitudinal curvature factor E_x [-]."
    )
    load_sensitivity: float = Field(
        gt=-1,
        lt=1,
        description="Change of peak friction per Fz0 of extra load, "
        "mu_peak = mu*(1 + load_sensitivity*(Fz - Fz0)/Fz0) [-].",
    )
    peak_friction_scale: float = Field(
        gt=0, description="Tire peak friction as a multiple of the road's mu [-]."
    )


class BrakeConfig(_Model):
    """Hydraulic brake actuator of each wheel: first-order lag and a torque limit."""

    time_constant_s: float = Field(gt=0, description="Brake actuator time constant [s].")
    max_torque_nm: float = Field(gt=0, description="Largest brake torque per wheel [N*m].")


class PowertrainConfig(_Model):
    """Drive torque for the longitudinal driver's speed hold (aero off, as in the thesis)."""

    max_power_w: float = Field(gt=0, description="Engine power limit [W].")
    max_wheel_torque_nm: float = Field(
        gt=0, description="Largest total drive torque at the wheels [N*m]."
    )
    front_torque_fraction: float = Field(
        ge=0, le=1, description="Share of the drive torque sent to the front axle [-]."
    )
    speed_gain_n_per_mps: float = Field(
        ge=0, description="Proportional gain of the speed-hold driver [N/(m/s)]."
    )


class VehicleConfig(_Model):
    """The 8-DOF plant (Table 3.1 plus documented choices for what the thesis does not give)."""

    name: str = Field("vehicle", min_length=1, description="Vehicle name shown in the report.")
    mass_kg: float = Field(gt=0, description="Total vehicle mass m [kg].")
    sprung_mass_kg: float = Field(gt=0, description="Sprung mass m_s, less than mass_kg [kg].")
    lf_m: float = Field(gt=0, description="Distance CG to front axle l_f [m].")
    lr_m: float = Field(gt=0, description="Distance CG to rear axle l_r [m].")
    track_m: float = Field(gt=0, description="Track width d (front and rear) [m].")
    cg_height_m: float = Field(gt=0, description="CG height above ground h [m].")
    roll_axis_height_m: float = Field(
        ge=0, description="Roll axis height under the CG, less than cg_height_m [m]."
    )
    roll_inertia_kgm2: float = Field(
        gt=0,
        description="Roll moment of inertia I_xx of the sprung mass about the roll axis [kg*m^2].",
    )
    yaw_inertia_kgm2: float = Field(gt=0, description="Yaw moment of inertia I_zz [kg*m^2].")
    roll_yaw_product_kgm2: float = Field(
        0.0, description="Roll-yaw product of inertia I_xz of eqs. 3.5 and 3.7 [kg*m^2]."
    )
    roll_stiffness_nm_per_rad: float = Field(gt=0, description="Total roll stiffness [N*m/rad].")
    roll_damping_nms_per_rad: float = Field(ge=0, description="Total roll damping [N*m*s/rad].")
    roll_stiffness_front_fraction: float = Field(
        gt=0,
        lt=1,
        description="Front share of the roll stiffness, which splits the lateral load "
        "transfer [-].",
    )
    wheel_radius_m: float = Field(gt=0, description="Effective rolling radius R_w [m].")
    wheel_inertia_kgm2: float = Field(
        gt=0, description="Spin inertia of one wheel I_w [kg*m^2]."
    )
    steering_ratio: float = Field(
        gt=0, description="Handwheel angle per road-wheel angle [-]."
    )
    rolling_resistance_coeff: float = Field(
        ge=0, lt=1, description="Rolling resistance force per wheel load [-]."
    )
    gvwr_kg: float = Field(
        None,
        gt=0,
        description="Gross vehicle weight rating, selects the FMVSS 126 displacement limit [kg]; "
        "defaults to mass_kg.",
    )
    tire: TireConfig = Field(description="Tire model parameters (all four tires).")
    brake: BrakeConfig = Field(description="Brake actuator parameters.")
    powertrain: PowertrainConfig = Field(description="Powertrain and speed-hold parameters.")

    @model_validator(mode="before")
    @classmethod
    def _gvwr_defaults_to_mass(cls, data):
        """A missing (or null) gvwr_kg takes the value of mass_kg."""
        if isinstance(data, dict) and data.get("gvwr_kg") is None and "mass_kg" in data:
            data = {**data, "gvwr_kg": data["mass_kg"]}
        return data

    @field_validator("sprung_mass_kg")
    @classmethod
    def _sprung_below_total(cls, value: float, info: ValidationInfo) -> float:
        mass = info.data.get("mass_kg")
        if mass is not None and value >= mass:
            raise _invalid(
                f"sprung_mass_kg ({value:g}) must be < mass_kg ({mass:g})", ("mass_kg",)
            )
        return value

    @field_validator("roll_axis_height_m")
    @classmethod
    def _roll_axis_below_cg(cls, value: float, info: ValidationInfo) -> float:
        cg = info.data.get("cg_height_m")
        if cg is not None and value >= cg:
            raise _invalid(
                f"roll_axis_height_m ({value:g}) must be < cg_height_m ({cg:g})", ("cg_height_m",)
            )
        return value


# --------------------------------------------------------------------------------------------
# Controller (thesis chapter 4)
# --------------------------------------------------------------------------------------------


class AfsYawGains(_Model):
    """NFTSM yaw-rate controller of the AFS, eqs. 4.22-4.23."""

    alpha: float = Field(gt=0, description="Sliding-surface gain alpha_psi [-].")
    beta: float = Field(gt=0, description="Sliding-surface gain beta_psi [-].")
    gamma1: float = Field(gt=1, description="Sliding-surface exponent gamma_psi1 (> 1) [-].")
    gamma2: float = Field(gt=1, lt=2, description="Sliding-surface exponent gamma_psi2 (1, 2) [-].")
    k1: float = Field(gt=0, description="Reaching-law gain k_psi1 [-].")
    k2: float = Field(gt=0, description="Reaching-law gain k_psi2 [-].")


class AfsSideSlipGains(_Model):
    """ITSM side-slip controller of the AFS, eqs. 4.16-4.17."""

    alpha: float = Field(gt=0, description="Sliding-surface gain alpha_beta [-].")
    beta: float = Field(gt=0, description="Sliding-surface gain beta_beta [-].")
    gamma: float = Field(gt=0, lt=1, description="Terminal exponent gamma_beta (0, 1) [-].")
    k: float = Field(gt=0, description="Reaching-law gain k_beta [-].")


class DycSideSlipGains(_Model):
    """NFTSM side-slip controller of the DYC, eqs. 4.28-4.29."""

    alpha: float = Field(gt=0, description="Sliding-surface gain alpha_beta [-].")
    beta: float = Field(gt=0, description="Sliding-surface gain beta_beta [-].")
    gamma1: float = Field(gt=1, description="Sliding-surface exponent gamma_beta1 (> 1) [-].")
    gamma2: float = Field(
        gt=1, lt=2, description="Sliding-surface exponent gamma_beta2 (1, 2) [-]."
    )
    k1: float = Field(gt=0, description="Reaching-law gain k_beta1 [-].")
    k2: float = Field(gt=0, description="Reaching-law gain k_beta2 [-].")


class Gains(_Model):
    """A named set of sliding-mode gains (Appendix A, Table 4.1, or a set tuned for our plant)."""

    name: str = Field(
        "gains", min_length=1, description="Name of the gain set shown in the report."
    )
    afs_yaw: AfsYawGains = Field(description="AFS yaw-rate NFTSM gains, eqs. 4.22-4.23.")
    afs_side_slip: AfsSideSlipGains = Field(description="AFS side-slip ITSM gains, eqs. 4.16-4.17.")
    dyc_side_slip: DycSideSlipGains = Field(
        description="DYC side-slip NFTSM gains, eqs. 4.28-4.29."
    )


class ControllerModelConfig(_Model):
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


class AfsConfig(_Model):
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

    @field_validator("weight_side_slip")
    @classmethod
    def _weights_sum_to_one(cls, value: float, info: ValidationInfo) -> float:
        w1 = info.data.get("weight_yaw")
        if info.data.get("distribution") == "fixed" and w1 is not None:
            if abs(w1 + value - 1.0) > WEIGHT_SUM_TOLERANCE:
                raise _invalid(
                    "weight_yaw + weight_side_slip must be 1 for the fixed distribution "
                    f"(got {w1:g} + {value:g} = {w1 + value:g})",
                    ("weight_yaw",),
                )
        return value


class DycConfig(_Model):
    """Direct yaw-moment control by differential braking."""

    enabled: bool = Field(True, description="Whether the DYC acts.")
    yaw_rate_threshold_deg_s: float = Field(
        5.0,
        ge=0,
        description="The DYC acts only when | |r| - |r_des| | exceeds this (section 4.4.2) "
        "[deg/s].",
    )
    max_brake_torque_nm: float = Field(
        2000.0, gt=0, description="Command limit of the brake torque per wheel [N*m]."
    )


class RhoConfig(_Model):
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
            raise _invalid(f"chi breakpoints must be strictly increasing (got {value})")
        return value

    @field_validator("rho")
    @classmethod
    def _rho_matches_chi(cls, value: list[float], info: ValidationInfo) -> list[float]:
        chi = info.data.get("chi")
        if chi is not None and len(chi) != len(value):
            raise _invalid(
                f"rho must have one value per chi breakpoint ({len(chi)} breakpoints, "
                f"{len(value)} values)",
                ("chi",),
            )
        return value


class ControllerConfig(_Model):
    """The IVDC controller (thesis chapter 4): AFS + DYC integrated by rho(chi)."""

    name: str = Field(
        "controller", min_length=1, description="Controller name shown in the report."
    )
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
    sign_function: Literal["sgn", "sat", "exp"] = Field(
        "exp",
        description="Substitute of sgn() in the sliding-mode laws (eq. 4.35): sgn, sat, or "
        "(e^bs - 1)/(e^bs + 1).",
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
    rho_override: float | None = Field(
        None,
        ge=0,
        le=1,
        description="null, or a constant rho in [0, 1] used instead of rho(chi) "
        "(section 5.4: 1 = AFS only, 0 = DYC only) [-].",
    )


# --------------------------------------------------------------------------------------------
# Environment and integration
# --------------------------------------------------------------------------------------------


class RoadConfig(_Model):
    """The road surface."""

    mu: float = Field(
        0.9, gt=0, le=MAX_ROAD_MU, description="Road friction coefficient, in (0, 1.5] [-]."
    )


class SimulationConfig(_Model):
    """Fixed-step integration, controller sampling, output and spin-out detection."""

    dt_s: float = Field(0.001, gt=0, le=0.01, description="Integration time step [s].")
    controller_period_s: float | None = Field(
        None,
        gt=0,
        description="Controller sample period, a whole multiple of dt_s; null = every step [s].",
    )
    output_rate_hz: float = Field(
        200.0, gt=0, description="Sample rate of the recorded time series, at most 1/dt_s [Hz]."
    )
    spin_side_slip_deg: float = Field(
        30.0, gt=0, description="A run whose |body side slip| exceeds this has spun out [deg]."
    )
    spin_heading_deg: float = Field(
        float(rad2deg(SPINOUT_HEADING_CHANGE_RAD)), gt=0,
        description="An SwD run whose heading change exceeds this has spun out [deg].",
    )
    max_side_slip_abort_deg: float | None = Field(
        120.0,
        gt=0,
        description="A run stops when |body side slip| exceeds this; at least spin_side_slip_deg; "
        "null = never stop a spinning run early [deg].",
    )

    @field_validator("controller_period_s")
    @classmethod
    def _period_is_multiple_of_dt(cls, value: float | None, info: ValidationInfo):
        dt = info.data.get("dt_s")
        if value is None or dt is None:
            return value
        steps = round(value / dt)
        if steps < 1 or abs(steps * dt - value) > PERIOD_MULTIPLE_TOLERANCE * max(value, dt):
            raise _invalid(
                f"controller_period_s ({value:g}) must be a whole multiple of dt_s ({dt:g})",
                ("dt_s",),
            )
        return value

    @field_validator("output_rate_hz")
    @classmethod
    def _output_not_faster_than_steps(cls, value: float, info: ValidationInfo) -> float:
        dt = info.data.get("dt_s")
        if dt is not None and value * dt > 1.0 + PERIOD_MULTIPLE_TOLERANCE:
            raise _invalid(
                f"output_rate_hz ({value:g}) must be <= 1/dt_s ({1.0 / dt:g})", ("dt_s",)
            )
        return value

    @field_validator("max_side_slip_abort_deg")
    @classmethod
    def _abort_beyond_spin(cls, value: float | None, info: ValidationInfo) -> float | None:
        spin = info.data.get("spin_side_slip_deg")
        if spin is not None and value is not None and value < spin:
            raise _invalid(
                f"max_side_slip_abort_deg ({value:g}) must be >= spin_side_slip_deg ({spin:g})",
                ("spin_side_slip_deg",),
            )
        return value


# --------------------------------------------------------------------------------------------
# Procedures
# --------------------------------------------------------------------------------------------


class SisConfig(_Model):
    """Slowly increasing steer (49 CFR 571.126 S7.6): finds A, the handwheel angle at 0.3 g
    (defaults: the regulation's numbers, ``ivdc_bench.regulation.rules``)."""

    enabled: bool = Field(True, description="Whether the SIS runs.")
    speed_kph: float = Field(
        _SIS_SPEED_KPH, gt=0,
        description=f"Entry speed, {_SIS_SPEED_KPH:g} +/- {_SIS_SPEED_TOLERANCE_KPH:g} km/h in S7.6 [km/h].",
    )
    steer_rate_deg_s: float = Field(
        float(rad2deg(SIS_STEER_RATE_RAD_S)), gt=0, description="Handwheel ramp rate [deg/s]."
    )
    runs_per_direction: int = Field(
        SIS_RUNS_PER_DIRECTION, ge=1, description="Runs to the left and to the right [-]."
    )
    ramp_duration_s: float = Field(8.0, gt=0, description="Length of the handwheel ramp [s].")
    settle_s: float = Field(
        1.5, ge=0, description="Straight-ahead time before the ramp starts [s]."
    )
    target_g: float = Field(
        SIS_TARGET_G, gt=0, description="Lateral acceleration at which A is taken [g]."
    )
    fit_window_g: tuple[float, float] = Field(
        SIS_REGRESSION_WINDOW_G,
        description="Lateral-acceleration window of the regression of handwheel angle on lateral "
        "acceleration, [low, high] with 0 <= low < target_g < high [g].",
    )
    method: Literal["regression", "threshold"] = Field(
        "regression",
        description="regression (the regulation) or threshold: first crossing of target_g (the "
        "thesis).",
    )
    controller: Literal["on", "off"] = Field(
        "on", description="Controller state during the SIS (A is the vehicle's as tested, ESC on)."
    )

    @field_validator("fit_window_g")
    @classmethod
    def _window_around_target(cls, value: tuple[float, float], info: ValidationInfo):
        low, high = value
        if low < 0 or high <= low:
            raise _invalid(
                f"fit_window_g must be [low, high] with 0 <= low < high (got [{low:g}, {high:g}])"
            )
        target = info.data.get("target_g")
        if target is not None and not low < target < high:
            raise _invalid(
                f"fit_window_g [{low:g}, {high:g}] must contain target_g ({target:g}) strictly "
                "inside",
                ("target_g",),
            )
        return value


class SwdConfig(_Model):
    """Sine with dwell (49 CFR 571.126 S7.9, criteria S5.2); defaults: the regulation's numbers."""

    enabled: bool = Field(True, description="Whether the SwD series run.")
    speed_kph: float = Field(_SWD_SPEED_KPH, gt=0, description="Entry speed before coasting [km/h].")
    frequency_hz: float = Field(SWD_FREQUENCY_HZ, gt=0, description="Frequency of the sine [Hz].")
    dwell_s: float = Field(SWD_DWELL_S, ge=0, description="Dwell at the second peak [s].")
    settle_s: float = Field(1.5, ge=0, description="Straight-ahead time before the steer [s].")
    post_steer_s: float = Field(
        2.5, gt=0, description="Recorded time after the completion of steer [s]."
    )
    directions: Annotated[list[Direction], AfterValidator(_unique)] = Field(
        ["ccw", "cw"],
        min_length=1,
        description="Series by the direction of the first steer: ccw (left) then cw (right).",
    )
    vehicles: Annotated[list[SwdVehicle], AfterValidator(_unique)] = Field(
        ["controlled", "uncontrolled"],
        min_length=1,
        description="Vehicles swept: with the controller, and the uncontrolled baseline.",
    )
    amplitude_deg: float | None = Field(
        None,
        gt=0,
        description="A fixed A instead of the SIS result; null = A from the SIS [deg].",
    )
    fixed_amplitudes_deg: list[SwdAmplitudeDeg] | None = Field(
        None,
        min_length=1,
        description="Run exactly these handwheel amplitudes instead of the regulation series "
        f"1.5A, 2.0A, ...; each in (0, {SWD_AMPLITUDE_CAP_DEG:g}]; null = the regulation series [deg].",
    )
    longitudinal: Literal["coast", "hold"] = Field(
        "coast", description="Longitudinal driver: coast (the regulation) or hold speed_kph."
    )
    gate: bool = Field(
        True,
        description="Whether the SwD verdict gates the run: a failing controlled vehicle makes "
        "the CLI exit non-zero; false = report the verdict only.",
    )


class DlcConfig(_Model):
    """The thesis's open-loop double lane change (section 5.4, Table 5.3)."""

    enabled: bool = Field(True, description="Whether the DLC cases run.")
    speed_kph: float = Field(120.0, gt=0, description="Speed held throughout [km/h].")
    amplitude_deg: float = Field(600.0, gt=0, description="Handwheel amplitude [deg].")
    mu: float | None = Field(
        0.85,
        gt=0,
        le=MAX_ROAD_MU,
        description="Road mu of the DLC runs, overriding road.mu; null = road.mu [-].",
    )
    t_start_s: float = Field(1.0, ge=0, description="Start of the first lane change [s].")
    lane_change_s: float = Field(2.5, gt=0, description="Duration of one lane change [s].")
    hold_s: float = Field(1.22, ge=0, description="Straight hold between the two lane changes [s].")
    end_s: float = Field(
        10.0,
        gt=0,
        description="End of the run, at least t_start_s + 2*lane_change_s + hold_s (the end of "
        "steering) [s].",
    )
    cases: Annotated[list[DlcCase], AfterValidator(_unique)] = Field(
        ["none", "afs", "dyc", "afs_dyc"],
        min_length=1,
        description="Controller cases: none, AFS only, DYC only, AFS + DYC.",
    )

    @field_validator("end_s")
    @classmethod
    def _end_after_steering(cls, value: float, info: ValidationInfo) -> float:
        parts = [info.data.get(k) for k in ("t_start_s", "lane_change_s", "hold_s")]
        if all(p is not None for p in parts):
            t_start, lane_change, hold = parts
            steer_end = t_start + 2.0 * lane_change + hold
            if value < steer_end and not math.isclose(value, steer_end):
                raise _invalid(
                    f"end_s ({value:g}) must be >= t_start_s + 2*lane_change_s + hold_s "
                    f"({steer_end:g}), the end of steering",
                    ("t_start_s", "lane_change_s", "hold_s"),
                )
        return value


class SteeringRatioCase(_Model):
    """One run of the Table 3.3 steering-ratio study."""

    kind: Literal["constant", "ramp"] = Field(description="constant handwheel, or slowly increasing (ramp).")
    speed_kph: float = Field(gt=0, description="Speed held [km/h].")
    handwheel_deg: float | None = Field(None, gt=0, description="Constant handwheel angle (kind constant) [deg].")
    rate_deg_s: float | None = Field(None, gt=0, description="Handwheel rate (kind ramp) [deg/s].")

    @model_validator(mode="after")
    def _kind_has_its_value(self):
        if self.kind == "constant" and self.handwheel_deg is None:
            raise ValueError("a constant-handwheel case needs handwheel_deg")
        if self.kind == "ramp" and self.rate_deg_s is None:
            raise ValueError("a ramp case needs rate_deg_s")
        return self


class SteeringRatioStudy(_Model):
    """Table 3.3: steady-state ratio of handwheel to mean front road-wheel angle."""

    enabled: bool = Field(True, description="Whether the study runs.")
    duration_s: float = Field(15.0, gt=1, description="Length of each run [s].")
    cases: list[SteeringRatioCase] = Field(
        default_factory=lambda: [
            SteeringRatioCase(kind="constant", speed_kph=120, handwheel_deg=160),
            SteeringRatioCase(kind="constant", speed_kph=40, handwheel_deg=160),
            SteeringRatioCase(kind="ramp", speed_kph=120, rate_deg_s=2),
            SteeringRatioCase(kind="ramp", speed_kph=40, rate_deg_s=2),
        ],
        min_length=1, description="The runs (default: the four of Table 3.3).")


class CorneringStiffnessStudy(_Model):
    """Table 3.4: the bicycle reference (eq. 4.3) with four cornering-stiffness sets vs the plant."""

    enabled: bool = Field(True, description="Whether the study runs.")
    speed_kph: float = Field(120.0, gt=0, description="Speed held [km/h].")
    steer_rate_deg_s: float = Field(2.0, gt=0, description="Handwheel ramp rate [deg/s].")
    duration_s: float = Field(20.0, gt=1, description="Length of the ramp run [s].")
    static_slope_deg: float = Field(2.0, gt=0, le=10, description="Slip-angle span of the static-load slope [deg].")
    min_slip_deg: float = Field(0.05, gt=0, description="Below this axle slip angle F/alpha is singular: "
                                "the live set holds its last value, the mean excludes it [deg].")
    literature_n_per_rad: tuple[float, float] = Field((40000.0, 40000.0), description="The literature set C_f, C_r [N/rad].")

    @field_validator("literature_n_per_rad")
    @classmethod
    def _positive(cls, value):
        if min(value) <= 0:
            raise _invalid("both cornering stiffnesses must be > 0")
        return value


class AfsWeightStudy(_Model):
    """Table 4.2: SwD at a held speed, AFS weight w1 swept (w2 = 1 - w1), plus the uncontrolled row."""

    enabled: bool = Field(True, description="Whether the study runs.")
    speed_kph: float = Field(120.0, gt=0, description="Speed held [km/h].")
    amplitude_deg: float = Field(600.0, gt=0, description="SwD handwheel amplitude [deg] (a study, not the regulation).")
    frequency_hz: float = Field(SWD_FREQUENCY_HZ, gt=0, description="SwD frequency [Hz].")
    dwell_s: float = Field(SWD_DWELL_S, ge=0, description="SwD dwell [s].")
    settle_s: float = Field(1.5, ge=0, description="Straight driving before the steer [s].")
    post_steer_s: float = Field(3.0, gt=0, description="Run length after the steer [s].")
    weights_yaw: list[float] = Field(default_factory=lambda: [round(0.1 * i, 1) for i in range(11)],
                                     min_length=1, description="w1 values, each in [0, 1].")
    include_reference: bool = Field(True, description="Add the uncontrolled reference row.")

    @field_validator("weights_yaw")
    @classmethod
    def _in_unit_interval(cls, value):
        if any(not 0.0 <= w <= 1.0 for w in value):
            raise _invalid("every w1 must lie in [0, 1]")
        return value


class DlcStudyBase(_Model):
    """A DLC study of section 5.2 / 5.3: the thesis's open-loop profile at 200 deg."""

    enabled: bool = Field(True, description="Whether the study runs.")
    speed_kph: float = Field(120.0, gt=0, description="Speed held [km/h].")
    amplitude_deg: float = Field(200.0, gt=0, description="DLC handwheel amplitude [deg].")
    mu: float | None = Field(0.85, gt=0, le=MAX_ROAD_MU, description="Road mu; null = road.mu [-].")
    end_s: float = Field(10.0, gt=7.22, description="Run length [s] (steering ends at 7.22 s).")
    include_reference: bool = Field(True, description="Add the uncontrolled reference run.")


class TargetSideSlipStudy(DlcStudyBase):
    """Section 5.2: desired side slip = steady state (eq. 4.5) vs zero; AFS w = (0, 1), DYC on."""

    weight_yaw: float = Field(0.0, ge=0, le=1, description="AFS w1 (w2 = 1 - w1) [-].")
    dyc: bool = Field(True, description="Whether the DYC acts.")


class AfsDistributionStudy(DlcStudyBase):
    """Table 5.2: fixed AFS distribution (eq. 4.36) vs variable (eq. 5.2); DYC off."""

    weight_yaw: float = Field(0.9, ge=0, le=1, description="w1 of the fixed distribution (w2 = 1 - w1) [-].")
    dyc: bool = Field(False, description="Whether the DYC acts.")


class StudiesConfig(_Model):
    """The thesis's studies (issue: one-command configs); an absent section is not run."""

    steering_ratio: SteeringRatioStudy | None = Field(None, description="Table 3.3.")
    cornering_stiffness: CorneringStiffnessStudy | None = Field(None, description="Table 3.4.")
    afs_weights: AfsWeightStudy | None = Field(None, description="Table 4.2.")
    target_side_slip: TargetSideSlipStudy | None = Field(None, description="Section 5.2.")
    afs_distribution: AfsDistributionStudy | None = Field(None, description="Table 5.2.")


def _range(low_min=None):
    def check(value: tuple[float, float]) -> tuple[float, float]:
        lo, hi = value
        if lo > hi:
            raise _invalid(f"range [{lo:g}, {hi:g}] must have low <= high")
        if low_min is not None and lo < low_min:
            raise _invalid(f"range [{lo:g}, {hi:g}] must start at >= {low_min:g}")
        return value
    return AfterValidator(check)


class RobustnessConfig(_Model):
    """Monte-Carlo robustness: plant variants, the controller kept at its nominal parameters.

    Each sample is a vehicle drawn uniformly from the ranges; it gets its own SIS (A of the
    vehicle as tested) and the whole controlled SwD series; the sample passes when every run does.
    """

    enabled: bool = Field(True, description="Whether the study runs.")
    samples: int = Field(40, ge=1, le=100000, description="Number of plant samples.")
    seed: int = Field(2026, ge=0, description="Seed of the sampler (reproducible studies).")
    mu: Annotated[tuple[float, float], _range(0.05)] = Field((0.7, 1.0), description="Road mu range [-].")
    payload_kg: Annotated[tuple[float, float], _range(0.0)] = Field(
        (0.0, 250.0), description="Payload at the CG [kg]; FMVSS 126 S6.3 tests with up to 168 kg (driver, "
        "instruments); the range goes beyond it.")
    cornering_stiffness_scale: Annotated[tuple[float, float], _range(0.1)] = Field(
        (0.8, 1.2), description="Plant tire cornering stiffness x this [-].")
    peak_friction_scale: Annotated[tuple[float, float], _range(0.1)] = Field(
        (0.8, 1.2), description="Plant tire peak friction x this [-].")
    cg_height_offset_m: Annotated[tuple[float, float], _range()] = Field(
        (-0.05, 0.05), description="CG height change [m].")
    directions: Annotated[list[Direction], AfterValidator(_unique)] = Field(
        ["ccw", "cw"], min_length=1, description="SwD series run for every sample.")
    sis_runs_per_direction: int = Field(1, ge=1, description="SIS runs each way per sample.")
    confidence: float = Field(0.95, gt=0, lt=1, description="Level of the pass-rate confidence interval [-].")
    worst: int = Field(5, ge=1, description="How many worst samples the report lists.")


class ProceduresConfig(_Model):
    """The procedures to run; an absent (or null) section is not run."""

    sis: SisConfig | None = Field(None, description="Slowly increasing steer; null = not run.")
    swd: SwdConfig | None = Field(None, description="Sine with dwell; null = not run.")
    dlc: DlcConfig | None = Field(None, description="Double lane change; null = not run.")
    studies: StudiesConfig | None = Field(None, description="The thesis's studies; null = none.")
    robustness: RobustnessConfig | None = Field(None, description="Monte-Carlo robustness; null = not run.")


class OutputConfig(_Model):
    """Where results go."""

    directory: str | None = Field(
        None, min_length=1, description="Results directory; null = decided by the CLI."
    )


class BenchConfig(_Model):
    """A bench run: the vehicle, its controller, the road and the procedures."""

    name: str = Field(min_length=1, description="Name of the bench run, shown in the report.")
    description: str = Field("", description="Free text shown in the report.")
    vehicle: VehicleConfig = Field(description="The plant.")
    controller: ControllerConfig = Field(description="The controller under test.")
    road: RoadConfig = Field(default_factory=RoadConfig, description="The road surface.")
    regulation: Literal["fmvss126", "unece-r13h"] = Field(
        "fmvss126", description="Regulation whose wording the verdict cites."
    )
    simulation: SimulationConfig = Field(
        default_factory=SimulationConfig, description="Integration and spin-out settings."
    )
    procedures: ProceduresConfig = Field(
        default_factory=ProceduresConfig, description="Procedures to run."
    )
    output: OutputConfig = Field(default_factory=OutputConfig, description="Output settings.")
