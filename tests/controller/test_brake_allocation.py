"""Wheel selection and torques of eqs. 4.30-4.33: Appendix C's four cases (the thesis's forms,
codes 1, 1), and the two errata the bench corrects."""

import numpy as np
import pytest

from ivdc_bench.controller.brake_allocation import AS_CHOSEN, CLIPPED, brake_torques

D, LF, RW = 1.4376, 1.2247, 0.285
LF_, RF_, LR_, RR_ = range(4)


@pytest.mark.parametrize("over, steer, wheel", [
    (+1, +1, RF_),  # oversteer, left turn -> right front (eq. 4.32)
    (+1, -1, LF_),  # oversteer, right turn -> left front (eq. 4.33)
    (-1, +1, LR_),  # understeer, left turn -> left rear (eq. 4.30)
    (-1, -1, RR_),  # understeer, right turn -> right rear (eq. 4.31)
])
def test_one_wheel_per_case(over, steer, wheel):
    delta = 0.05 * steer
    t = np.array(brake_torques(0.1 * over, -800.0 * over * steer, delta, D / 2, LF, RW, 1e9, 1, 1)[:4])
    assert np.count_nonzero(t) == 1 and t[wheel] > 0
    if wheel in (LR_, RR_):
        assert t[wheel] == pytest.approx(2 * RW / D * 800.0)
    else:
        assert t[wheel] == pytest.approx(RW / (D / 2 * np.cos(delta) - LF * np.sin(delta)) * 800.0)


def test_torque_is_capped_at_the_command_limit():
    *torques, guard, capped = brake_torques(0.1, -1e6, 0.05, D / 2, LF, RW, 2000.0, 0, 0)
    assert max(torques) == 2000.0 and capped == 1.0
    *torques, guard, capped = brake_torques(0.1, -100.0, 0.05, D / 2, LF, RW, 2000.0, 0, 0)
    assert max(torques) < 2000.0 and capped == 0.0


def test_no_braking_when_neither_over_nor_understeer():
    assert not any(brake_torques(0.0, 500.0, 0.1, D / 2, LF, RW, 1e9, 0, 0)[:4])


# --- The two errata, on constructed states -------------------------------------------------
from ivdc_bench.controller.brake_allocation import (  # noqa: E402
    LEVER_CORRECTED,
    LEVER_THESIS,
    SELECT_APPENDIX_C,
    SELECT_MOMENT_SIGN,
    front_lever_arm,
)


def test_wheel_selection_at_the_swd_reversal():
    """Steer already right (delta < 0), the car still yawing left too fast (oversteer), the
    controller asks for a clockwise moment (M < 0): the right front wheel makes it. Appendix C
    takes the side from the steer alone, the left front, which would add to the yaw: the guard
    does not brake it (the one place the appendix_c mode differs from the thesis's dfbrk)."""
    delta, m = -0.05, -800.0
    by_sign = np.array(brake_torques(0.1, m, delta, D / 2, LF, RW, 1e9, SELECT_MOMENT_SIGN, LEVER_CORRECTED)[:4])
    *thesis, guard, _ = brake_torques(0.1, m, delta, D / 2, LF, RW, 1e9, SELECT_APPENDIX_C, LEVER_THESIS)
    assert by_sign[RF_] > 0 and np.count_nonzero(by_sign) == 1
    assert guard == CLIPPED and not any(thesis)
    # the same steer-sign choice with the request's sign brakes the left front, as dfbrk
    *thesis, guard, _ = brake_torques(0.1, -m, delta, D / 2, LF, RW, 1e9, SELECT_APPENDIX_C, LEVER_THESIS)
    assert guard == AS_CHOSEN and thesis[LF_] > 0 and np.count_nonzero(thesis) == 1


def test_front_lever_arm_of_each_wheel_in_a_left_and_a_right_turn():
    """A braking force F on a front wheel at (l_f, +-d/2), along the wheel steered by delta,
    makes the yaw moment F (d/2 cos delta -+ l_f sin delta) (left / right wheel)."""
    for delta in (0.3, -0.3):
        for left in (True, False):
            y = D / 2 if left else -D / 2
            f = (-np.cos(delta), -np.sin(delta))            # braking force direction, unit
            moment = LF * f[1] - y * f[0]                     # M_z = x F_y - y F_x
            arm = front_lever_arm(delta, left, D / 2, LF, LEVER_CORRECTED)
            assert abs(moment) == pytest.approx(arm)
    # the thesis's form is the left wheel's: right for the outer wheel of a right turn,
    # wrong for the outer (right) wheel of a left turn
    assert front_lever_arm(-0.3, True, D / 2, LF, LEVER_THESIS) == pytest.approx(
        front_lever_arm(-0.3, True, D / 2, LF, LEVER_CORRECTED))
    assert front_lever_arm(0.3, False, D / 2, LF, LEVER_THESIS) < 0.5 * front_lever_arm(0.3, False, D / 2, LF,
                                                                                         LEVER_CORRECTED)


# --- The guard: the brakes never make a moment against the request ------------------------
import itertools  # noqa: E402

from hypothesis import event, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from ivdc_bench.controller.brake_allocation import MIN_FRONT_ARM_SHARE, TO_REAR  # noqa: E402

LR_M = 1.4373


def delivered_moment(torques, delta, half_track, lf, lr, radius):
    """The yaw moment the four brake torques make [N m], from the geometry alone: a braking force
    T / R_w at each contact point (front wheels at (l_f, +-d/2) steered by delta, rear wheels at
    (-l_r, +-d/2)), against the wheel's heading, M_z = x F_y - y F_x."""
    total = 0.0
    for w, t in enumerate(torques):
        x = lf if w < 2 else -lr
        y = half_track if w % 2 == 0 else -half_track
        heading = delta if w < 2 else 0.0
        f = t / radius
        total += x * (-f * np.sin(heading)) - y * (-f * np.cos(heading))
    return total


def check_allocation(over, moment, delta, half_track, lf, cap, selection, lever):
    *torques, guard, capped = brake_torques(over, moment, delta, half_track, lf, RW, cap, selection, lever)
    assert all(0.0 <= t <= cap for t in torques) and np.count_nonzero(torques) <= 1
    m = delivered_moment(torques, delta, half_track, lf, LR_M, RW)
    assert m * moment >= 0.0, (m, moment, np.degrees(delta), selection, lever)       # never against it
    if m == 0.0:
        assert guard == CLIPPED or moment == 0.0 or over == 0.0, (moment, np.degrees(delta), guard)
    if guard == CLIPPED:
        assert not any(torques)
    return guard, m


@settings(max_examples=1000, deadline=None)
@given(over=st.sampled_from([-0.2, -1e-3, 1e-3, 0.2]),
       moment=st.floats(1.0, 2e5) | st.floats(-2e5, -1.0),
       delta_deg=st.floats(-45.0, 45.0),
       half_track=st.floats(0.6, 0.9), lf=st.floats(0.9, 1.6),
       cap=st.sampled_from([500.0, 2000.0, 1e9]),
       selection=st.sampled_from([SELECT_MOMENT_SIGN, SELECT_APPENDIX_C]),
       lever=st.sampled_from([LEVER_CORRECTED, LEVER_THESIS]))
def test_the_delivered_moment_never_opposes_the_request(over, moment, delta_deg, half_track, lf, cap, selection,
                                                        lever):
    guard, _ = check_allocation(over, moment, np.radians(delta_deg), half_track, lf, cap, selection, lever)
    event(f"selection {selection}, guard {guard}")


def test_the_guard_on_a_grid_of_steer_angles():
    """Every 0.25 deg of road-wheel angle from -45 to 45, both signs of the moment and of the
    oversteer measure, every wheel selection and lever, on the default car: never against the
    request; the guard acts only beyond the front arm's floor (moment_sign) or where the
    steer-sign wheel would oppose the request (appendix_c)."""
    counts = {}
    for deg, over, moment, sel, lever in itertools.product(np.arange(-45.0, 45.01, 0.25), (-0.1, 0.1),
                                                           (-1500.0, 1500.0), (SELECT_MOMENT_SIGN, SELECT_APPENDIX_C),
                                                           (LEVER_CORRECTED, LEVER_THESIS)):
        guard, _ = check_allocation(over, moment, np.radians(deg), D / 2, LF, 2000.0, sel, lever)
        counts[(sel, guard)] = counts.get((sel, guard), 0) + 1
        if sel == SELECT_MOMENT_SIGN:
            assert guard != CLIPPED
            if over > 0:
                arm = front_lever_arm(np.radians(deg), moment > 0, D / 2, LF, LEVER_CORRECTED)
                assert (guard == TO_REAR) == (arm < MIN_FRONT_ARM_SHARE * D / 2)
    # on the default car the floor is reached at 27.5 deg: beyond it on the inside of the steer
    assert counts[(SELECT_MOMENT_SIGN, TO_REAR)] > 0 and counts[(SELECT_APPENDIX_C, CLIPPED)] > 0
    assert counts[(SELECT_MOMENT_SIGN, AS_CHOSEN)] > counts[(SELECT_MOMENT_SIGN, TO_REAR)]


def test_the_issue_case_32_deg_goes_to_the_rear_wheel():
    """32 deg of steer to the left, oversteer, +1000 N m asked: braking the left front wheel (the
    moment_sign selection's) would make about -1000 N m; the left rear wheel makes +1000."""
    delta = np.radians(32.0)
    assert front_lever_arm(delta, True, D / 2, LF, LEVER_CORRECTED) < 0.0
    *torques, guard, capped = brake_torques(0.1, 1000.0, delta, D / 2, LF, RW, 2000.0, SELECT_MOMENT_SIGN,
                                            LEVER_CORRECTED)
    assert guard == TO_REAR and torques[LR_] > 0 and np.count_nonzero(torques) == 1
    assert delivered_moment(torques, delta, D / 2, LF, LR_M, RW) == pytest.approx(1000.0)
    # the threshold angle of the default car
    floor = MIN_FRONT_ARM_SHARE * D / 2
    angles = np.radians(np.arange(0.0, 45.0, 0.01))
    first = angles[np.argmax([front_lever_arm(a, True, D / 2, LF, LEVER_CORRECTED) < floor for a in angles])]
    assert np.degrees(first) == pytest.approx(27.5, abs=0.05)
    assert np.degrees(np.arctan(D / (2 * LF))) == pytest.approx(30.4, abs=0.05)


def test_appendix_c_does_not_brake_a_wheel_against_the_request():
    """Appendix C, understeer in a left turn: the inner rear (left) wheel; asked for a clockwise
    moment it would turn the car the other way: clipped. At delta = 0 dfbrk brakes nothing."""
    *torques, guard, _ = brake_torques(-0.1, -800.0, 0.05, D / 2, LF, RW, 2000.0, SELECT_APPENDIX_C, LEVER_THESIS)
    assert guard == CLIPPED and not any(torques)
    *torques, guard, _ = brake_torques(-0.1, 800.0, 0.05, D / 2, LF, RW, 2000.0, SELECT_APPENDIX_C, LEVER_THESIS)
    assert guard == AS_CHOSEN and torques[LR_] > 0
    assert brake_torques(0.1, 800.0, 0.0, D / 2, LF, RW, 2000.0, SELECT_APPENDIX_C, LEVER_THESIS)[4] == CLIPPED
