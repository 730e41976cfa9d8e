"""The ECU step: its small kernels (eqs. 4.2, 4.34, 4.36, 5.2) and the step on constructed states."""

import numpy as np
import pytest

from ivdc_bench.controller import ivdc
from ivdc_bench.controller import params as cparams
from ivdc_bench.controller import references as ref
from ivdc_bench.units import DEG

#: The constructed states are one ECU period from rest: the desired yaw rate unfiltered (the
#: default controller filters it, and a filter starting from zero would hide the target).
#: The ECU without the bench's filters and fade-ins, so a constructed state acts within one or two periods.
UNFILTERED = {"yaw_rate_target_filter_s": 0.0, "side_slip_target_filter_s": 0.0, "stability_index_filter_s": 0.0,
              "dyc_engagement_ramp_rad_s": 0.0}


def test_side_slip_estimate_is_forward_euler_of_eq_4_1():
    assert ref.side_slip_estimate(0.01, 0.2, 1e-3) == pytest.approx(0.0102)


def test_moment_shares_eq_4_34():
    assert ivdc.afs_share(1000.0, 0.7) == pytest.approx(700.0)
    assert ivdc.dyc_share(1000.0, 0.7) == pytest.approx(300.0)


def test_afs_blend_fixed_eq_4_36_and_variable_eq_5_2():
    assert ivdc.afs_blend(0.02, 0.04, 0.25, False, 0.3, 0.7) == pytest.approx(0.3 * 0.02 + 0.7 * 0.04)
    assert ivdc.afs_blend(0.02, 0.04, 0.25, True, 0.3, 0.7) == pytest.approx(0.75 * 0.02 + 0.25 * 0.04)


def _step(controller_factory, hw, r, ay, vx, n_periods=1, afs_due=True, dyc=True):
    params = controller_factory(1)._replace(**UNFILTERED)
    c = cparams.record(params, 1)[0]
    mem, out = np.zeros(ivdc.N_MEMORY), np.zeros(ivdc.N_OUTPUTS)
    chi, rho = np.asarray(params.rho_chi, float), np.asarray(params.rho_values, float)
    for _ in range(n_periods):
        mem[ivdc.M_CORRECTION_PREV] = out[ivdc.O_AFS]       # an actuator that applies the command
        ivdc.controller_step(mem, hw, r, ay, vx, 1e-3, c, chi, rho, out, afs_due, afs_due, dyc, True)
    return mem, out, c


def test_straight_driving_commands_nothing(controller_factory):
    mem, out, _ = _step(controller_factory, 0.0, 0.0, 0.0, 22.0, n_periods=100)
    assert out[ivdc.O_AFS] == 0.0 and not out[ivdc.O_BRAKE:ivdc.O_BRAKE + 4].any()
    assert out[ivdc.O_DYC_ACTIVE] == 0.0 and mem[ivdc.M_BETA_EST] == 0.0


def test_targets_and_bounds_on_a_constructed_state(controller_factory):
    vx, hw = 22.0, 90 * DEG
    _, out, c = _step(controller_factory, hw, 0.0, 0.0, vx)
    delta = hw / c.steering_ratio
    want = ref.bounded(ref.reference_yaw_rate(delta, vx, c.lf_m + c.lr_m, c.reference_understeer_rad_per_mps2),
                       ref.yaw_rate_bound(c.mu_estimate, vx))
    assert out[ivdc.O_R_DES] == pytest.approx(want)
    assert out[ivdc.O_R_DES] == pytest.approx(0.85 * 0.9 * 9.80665 / vx)     # at the friction bound
    assert abs(out[ivdc.O_BETA_DES]) <= c.side_slip_bound_rad


def test_oversteer_in_a_left_turn_brakes_the_outer_front_wheel(controller_factory):
    """|r| well above |r_desired| (a spinning car) turning left: the DYC brakes RF (Appendix C)."""
    vx, hw = 22.0, 30 * DEG
    # Two periods, so that the desired side slip's rate is that of a held steer (zero).
    _, out, _ = _step(controller_factory, hw, 1.0, 0.0, vx, n_periods=2)   # 1 rad/s >> the bound 0.34 rad/s
    assert out[ivdc.O_DYC_ACTIVE] == 1.0
    brakes = out[ivdc.O_BRAKE:ivdc.O_BRAKE + 4]
    assert brakes[1] > 0 and brakes[0] == brakes[2] == brakes[3] == 0.0


def _ecu(controller_factory, **changes):
    params = controller_factory(1)._replace(**{**UNFILTERED, **changes})
    return (cparams.record(params, 1)[0], np.asarray(params.rho_chi, float), np.asarray(params.rho_values, float))


def test_anti_windup_holds_the_integrators_while_the_afs_is_saturated(controller_factory):
    for anti_windup, moves in ((True, False), (False, True)):
        c, chi, rho = _ecu(controller_factory, anti_windup=anti_windup, afs_deadband_rad_s=0.0)
        mem, out = np.zeros(ivdc.N_MEMORY), np.zeros(ivdc.N_OUTPUTS)
        out[ivdc.O_AFS] = 0.2                        # the last command ...
        mem[ivdc.M_CORRECTION_PREV] = 0.05           # ... of which the actuator applied only this
        mem[ivdc.M_YAW_ANGLE_ERR] = 0.01
        ivdc.controller_step(mem, 60 * DEG, 0.5, 5.0, 22.0, 1e-3, c, chi, rho, out, True, True, True, True)
        assert (mem[ivdc.M_YAW_ANGLE_ERR] != 0.01) == moves


def _integrates(controller_factory, command, applied, brakes_short=0.0, afs_acts=True, dyc_acts=True,
                anti_windup=True):
    """One ECU period of a car oversteering in a left turn, the AFS engaged (no deadband), from
    a constructed memory: whether the two integrators moved (both, or neither)."""
    c, chi, rho = _ecu(controller_factory, anti_windup=anti_windup, afs_deadband_rad_s=0.0)
    mem, out = np.zeros(ivdc.N_MEMORY), np.zeros(ivdc.N_OUTPUTS)
    out[ivdc.O_AFS] = command                     # the last command ...
    mem[ivdc.M_CORRECTION_PREV] = applied         # ... and where the actuator has got to
    mem[ivdc.M_BRAKES_SHORT] = brakes_short
    mem[ivdc.M_YAW_ANGLE_ERR], mem[ivdc.M_ITSM] = 0.01, 0.02
    ivdc.controller_step(mem, 60 * DEG, 0.5, 5.0, 22.0, 1e-3, c, chi, rho, out, afs_acts, True, dyc_acts, True)
    moved = (mem[ivdc.M_YAW_ANGLE_ERR] != 0.01, mem[ivdc.M_ITSM] != 0.02)
    assert moved[0] == moved[1]
    return moved[0]


def test_anti_windup_each_saturation_alone_holds_the_integrators(controller_factory):
    """The production authority (10 deg, 300 deg/s: 0.3 deg in a 1 ms period). None saturated:
    the integrators integrate; the angle limit alone, the rate limit alone, the brakes' shortfall
    alone each hold them; without anti-windup nothing holds them."""
    c, _, _ = _ecu(controller_factory)
    lim, step = c.afs_max_angle_rad, c.afs_max_rate_rad_s * 1e-3
    assert lim == pytest.approx(10 * DEG) and step == pytest.approx(0.3 * DEG)
    assert _integrates(controller_factory, 0.05, 0.05)                         # none
    assert _integrates(controller_factory, 0.05, 0.05 - 0.9 * step)            # within one rate step
    assert not _integrates(controller_factory, lim + 0.01, lim)                # angle only (applied at the limit)
    assert not _integrates(controller_factory, 0.05, 0.05 - 1.5 * step)        # rate only
    assert not _integrates(controller_factory, -0.05, -0.05 + 1.5 * step)      # rate only, the other way
    assert not _integrates(controller_factory, 0.05, 0.05, brakes_short=1.0)   # brakes only
    # a saturation of an actuator that does not act is none
    assert _integrates(controller_factory, 0.05, 0.0, afs_acts=False)
    assert _integrates(controller_factory, 0.05, 0.05, brakes_short=1.0, dyc_acts=False)
    for case in ((lim + 0.01, lim, 0.0), (0.05, 0.0, 0.0), (0.05, 0.05, 1.0)):
        assert _integrates(controller_factory, *case, anti_windup=False)


def test_the_brakes_shortfall_is_remembered_from_the_allocation(controller_factory):
    """An allocation at the torque cap sets the memory that holds the integrators next period;
    one within the cap clears it (a 1000 N m cap, which the default setting's moment far beyond the
    bound exceeds)."""
    c, chi, rho = _ecu(controller_factory, afs_deadband_rad_s=0.0, max_brake_torque_nm=1000.0)
    for r, short in ((1.0, 1.0), (0.30, 0.0)):      # far beyond the bound / just past the DYC threshold
        mem, out = np.zeros(ivdc.N_MEMORY), np.zeros(ivdc.N_OUTPUTS)
        mem[ivdc.M_BRAKES_SHORT] = 1.0 - short
        for _ in range(2):
            ivdc.controller_step(mem, 30 * DEG, r, 0.0, 22.0, 1e-3, c, chi, rho, out, True, True, True, True)
        brakes = out[ivdc.O_BRAKE:ivdc.O_BRAKE + 4]
        assert out[ivdc.O_DYC_ACTIVE] == 1.0
        assert (brakes.max() == c.max_brake_torque_nm) == bool(short)
        assert mem[ivdc.M_BRAKES_SHORT] == short


def test_understeer_deadband_leaves_the_linear_range_but_corrects_oversteer(controller_factory):
    c, chi, rho = _ecu(controller_factory, afs_deadband_rad_s=5 * DEG)
    vx, hw = 22.0, 40 * DEG
    delta = hw / c.steering_ratio
    r_des = ref.reference_yaw_rate(delta, vx, c.lf_m + c.lr_m, c.reference_understeer_rad_per_mps2)
    for r, acts in ((r_des - 3 * DEG, False), (r_des - 8 * DEG, True), (r_des + 1 * DEG, True)):
        mem, out = np.zeros(ivdc.N_MEMORY), np.zeros(ivdc.N_OUTPUTS)
        ivdc.controller_step(mem, hw, r, vx * r, vx, 1e-3, c, chi, rho, out, True, True, False, True)
        assert (out[ivdc.O_AFS] != 0.0) == acts, (r - r_des) / DEG


def test_afs_engagement_switches_or_fades_in_at_the_deadband_edges():
    db, w = 5 * DEG, 1.5 * DEG
    # The switch (w = 0): oversteer always, understeer only beyond the deadband.
    assert ivdc.afs_engagement(0.1 * DEG, db, 0.0, 0.0) == 1.0
    assert ivdc.afs_engagement(-4.9 * DEG, db, 0.0, 0.0) == 0.0
    assert ivdc.afs_engagement(-5.1 * DEG, db, 0.0, 0.0) == 1.0
    # The fade-in: linear over w of oversteer and over w past the deadband, nothing in between.
    assert ivdc.afs_engagement(0.75 * DEG, db, w, 0.0) == pytest.approx(0.5)
    assert ivdc.afs_engagement(2.0 * DEG, db, w, 0.0) == 1.0
    assert ivdc.afs_engagement(0.0, db, w, 0.0) == 0.0
    assert ivdc.afs_engagement(-3.0 * DEG, db, w, 0.0) == 0.0
    assert ivdc.afs_engagement(-5.75 * DEG, db, w, 0.0) == pytest.approx(0.5)
    assert ivdc.afs_engagement(-7.0 * DEG, db, w, 0.0) == 1.0
    # Continuous in the yaw-rate error: no step anywhere on a fine sweep.
    u = np.linspace(-10, 5, 30001) * DEG
    e = np.array([ivdc.afs_engagement(x, db, w, 0.0) for x in u])
    assert np.max(np.abs(np.diff(e))) < 2 * (u[1] - u[0]) / w
    # The oversteer deadband: no correction of an oversteer within it, the fade-in from its edge.
    od = 0.5 * DEG
    assert ivdc.afs_engagement(0.4 * DEG, db, w, od) == 0.0
    assert ivdc.afs_engagement(0.5 * DEG + 0.75 * DEG, db, w, od) == pytest.approx(0.5)
    assert ivdc.afs_engagement(0.6 * DEG, db, 0.0, od) == 1.0
    assert ivdc.afs_engagement(-5.75 * DEG, db, w, od) == pytest.approx(0.5)       # understeer as before
    e = np.array([ivdc.afs_engagement(x, db, w, od) for x in u])
    assert np.max(np.abs(np.diff(e))) < 2 * (u[1] - u[0]) / w


def test_dyc_engagement_switches_or_fades_in_past_its_threshold():
    thr, w = 4 * DEG, 2 * DEG
    for sign in (1.0, -1.0):                        # | |r| - |r_des| |: oversteer and understeer alike
        assert ivdc.dyc_engagement(sign * 3.9 * DEG, thr, 0.0) == 0.0
        assert ivdc.dyc_engagement(sign * 4.1 * DEG, thr, 0.0) == 1.0     # the thesis's switch
        assert ivdc.dyc_engagement(sign * 4.0 * DEG, thr, w) == 0.0
        assert ivdc.dyc_engagement(sign * 5.0 * DEG, thr, w) == pytest.approx(0.5)
        assert ivdc.dyc_engagement(sign * 7.0 * DEG, thr, w) == 1.0
    u = np.linspace(-10, 10, 40001) * DEG
    e = np.array([ivdc.dyc_engagement(x, thr, w) for x in u])
    assert np.max(np.abs(np.diff(e))) < 2 * (u[1] - u[0]) / w          # continuous: no step


def test_the_brakes_take_what_a_saturated_afs_cannot(controller_factory):
    """AFS saturated with a clockwise correction short of its command: the DYC's moment gets the
    shortfall's yaw moment 2 l_f C_f (delta_cmd - delta_applied), and brakes a right wheel."""
    for residual in (True, False):
        c, chi, rho = _ecu(controller_factory, afs_residual_to_dyc=residual, afs_deadband_rad_s=0.0)
        mem, out = np.zeros(ivdc.N_MEMORY), np.zeros(ivdc.N_OUTPUTS)
        out[ivdc.O_AFS], mem[ivdc.M_CORRECTION_PREV] = -0.30, -0.17    # 7.4 deg short, clockwise
        r_des = 0.3
        ivdc.controller_step(mem, 100 * DEG, r_des + 0.02, 22.0 * r_des, 22.0, 1e-3, c, chi, rho, out,
                             True, True, True, True)
        right = out[ivdc.O_BRAKE + 1] + out[ivdc.O_BRAKE + 3]
        assert (right > 0) == residual
        if residual:
            assert out[ivdc.O_M_DYC] < -0.5 * ivdc.afs_residual_moment(0.13, c.lf_m, c.cf_n_per_rad)


def test_the_target_filter_is_a_first_order_lag(controller_factory):
    tau, dt = 0.1, 1e-3
    assert ref.first_order_filter(0.0, 1.0, tau, dt) == pytest.approx(dt / (tau + dt))
    y = 0.0
    for _ in range(100):                       # one time constant of steps
        y = ref.first_order_filter(y, 1.0, tau, dt)
    assert y == pytest.approx(1 - np.exp(-1), abs=0.01)
