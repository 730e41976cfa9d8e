"""Schema of the tolerances of ``ivdc-bench validate-model`` (ISO 19364 / ISO 19365 corridors).

The standards leave the tolerance values to the parties (the manufacturer and the technical
service); the defaults below are the bench's, shipped in ``configs/validation/tolerances.yaml``
with ``defaults: true``, and every verdict that uses them says so. A tolerance file may set any
subset of the keys (the rest keep these defaults); unknown keys are refused, with the file and
the key path (:func:`ivdc_bench.measured.validate_model.load_tolerances`).

Units are in the keys (deg, deg/s, g, %, m), as everywhere in the configs; a variable's corridor
set to null is not judged. What a corridor is: docs/validate_model.md.
"""

from __future__ import annotations

from pydantic import Field, ValidationInfo, field_validator

from .schema_base import ConfigModel, invalid

#: ISO 19364 / ISO 19365: at least three physical runs per manoeuvre and direction.
MIN_RUNS_STANDARD = 3


class TimeCorridor(ConfigModel):
    """A corridor around the model's time history: at each instant the model's values within
    +/- ``shift_s`` (a timing tolerance), widened by ``abs`` (the key's unit) plus ``rel`` times
    the model's largest |value| over the window."""

    abs: float = Field(ge=0, description="Absolute half-width, in the unit the key names (deg, deg/s, g).")
    rel: float = Field(0.0, ge=0, le=1, description="Half-width as a fraction of the model's largest |value| "
                                                    "over the window [-].")
    shift_s: float = Field(0.0, ge=0, le=0.5, description="Timing tolerance: the model's curve shifted up to this "
                                                          "either way [s].")


class CrossCorridor(ConfigModel):
    """A corridor around the model's cross plot against lateral acceleration: at each lateral
    acceleration the model's values within +/- ``shift_g``, widened by ``abs`` (the key's unit)
    plus ``rel`` times the model's |value| there."""

    abs: float = Field(ge=0, description="Absolute half-width, in the unit the key names (deg, deg/s).")
    rel: float = Field(0.0, ge=0, le=1, description="Half-width as a fraction of the model's |value| at that "
                                                    "lateral acceleration [-].")
    shift_g: float = Field(0.0, ge=0, le=0.2, description="Lateral-acceleration tolerance: the model's curve "
                                                          "shifted up to this either way [g].")


class MetricTolerance(ConfigModel):
    """A scalar's tolerance: |measured - model| <= ``abs`` (the key's unit) + ``rel`` |model|."""

    abs: float = Field(ge=0, description="Absolute tolerance, in the unit the key names.")
    rel: float = Field(0.0, ge=0, le=1, description="Relative tolerance, a fraction of the model's value [-].")


class SwdTimeHistories(ConfigModel):
    """ISO 19365: the time histories compared, each a corridor (null: not judged)."""

    yaw_rate_deg_s: TimeCorridor | None = Field(TimeCorridor(abs=1.0, rel=0.08, shift_s=0.02),
                                                description="Yaw rate (S7.11.2 filtered, zeroed).")
    lateral_acceleration_g: TimeCorridor | None = Field(TimeCorridor(abs=0.03, rel=0.08, shift_s=0.02),
                                                        description="Lateral acceleration (S7.11.3: filtered, "
                                                                    "roll corrected, zeroed).")
    handwheel_deg: TimeCorridor | None = Field(TimeCorridor(abs=1.0, rel=0.02, shift_s=0.01),
                                               description="Handwheel angle (S7.11.1); replayed, so a check of "
                                                           "the input, not of the model.")


class SwdMetrics(ConfigModel):
    """ISO 19365: the S7.11 metrics of each run, measured against the model's (null: not judged)."""

    peak_yaw_rate_deg_s: MetricTolerance | None = Field(MetricTolerance(abs=1.5, rel=0.08),
                                                        description="First yaw-rate peak after the reversal.")
    ratio_1_pct: MetricTolerance | None = Field(MetricTolerance(abs=5.0),
                                                description="Yaw-rate ratio at COS + 1.00 s, in percentage points.")
    ratio_175_pct: MetricTolerance | None = Field(MetricTolerance(abs=5.0),
                                                  description="Yaw-rate ratio at COS + 1.75 s, in percentage points.")
    lateral_displacement_m: MetricTolerance | None = Field(MetricTolerance(abs=0.10, rel=0.05),
                                                           description="Lateral displacement at BOS + 1.07 s.")


class SwdTolerances(ConfigModel):
    """Sine with dwell (ISO 19365)."""

    window_before_bos_s: float = Field(0.0, ge=0, le=2.0, description="The compared window starts this long "
                                                                      "before BOS [s].")
    window_after_cos_s: float = Field(1.75, gt=0, le=5.0, description="The compared window ends this long after "
                                                                      "COS (1.75 s: the last instant S5.2 "
                                                                      "judges) [s].")
    time_histories: SwdTimeHistories = Field(SwdTimeHistories(), description="The compared time histories.")
    metrics: SwdMetrics = Field(SwdMetrics(), description="The compared S7.11 metrics.")


class SisCrossPlots(ConfigModel):
    """ISO 19364: the cross plots against lateral acceleration (null: not judged; side slip and
    roll only where the log has the channel)."""

    handwheel_deg: CrossCorridor | None = Field(CrossCorridor(abs=1.5, rel=0.06, shift_g=0.01),
                                                description="Handwheel angle against lateral acceleration.")
    yaw_rate_deg_s: CrossCorridor | None = Field(CrossCorridor(abs=0.5, rel=0.06, shift_g=0.01),
                                                 description="Yaw rate against lateral acceleration.")
    side_slip_deg: CrossCorridor | None = Field(CrossCorridor(abs=0.25, rel=0.15, shift_g=0.01),
                                                description="Side-slip angle against lateral acceleration.")
    roll_deg: CrossCorridor | None = Field(CrossCorridor(abs=0.25, rel=0.15, shift_g=0.01),
                                           description="Roll angle against lateral acceleration.")


class SisMetrics(ConfigModel):
    """The SIS run's figure measured against the model's (null: not judged)."""

    a_deg: MetricTolerance | None = Field(MetricTolerance(abs=1.0, rel=0.05),
                                          description="The run's A: handwheel angle at 0.3 g (S7.6.1 regression).")


class SisTolerances(ConfigModel):
    """Slowly increasing steer / steady state (ISO 19364)."""

    ay_min_g: float = Field(0.1, ge=0, lt=1.0, description="The cross plots are compared from this |lateral "
                                                           "acceleration| [g] ...")
    ay_max_g: float = Field(0.6, gt=0, le=1.5, description="... to this one, or to the lower of the measured and "
                                                           "modelled largest |lateral acceleration| less "
                                                           "0.02 g when that is lower [g].")
    cross_plots: SisCrossPlots = Field(SisCrossPlots(), description="The compared cross plots.")
    metrics: SisMetrics = Field(SisMetrics(), description="The compared figures.")

    @field_validator("ay_max_g")
    @classmethod
    def _above_min(cls, value: float, info: ValidationInfo) -> float:
        low = info.data.get("ay_min_g")
        if low is not None and value <= low:
            raise invalid(f"ay_max_g ({value:g}) must be above ay_min_g ({low:g})", ("ay_min_g",))
        return value


class ModelValidationTolerances(ConfigModel):
    """The tolerances of ``ivdc-bench validate-model``."""

    name: str = Field("validate-model tolerances", min_length=1, description="Shown in the report.")
    description: str | None = Field(None, description="Where the values come from (an agreement, a standard's "
                                                      "annex, the bench's defaults).")
    defaults: bool = Field(False, description="True: these are the bench's default values, not values agreed "
                                              "between the parties; the verdict says so.")
    min_runs: int = Field(MIN_RUNS_STANDARD, ge=MIN_RUNS_STANDARD, le=100,
                          description="Runs needed per manoeuvre and direction (ISO 19364 / 19365: at least 3).")
    sis: SisTolerances = Field(SisTolerances(), description="Slowly increasing steer (ISO 19364).")
    swd: SwdTolerances = Field(SwdTolerances(), description="Sine with dwell (ISO 19365).")
