"""Config schema of the ISO 7401 lateral transient response tests (``procedures.iso7401``):
the step input and the frequency response by a pulse or a random input
(:mod:`ivdc_bench.procedures.iso7401`; the standard's numbers: :mod:`ivdc_bench.regulation.iso7401`).

Units in the keys (km/h, deg, g, s, Hz); defaults the standard's numbers where it gives one.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field, model_validator

from ..regulation.iso7401 import (
    LATERAL_ACCELERATION_MPS2,
    MAX_FREQUENCY_HZ,
    PULSE_S,
    STEP_RAMP_S,
    TEST_SPEED_MPS,
)
from ..units import G, mps2kph
from .schema_base import ConfigModel, Direction, invalid, unique_entries

_SPEED_KPH = float(mps2kph(TEST_SPEED_MPS))
_LATERAL_ACCELERATION_G = round(LATERAL_ACCELERATION_MPS2 / G, 4)


class Iso7401StepConfig(ConfigModel):
    """The step input (ISO 7401, clause 10): a handwheel ramp to a held angle."""

    enabled: bool = Field(True, description="Whether the step runs.")
    amplitude_deg: float | None = Field(
        None, gt=0, description="The held handwheel angle; null = sized by the plant's linear bicycle for "
        "lateral_acceleration_g in the steady state [deg].")
    ramp_s: float = Field(STEP_RAMP_S, gt=0, description="Handwheel ramp from 0 to 100 % of the step [s].")
    settle_s: float = Field(1.0, ge=0.2, description="Straight-ahead time before the step [s].")
    hold_s: float = Field(4.0, gt=0, description="Time the angle is held after the ramp [s].")
    steady_s: float = Field(1.0, gt=0, description="The steady state: the mean over the hold's last steady_s [s].")

    @model_validator(mode="after")
    def _steady_inside_the_hold(self):
        if self.steady_s >= self.hold_s:
            raise invalid(f"steady_s ({self.steady_s:g} s) must be shorter than hold_s ({self.hold_s:g} s)",
                          ("hold_s",))
        return self


class Iso7401FrequencyConfig(ConfigModel):
    """The frequency response (ISO 7401, clauses 12 and 13): a triangular pulse or a random handwheel."""

    enabled: bool = Field(True, description="Whether the frequency response runs.")
    input: Literal["pulse", "random"] = Field("pulse", description="pulse (clause 13) or random (clause 12).")
    amplitude_deg: float | None = Field(
        None, gt=0, description="The pulse's peak, or the random input's RMS handwheel angle; null = the step's "
        "amplitude (pulse) or a third of it (random) [deg].")
    pulse_s: float = Field(PULSE_S, gt=0, description="Duration of the triangular pulse [s].")
    settle_s: float = Field(1.0, ge=0.2, description="Straight-ahead time before the input [s].")
    record_s: float = Field(8.0, gt=0, description="Recorded time after the pulse (the response decays in it) [s].")
    random_s: float = Field(60.0, gt=0, description="Duration of the random input [s].")
    segment_s: float = Field(8.0, gt=0, description="Length of the random input's averaged segments (Welch) [s].")
    max_frequency_hz: float = Field(MAX_FREQUENCY_HZ, gt=0, le=10.0,
                                    description="Highest frequency of the transfer functions [Hz].")
    frequency_step_hz: float = Field(0.05, gt=0, description="Frequency step of the pulse's transfer functions [Hz].")
    seed: int = Field(7401, ge=0, description="Seed of the random input's record.")

    @model_validator(mode="after")
    def _consistent(self):
        if self.input == "random" and 2.0 * self.segment_s > self.random_s:
            raise invalid(f"segment_s ({self.segment_s:g} s) must be at most half of random_s ({self.random_s:g} s): "
                          "the random input's spectra average at least three half-overlapping segments",
                          ("random_s",))
        if self.input == "random" and self.max_frequency_hz * self.segment_s < 4.0:
            raise invalid(f"segment_s ({self.segment_s:g} s) resolves {1.0 / self.segment_s:g} Hz: fewer than four "
                          f"frequencies up to max_frequency_hz ({self.max_frequency_hz:g} Hz)", ("max_frequency_hz",))
        if self.input == "pulse" and self.frequency_step_hz > self.max_frequency_hz / 4.0:
            raise invalid(f"frequency_step_hz ({self.frequency_step_hz:g} Hz) gives fewer than four frequencies up to "
                          f"max_frequency_hz ({self.max_frequency_hz:g} Hz)", ("max_frequency_hz",))
        if self.input == "pulse" and self.max_frequency_hz >= 2.0 / self.pulse_s:
            raise invalid(f"max_frequency_hz ({self.max_frequency_hz:g} Hz) must be below {2.0 / self.pulse_s:g} Hz, "
                          f"the first zero of a {self.pulse_s:g} s triangular pulse's spectrum", ("pulse_s",))
        return self


class Iso7401Config(ConfigModel):
    """ISO 7401 lateral transient response tests, with and without the controller."""

    enabled: bool = Field(True, description="Whether the ISO 7401 tests run.")
    speed_kph: float = Field(_SPEED_KPH, gt=0, description="Speed held by the driver [km/h].")
    lateral_acceleration_g: float = Field(
        _LATERAL_ACCELERATION_G, gt=0, le=1.0,
        description="Steady-state lateral acceleration the step is sized for (ISO 7401: 4 m/s^2) [g].")
    vehicles: Annotated[list[Literal["controlled", "uncontrolled"]], AfterValidator(unique_entries)] = Field(
        ["controlled", "uncontrolled"], min_length=1,
        description="With the controller, and without it (the controller observing only).")
    directions: Annotated[list[Direction], AfterValidator(unique_entries)] = Field(
        ["ccw", "cw"], min_length=1, description="Steer directions: ccw (left), cw (right).")
    step: Iso7401StepConfig = Field(default_factory=Iso7401StepConfig, description="The step input.")
    frequency_response: Iso7401FrequencyConfig = Field(
        default_factory=Iso7401FrequencyConfig, description="The frequency response (pulse or random input).")
