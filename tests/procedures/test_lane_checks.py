"""Cone strikes and the other lane-change checks on constructed trajectories with known answers."""

import numpy as np
import pytest

from ivdc_bench.procedures.lane_change import ladder_result, ladder_speeds_kph
from ivdc_bench.procedures.lane_checks import cone_strikes, lane_excursion, outline, outline_in_ground, path_error
from ivdc_bench.procedures.tracks import Lane

LENGTH, WIDTH, FRONT, LF = 4.6, 1.75, 0.9, 1.2
POINTS = outline(LENGTH, WIDTH, FRONT, LF)
LANE = Lane("gate", 10.0, 21.0, -1.0, 1.0)


def _straight(y_cg, heading=0.0, x0=-10.0, x1=40.0, n=501):
    x = np.linspace(x0, x1, n)
    return x, np.full(n, y_cg), np.full(n, heading)


def test_outline_corners():
    front, rear = LF + FRONT, LF + FRONT - LENGTH
    assert POINTS[:, 0].max() == pytest.approx(front) and POINTS[:, 0].min() == pytest.approx(rear)
    assert set(np.round(POINTS[:, 1], 9)) == {WIDTH / 2, -WIDTH / 2}
    X, Y = outline_in_ground(np.array([0.0]), np.array([0.0]), np.array([np.pi / 2]), POINTS)
    assert Y.max() == pytest.approx(front) and X.max() == pytest.approx(WIDTH / 2)   # heading 90 deg: nose to +y


@pytest.mark.parametrize("gap, struck", [(0.01, False), (-0.01, True)])
def test_a_corner_just_inside_or_just_outside_the_gate(gap, struck):
    """The car drives straight with its left side 1 cm inside (outside) the lane's left edge."""
    y_cg = LANE.left_m - WIDTH / 2 - gap
    (row,) = cone_strikes(*_straight(y_cg), POINTS, [LANE])
    assert row["struck"] is struck
    assert row["excursion_m"] == pytest.approx(-gap, abs=1e-9)


def test_a_yawing_car_strikes_with_its_rear_corner():
    """CG on the lane's centre line, heading 30 deg left: the rear right corner is
    ``rear sin 30 + W/2 cos 30`` right of the CG, beyond the lane's right edge at 1 m."""
    x, y, psi = _straight(0.0, heading=np.radians(30.0))
    (row,) = cone_strikes(x, y, psi, POINTS, [LANE])
    rear = LENGTH - LF - FRONT
    assert row["struck"]
    assert row["excursion_m"] == pytest.approx(rear * np.sin(np.radians(30)) + WIDTH / 2 * np.cos(np.radians(30))
                                               - 1.0, abs=1e-6)


def test_a_gate_between_two_samples_is_not_missed():
    """Samples 2 m apart and a 0.5 m gate between two of them: the crossings of its lines,
    interpolated, still find the corner outside the gate."""
    gate = Lane("short gate", 10.3, 10.8, -1.0, 1.0)
    x = np.arange(-10.0, 40.0, 2.0)
    y = np.full(x.shape, gate.left_m - WIDTH / 2 + 0.02)
    X, Y = outline_in_ground(x, y, np.zeros_like(x), POINTS[:1])   # the front left corner only
    assert not ((X >= gate.x_start_m) & (X <= gate.x_end_m)).any()
    assert lane_excursion(X, Y, gate) == pytest.approx(0.02)


def test_a_lane_never_reached_gives_nan():
    x, y, psi = _straight(0.0, x1=0.0)
    (row,) = cone_strikes(x, y, psi, POINTS, [LANE])
    assert np.isnan(row["excursion_m"]) and row["struck"] is False


def test_path_error_is_lateral_offset_from_the_path():
    path = np.stack([np.linspace(0, 100, 1001), np.linspace(0, 100, 1001) * 0.01])
    assert path_error(np.array([50.0]), np.array([1.2]), path) == pytest.approx([0.7])


def test_ladder_stops_after_two_consecutive_failures():
    v = [50, 52, 54, 56, 58, 60, 62]
    assert ladder_result(v, [True, False, True, False, False, True, True], 2) == {
        "highest_passed_kph": 54, "stopped_at_kph": 58, "n_runs": 5}
    assert ladder_result(v, [False, False, True, True, True, True, True], 2)["highest_passed_kph"] is None
    assert ladder_result(v, [True] * 7, 2) == {"highest_passed_kph": 62, "stopped_at_kph": None, "n_runs": 7}


def test_ladder_speeds():
    class L:
        start_kph, step_kph, max_kph = 50.0, 5.0, 66.0
    assert ladder_speeds_kph(L) == [50.0, 55.0, 60.0, 65.0]
