"""Config schema of the closed-loop lane changes (ISO 3888-1 double lane change, ISO 3888-2
obstacle avoidance): the track as data, the preview driver, the entry-speed ladder.

Units in the keys (m, s, deg, km/h, g); :mod:`ivdc_bench.procedures.lane_change` converts them.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field, ValidationInfo, field_validator, model_validator

from .schema_base import MAX_ROAD_MU, ConfigModel, invalid, unique_entries

LaneChangeCase = Literal["none", "afs", "dyc", "afs_dyc"]


class TrackSectionConfig(ConfigModel):
    """One section of the track along x. A section with a lane (``lane_width_per_vehicle_width``
    given) is bounded by cones; one without is open ground between two lanes. The lane's width
    is ``lane_width_per_vehicle_width * W + lane_width_plus_m`` within
    [``lane_width_min_m``, ``lane_width_max_m``] (W: ``vehicle.body.width_m``); its right edge
    lies ``right_edge_per_entry_width * b_1 + right_edge_plus_m`` to the left of the entry
    lane's right edge (b_1: the entry lane's width)."""

    name: str = Field(min_length=1, description="Name of the section, shown in the report.")
    length_m: float = Field(gt=0, description="Length of the section along the track [m].")
    lane_width_per_vehicle_width: float | None = Field(
        None, gt=0, description="Lane width per vehicle width; null = no lane (no cones) [-]."
    )
    lane_width_plus_m: float = Field(0.0, description="Lane width added to the multiple of W [m].")
    lane_width_min_m: float | None = Field(None, gt=0, description="Lane at least this wide; null = no floor [m].")
    lane_width_max_m: float | None = Field(None, gt=0, description="Lane at most this wide; null = no cap [m].")
    right_edge_per_entry_width: float = Field(
        0.0, description="Right edge's offset to the left of the entry lane's right edge, per entry-lane width [-]."
    )
    right_edge_plus_m: float = Field(
        0.0, description="Right edge's offset to the left of the entry lane's right edge, added [m]."
    )


class TrackConfig(ConfigModel):
    """A cone track from the entry gate (x = 0) on; y = 0 is the entry lane's centre line."""

    name: str = Field(min_length=1, description="Name of the track (the standard and its edition).")
    sections: list[TrackSectionConfig] = Field(
        min_length=3, description="Sections in driving order; the first (entry) and last (exit) have lanes."
    )
    cones_per_lane_edge: int = Field(
        3, ge=2, description="Cones drawn along each lane edge, evenly from its start to its end [-]."
    )

    @field_validator("sections")
    @classmethod
    def _entry_and_exit_lanes(cls, value: list[TrackSectionConfig]):
        for where, sec in (("first", value[0]), ("last", value[-1])):
            if sec.lane_width_per_vehicle_width is None:
                raise invalid(f"the {where} section ({sec.name}) must have a lane (lane_width_per_vehicle_width)")
        if value[0].right_edge_per_entry_width != 0.0 or value[0].right_edge_plus_m != 0.0:
            raise invalid("the entry lane's right edge is the reference: its right_edge_* must be 0")
        for sec in value:
            lo, hi = sec.lane_width_min_m, sec.lane_width_max_m
            if lo is not None and hi is not None and lo > hi:
                raise invalid(f"section {sec.name}: lane_width_min_m ({lo:g}) must be <= lane_width_max_m ({hi:g})")
        return value


class PathDriverConfig(ConfigModel):
    """The preview path follower (:mod:`ivdc_bench.plant.driver`): aims at one point of the path
    ahead and steers onto the arc through it, with a human's lag and handwheel limits."""

    preview_time_s: float = Field(gt=0, description="Preview time T_p: the aim point lies v T_p ahead [s].")
    min_preview_m: float = Field(gt=0, description="Shortest preview distance L_min [m].")
    gain: float = Field(gt=0, description="Gain G on the arc's road-wheel angle [-].")
    understeer_gradient_deg_per_g: float = Field(
        ge=0, description="Understeer gradient of the driver's internal model of the car [deg/g]."
    )
    lag_s: float = Field(ge=0, description="Neuromuscular lag of the driver's hands [s].")
    max_rate_deg_s: float = Field(gt=0, description="Largest handwheel rate the driver reaches [deg/s].")
    max_angle_deg: float = Field(gt=0, description="Largest handwheel angle the driver reaches [deg].")
    line_clearance_m: float | None = Field(
        None, ge=0, description="His line through a lane: null = its centre; a number = the inside line, the "
        "body this far from the lane's edge on the side of the lane changes next to it [m].",
    )


class SpeedLadderConfig(ConfigModel):
    """Entry speeds: from ``start_kph`` up by ``step_kph`` until ``stop_after_failures``
    consecutive runs fail (or ``max_kph``); the result is the highest speed passed below them."""

    start_kph: float = Field(gt=0, description="First entry speed [km/h].")
    step_kph: float = Field(gt=0, description="Step between entry speeds [km/h].")
    max_kph: float = Field(gt=0, description="No entry speed above this [km/h].")
    stop_after_failures: int = Field(2, ge=1, description="Consecutive failures that end a ladder [-].")

    @field_validator("max_kph")
    @classmethod
    def _max_above_start(cls, value: float, info: ValidationInfo) -> float:
        start = info.data.get("start_kph")
        if start is not None and value < start:
            raise invalid(f"max_kph ({value:g}) must be >= start_kph ({start:g})", ("start_kph",))
        return value


class LaneChangeConfig(ConfigModel):
    """A closed-loop lane change: a driver steers through the cone track at each entry speed of
    the ladder, for each controller case and road; a run passes when it strikes no cone and
    does not spin."""

    enabled: bool = Field(True, description="Whether the lane change runs.")
    track: TrackConfig = Field(description="The cone track.")
    driver: PathDriverConfig = Field(description="The preview driver.")
    speed_mode: Literal["hold", "release"] = Field(
        description="hold: the driver holds the entry speed; release: he releases the throttle at the "
        "entry gate (ISO 3888-2) and the car coasts."
    )
    ladder: SpeedLadderConfig = Field(description="The entry-speed ladder.")
    cases: Annotated[list[LaneChangeCase], AfterValidator(unique_entries)] = Field(
        ["none", "afs", "dyc", "afs_dyc"], min_length=1,
        description="Controller cases: none (observes only), AFS only, DYC only, AFS + DYC (the IVDC).",
    )
    mu: Annotated[list[Annotated[float, Field(gt=0, le=MAX_ROAD_MU)]], AfterValidator(unique_entries)] = Field(
        min_length=1, description="Roads: one ladder per road mu and case [-]."
    )
    run_up_m: float = Field(30.0, gt=0, description="Straight run-up on the entry lane before the entry gate [m].")
    run_out_m: float = Field(30.0, ge=0, description="Run beyond the exit gate (still judged for a spin) [m].")

    @model_validator(mode="after")
    def _run_up_covers_the_car(self):
        if self.run_up_m < 10.0:
            raise invalid(f"run_up_m ({self.run_up_m:g}) must be >= 10 m: the car starts straight on the entry lane "
                          "with all of its body before the gate", ("run_up_m",))
        return self
