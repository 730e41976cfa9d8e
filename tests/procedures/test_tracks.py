"""The ISO 3888 tracks of configs/iso3888_1.yaml and configs/iso3888_2.yaml against the
standards' numbers, and the driver's path through them."""

from pathlib import Path

import numpy as np
import pytest

from ivdc_bench.config import load_config
from ivdc_bench.procedures import tracks

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _track(name, width_m):
    cfg = load_config(CONFIGS / name).config
    return tracks.track_from_config(cfg.procedures.lane_change.track, width_m)


@pytest.mark.parametrize("width", [1.75, 2.2])
def test_iso_3888_2_track(width):
    """ISO 3888-2:2011, 4.1 and Table 1: sections 12, 13.5, 11, 12.5, 12 m (61 m in all); lanes
    1.1 W + 0.25, W + 1 and 1.3 W + 0.25 (at least 3 m) wide; lane 3's right edge 1 m left of
    lane 1's left edge; the exit lane's right edge in line with the entry lane's."""
    t = _track("iso3888_2.yaml", width)
    assert [b - a for _, a, b in t.sections] == pytest.approx([12.0, 13.5, 11.0, 12.5, 12.0])
    assert t.length_m == pytest.approx(61.0)
    entry, offset, exit_ = t.lanes
    assert entry.width_m == pytest.approx(1.1 * width + 0.25)
    assert offset.width_m == pytest.approx(width + 1.0)
    assert exit_.width_m == pytest.approx(max(1.3 * width + 0.25, 3.0))
    assert entry.centre_m == pytest.approx(0.0)
    assert offset.right_m - entry.left_m == pytest.approx(1.0)
    assert exit_.right_m == pytest.approx(entry.right_m)
    assert (offset.x_start_m, offset.x_end_m) == pytest.approx((25.5, 36.5))
    assert (exit_.x_start_m, exit_.x_end_m) == pytest.approx((49.0, 61.0))


def test_iso_3888_1_track():
    """ISO 3888-1:2018, 4.1 and Figure 1: sections 15, 30, 25, 25, 15 m (110 m); lanes
    1.1 W + 0.25, 1.2 W + 0.25 and 1.3 W + 0.25 wide; lateral offset 3.5 m (right edge to right
    edge, our reading); the exit lane's right edge in line with the entry lane's."""
    width = 1.75
    t = _track("iso3888_1.yaml", width)
    assert [b - a for _, a, b in t.sections] == pytest.approx([15.0, 30.0, 25.0, 25.0, 15.0])
    assert t.length_m == pytest.approx(110.0)
    entry, side, exit_ = t.lanes
    assert [ln.width_m for ln in t.lanes] == pytest.approx([1.1 * width + 0.25, 1.2 * width + 0.25, 1.3 * width + 0.25])
    assert side.right_m - entry.right_m == pytest.approx(3.5)
    assert exit_.right_m == pytest.approx(entry.right_m)
    assert (side.x_start_m, side.x_end_m, exit_.x_start_m) == pytest.approx((45.0, 70.0, 95.0))


def test_the_path_runs_through_the_lane_centres_at_equal_spacing():
    t = _track("iso3888_2.yaml", 1.75)
    path = tracks.centre_path(t, -30.0, 90.0)
    step = np.hypot(np.diff(path[0]), np.diff(path[1]))
    assert step == pytest.approx(tracks.PATH_SPACING_M, rel=1e-3)
    for lane in t.lanes:
        inside = (path[0] >= lane.x_start_m) & (path[0] <= lane.x_end_m)
        assert path[1][inside] == pytest.approx(lane.centre_m, abs=1e-9)
    between = (path[0] > t.lanes[0].x_end_m) & (path[0] < t.lanes[1].x_start_m)
    assert np.all(np.diff(path[1][between]) > 0)          # one monotonic lane change to the left
    assert path[0][0] == pytest.approx(-30.0)
    assert path[0][-1] > 90.0 + tracks.PATH_MARGIN_M - 1.0


def test_the_inside_line_keeps_its_clearance_toward_the_lane_changes():
    """Entry lane: on its left edge side (the change goes left); offset lane: its right side
    (it is entered from and left to the right); exit lane: its left side."""
    width, clearance = 1.75, 0.1
    t = _track("iso3888_2.yaml", width)
    ys = tracks.line_offsets(t, clearance)
    entry, offset, exit_ = t.lanes
    assert ys[0] == pytest.approx(entry.left_m - clearance - width / 2)
    assert ys[1] == pytest.approx(offset.right_m + clearance + width / 2)
    assert ys[2] == pytest.approx(exit_.left_m - clearance - width / 2)
    assert tracks.line_offsets(t, None) == pytest.approx([ln.centre_m for ln in t.lanes])


def test_cones_stand_on_the_lane_edges():
    t = _track("iso3888_2.yaml", 1.75)
    c = tracks.cones(t)
    assert len(c) == 2 * t.cones_per_lane_edge * len(t.lanes)
    for lane in t.lanes:
        mine = c[(c[:, 0] >= lane.x_start_m) & (c[:, 0] <= lane.x_end_m)]
        assert set(np.round(mine[:, 1], 9)) == {round(lane.right_m, 9), round(lane.left_m, 9)}
