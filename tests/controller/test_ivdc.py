"""The ECU step: its small kernels (eqs. 4.2, 4.34, 4.36, 5.2) and the step on constructed states."""

import numpy as np
import pytest

from ivdc_bench.controller import ivdc
from ivdc_bench.controller import references as ref
from ivdc_bench.units import DEG


def test_side_slip_estimate_is_forward_euler_of_eq_4_1():
    assert ref.side_slip_estimate(0.01, 0.2, 1e-3) == pytest.approx(0.0102)


def test_moment_shares_eq_4_34():
    assert ivdc.afs_share(1000.0, 0.7) == pytest.approx(700.0)
    assert ivdc.dyc_share(1000.0, 0.7) == pytest.approx(300.0)


def test_afs_blend_fixed_eq_4_36_and_variable_eq_5_2():
    assert ivdc.afs_blend(0.02, 0.04, 0.25, False, 0.3, 0.7) == pytest.approx(0.3 * 0.02 + 0.7 * 0.04)
    assert ivdc.afs_blend(0.02, 0.04, 0.25, True, 0.3, 0.7) == pytest.approx(0.75 * 0.02 + 0.25 * 0.04)


def _step(controller_factory, hw, r, ay, vx, n_periods=1, afs_due=True, dyc=True):
    params = controller_factory(1)
    c = ivdc.record(params, 1)[0]
    mem, out = np.zeros(ivdc.N_MEMORY), np.zeros(ivdc.N_OUTPUTS)
    chi, rho = np.asarray(params.rho_chi, float), np.asarray(params.rho_values, float)
    for _ in range(n_periods):
        ivdc.controller_step(mem, hw, r, ay, vx, 1e-3, c, chi, rho, out, afs_due, dyc, True)
    return mem, out, c


def test_straight_driving_commands_nothing(controller_factory):
    mem, out, _ = _step(controller_factory, 0.0, 0.0, 0.0, 22.0, n_periods=100)
    assert out[ivdc.O_AFS] == 0.0 and not out[ivdc.O_BRAKE:ivdc.O_BRAKE + 4].any()
    assert out[ivdc.O_DYC_ACTIVE] == 0.0 and mem[ivdc.M_BETA_EST] == 0.0


def test_targets_and_bounds_on_a_constructed_state(controller_factory):
    vx, hw = 22.0, 60 * DEG
    _, out, c = _step(controller_factory, hw, 0.0, 0.0, vx)
    delta = hw / c.steering_ratio
    want = ref.bounded(ref.desired_yaw_rate(delta, vx, c.mass_kg, c.lf_m, c.lr_m, c.cf_n_per_rad, c.cr_n_per_rad),
                       ref.yaw_rate_bound(c.mu_estimate, vx))
    assert out[ivdc.O_R_DES] == pytest.approx(want)
    assert out[ivdc.O_R_DES] == pytest.approx(0.85 * 0.9 * 9.80665 / vx)     # at the friction bound
    assert abs(out[ivdc.O_BETA_DES]) <= c.side_slip_bound_rad


def test_oversteer_in_a_left_turn_brakes_the_outer_front_wheel(controller_factory):
    """|r| well above |r_desired| (a spinning car) turning left: the DYC brakes RF (Appendix C)."""
    vx, hw = 22.0, 30 * DEG
    _, out, _ = _step(controller_factory, hw, 1.0, 0.0, vx)      # 1 rad/s >> the bound 0.34 rad/s
    assert out[ivdc.O_DYC_ACTIVE] == 1.0
    brakes = out[ivdc.O_BRAKE:ivdc.O_BRAKE + 4]
    assert brakes[1] > 0 and brakes[0] == brakes[2] == brakes[3] == 0.0
