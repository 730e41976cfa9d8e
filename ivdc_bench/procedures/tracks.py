"""Cone tracks of the closed-loop lane changes (ISO 3888-1, ISO 3888-2) from their config data.

A track is the config's sections laid along x from the entry gate (x = 0); y = 0 is the entry
lane's centre line, y to the left (ISO 8855). A section with a lane is bounded by cones on both
sides; its width and lateral position follow from the vehicle width as the config gives them
(:class:`ivdc_bench.config.schema_lane_change.TrackSectionConfig`); a section without one is
the open ground the car changes lanes over.

The driver's path (:func:`centre_path`) is his line through each lane (its centre, or the inside
line along the edge toward the lane changes) joined over each open section by a half-cosine,
straight before the entry gate (the run-up) and after the exit gate.
"""

from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np

#: Spacing of the path's points along its arc [m] (the driver interpolates between them).
PATH_SPACING_M = 0.1
#: The path runs on this far beyond the end of a run, so the driver's preview point never
#: falls off it [m].
PATH_MARGIN_M = 100.0


class Lane(NamedTuple):
    """A coned lane: from ``x_start_m`` to ``x_end_m``, between ``right_m`` and ``left_m`` [m]."""

    name: str
    x_start_m: float
    x_end_m: float
    right_m: float
    left_m: float

    @property
    def width_m(self) -> float:
        return self.left_m - self.right_m

    @property
    def centre_m(self) -> float:
        return 0.5 * (self.left_m + self.right_m)


class Track(NamedTuple):
    name: str
    vehicle_width_m: float
    sections: tuple        # (name, x_start_m, x_end_m) of every section in driving order
    lanes: tuple           # the coned sections' Lane
    length_m: float        # entry gate to exit gate
    cones_per_lane_edge: int


def lane_width(section, vehicle_width_m: float) -> float:
    """``a W + b`` within the section's [min, max] [m]."""
    w = section.lane_width_per_vehicle_width * vehicle_width_m + section.lane_width_plus_m
    if section.lane_width_min_m is not None:
        w = max(w, section.lane_width_min_m)
    if section.lane_width_max_m is not None:
        w = min(w, section.lane_width_max_m)
    return float(w)


def track_from_config(track_cfg, vehicle_width_m: float) -> Track:
    """The :class:`Track` of a validated ``TrackConfig`` for a car ``vehicle_width_m`` wide."""
    entry_width = lane_width(track_cfg.sections[0], vehicle_width_m)
    entry_right = -0.5 * entry_width
    x, sections, lanes = 0.0, [], []
    for sec in track_cfg.sections:
        x_end = x + sec.length_m
        sections.append((sec.name, x, x_end))
        if sec.lane_width_per_vehicle_width is not None:
            right = entry_right + sec.right_edge_per_entry_width * entry_width + sec.right_edge_plus_m
            lanes.append(Lane(sec.name, x, x_end, right, right + lane_width(sec, vehicle_width_m)))
        x = x_end
    return Track(track_cfg.name, float(vehicle_width_m), tuple(sections), tuple(lanes), x,
                 track_cfg.cones_per_lane_edge)


def line_offsets(track: Track, clearance_m: Optional[float]) -> list:
    """The lateral position [m] of the driver's line in each lane: the lane's centre
    (``clearance_m`` None), or the "inside line": the body ``clearance_m`` from the lane's edge
    on the side of the lane changes next to it (both on one side; otherwise the centre), which
    shortens the lane changes. The clearance is capped at the lane's free width per side."""
    lanes = track.lanes
    out = []
    for k, lane in enumerate(lanes):
        if clearance_m is None:
            out.append(lane.centre_m)
            continue
        sides = {np.sign(other.centre_m - lane.centre_m) for other in (lanes[k - 1] if k else None,
                                                                      lanes[k + 1] if k + 1 < len(lanes) else None)
                 if other is not None and other.centre_m != lane.centre_m}
        free = 0.5 * (lane.width_m - track.vehicle_width_m)
        shift = max(0.0, free - min(clearance_m, free))
        out.append(lane.centre_m + shift * sides.pop() if len(sides) == 1 else lane.centre_m)
    return out


def centre_line(track: Track, x_m, clearance_m: Optional[float] = None) -> np.ndarray:
    """y [m] of the driver's line at ground x [m]: the line's position in a lane
    (:func:`line_offsets`), a half-cosine from one lane's to the next over the open section
    between them, the entry lane's before the track and the exit lane's after it."""
    x = np.asarray(x_m, float)
    lanes, ys = track.lanes, line_offsets(track, clearance_m)
    y = np.full(x.shape, ys[0])
    for k, (a, b) in enumerate(zip(lanes[:-1], lanes[1:])):
        x0, x1 = a.x_end_m, b.x_start_m
        u = np.clip((x - x0) / max(x1 - x0, 1e-9), 0.0, 1.0)
        y = np.where(x >= x0, ys[k] + (ys[k + 1] - ys[k]) * 0.5 * (1.0 - np.cos(np.pi * u)), y)
    return y


def centre_path(track: Track, start_x_m: float, end_x_m: float, clearance_m: Optional[float] = None,
                ds_m: float = PATH_SPACING_M) -> np.ndarray:
    """The driver's line (:func:`centre_line`) from ``start_x_m`` to ``end_x_m`` +
    :data:`PATH_MARGIN_M` as (2, m) points, x and y [m], at equal arc-length spacing ``ds_m``."""
    x = np.arange(start_x_m, end_x_m + PATH_MARGIN_M, 0.01)
    y = centre_line(track, x, clearance_m)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    grid = np.arange(0.0, s[-1], ds_m)
    return np.stack([np.interp(grid, s, x), np.interp(grid, s, y)])


def cones(track: Track) -> np.ndarray:
    """(k, 2) cone positions x, y [m]: ``cones_per_lane_edge`` evenly along each edge of each
    lane (the lane's edges are the tangents to the cones' bases; we draw the cones' centres on
    the edge)."""
    out = []
    for lane in track.lanes:
        for x in np.linspace(lane.x_start_m, lane.x_end_m, track.cones_per_lane_edge):
            out += [(x, lane.right_m), (x, lane.left_m)]
    return np.asarray(out, float)


def track_summary(track: Track) -> dict:
    """The track as plain data, for the summary and the report."""
    return {"name": track.name, "vehicle_width_m": track.vehicle_width_m, "length_m": track.length_m,
            "sections": [{"name": n, "x_start_m": a, "x_end_m": b} for n, a, b in track.sections],
            "lanes": [{"name": ln.name, "x_start_m": ln.x_start_m, "x_end_m": ln.x_end_m, "right_m": ln.right_m,
                       "left_m": ln.left_m, "width_m": ln.width_m} for ln in track.lanes],
            "cones": cones(track).tolist()}
