"""The side-slip estimator: the thesis's integral (eqs. 4.1-4.2) and the bounded complementary
filter, roll and bank compensated, against the plant's true side slip."""

import numpy as np
import pytest

from ivdc_bench.config import load_config
from ivdc_bench.controller import references as ref
from ivdc_bench.procedures import maneuvers
from ivdc_bench.procedures.context import context_from_config, make_batch, simulate
from ivdc_bench.units import DEG, KPH, G

CONFIG = "configs/fmvss126.yaml"
M, LF, LR, CR = 1300.0, 1.2247, 1.4373, 40000.0
BANK_5_PCT_DEG = float(np.degrees(np.arctan(0.05)))


def test_the_integral_is_eqs_4_1_and_4_2():
    beta, rate = ref.side_slip_estimator(0.01, 4.0, 0.1, 20.0, 1e-3, False, 0.4, np.inf, 0.0, M, LF, LR, CR)
    assert rate == pytest.approx(4.0 / 20.0 - 0.1) and beta == pytest.approx(0.01 + rate * 1e-3)


def test_the_roll_compensation_inverts_the_accelerometer():
    """A steady turn: the sensor reads a cos(phi) + g sin(phi) with phi = R a (the roll gradient);
    the estimate recovers phi and a to the small-angle approximation's order."""
    grad = 3.73 * DEG / G
    for a in (2.0, 6.0, -7.5):
        phi = grad * a
        sensor = a * np.cos(phi) + G * np.sin(phi)
        phi_hat = ref.roll_angle_estimate(sensor, grad)
        assert phi_hat == pytest.approx(phi, rel=2e-3)
        assert ref.roll_compensated_ay(sensor, phi_hat) == pytest.approx(a, rel=1e-4)


def test_the_model_side_slip_is_eq_4_5_at_the_desired_yaw_rate():
    vx, delta, ku = 22.0, 0.02, 0.0035
    r = ref.reference_yaw_rate(delta, vx, LF + LR, ku)
    assert ref.steady_state_side_slip(r, vx, vx * r, M, LF, LR, CR) == pytest.approx(
        (LR - LF * M * vx ** 2 / (2 * CR * (LF + LR))) / (LF + LR + ku * vx ** 2) * delta)


def test_the_complementary_filter_is_bounded_by_tau_times_a_rate_bias():
    """beta' = b + (beta_model - beta) / tau settles at beta_model + tau b, for any period."""
    for dt in (1e-3, 0.05):
        beta, tau, b, model = 0.0, 0.4, 0.02, -0.03
        for _ in range(int(20.0 / dt)):
            beta = ref.complementary_side_slip(beta, b, model, tau, dt)
        assert beta == pytest.approx(model + tau * b, rel=1e-6)
    # the time constant: tau in steady driving, 2 tau when the rate is the transient rate, <= 20 tau
    assert ref.estimator_time_constant(0.4, 0.0, 3 * DEG) == pytest.approx(0.4)
    assert ref.estimator_time_constant(0.4, -3 * DEG, 3 * DEG) == pytest.approx(0.8)
    assert ref.estimator_time_constant(0.4, 1.0, 3 * DEG) == pytest.approx(0.4 / ref.MODEL_MIN_WEIGHT)
    assert ref.estimator_time_constant(0.4, 1.0, np.inf) == pytest.approx(0.4)


def _turns(hw_rad, overrides=(), t_end=22.0):
    """Runs at 80 km/h (speed held, controller observing) with the handwheels ``hw_rad`` (ramped
    in over 0.5-2 s); their recorded signals."""
    cfg = load_config(CONFIG, list(overrides)).config
    ctx = context_from_config(cfg)
    hw = np.asarray(hw_rad, float)
    prof = maneuvers.Profile(maneuvers.constant_handwheel, {"angle_rad": hw}, t_start_s=0.5, ramp_s=1.5)
    batch, params = make_batch(ctx, prof, [str(i) for i in range(hw.size)], speed_mps=80 * KPH, hold_speed=True,
                               mu=0.9, afs=False, dyc=False, t_end_s=t_end)
    return simulate(ctx, batch, params), ctx


def _handwheel(ay_g, ctx):
    """About the handwheel of a steady turn at ``ay_g`` and 80 km/h (the plant's linear gradient,
    a little more toward the limit)."""
    v = 80 * KPH
    a = abs(ay_g) * G
    k = ctx.plant_understeer_rad_per_mps2 * (1 + 1.1 * max(abs(ay_g) - 0.4, 0.0))
    return np.sign(ay_g) * ctx.vehicle.steering_ratio * ((ctx.vehicle.lf_m + ctx.vehicle.lr_m) * a / v ** 2 + k * a)


def _errors_after(resp, t_s):
    s = resp.signals
    k = np.searchsorted(s["time_s"], t_s)
    return (s["side_slip_est_rad"][:, k] - s["side_slip_rad"][:, k]) / DEG, s["ay_mps2"][:, k] / G


def test_after_20_s_of_steady_turning_the_error_is_below_1_deg():
    """80 km/h, 0.43 and 0.62 g, both directions, 20 s after the steer ramp: within 1 deg of the
    plant's true side slip (0.15 and 0.66 deg measured: the linear model's error as the tires
    curve). The thesis's integral is 10 deg and more off."""
    ctx = context_from_config(load_config(CONFIG).config)
    hw = [_handwheel(a, ctx) for a in (0.43, 0.62, -0.62)]
    resp, _ = _turns(hw)
    err, ay = _errors_after(resp, 22.0)
    assert np.abs(ay) == pytest.approx([0.43, 0.62, 0.62], abs=0.03)
    assert np.all(np.abs(err) < 1.0), err
    assert np.all(resp.outcome == np.array(["ok"] * 3))
    old, _ = _turns(hw, ["controller.side_slip_estimator.method=integral"])
    err_old, _ = _errors_after(old, 22.0)
    assert np.all(np.abs(err_old) > 10.0), err_old


def test_on_a_5_pct_bank_the_error_is_below_1_5_deg():
    """A 5 % bank (the right side lower), 80 km/h: straight (the handwheel that holds r = 0, by one
    secant step), and turning at 0.4 g each way; 20 s on: within 1.5 deg (measured 0.6 straight,
    0.8 into the adverse slope, 0.1 into the favourable one). The bank's bias of the kinematic
    rate, g sin(bank) / v_x, leaves about tau times it."""
    bank = [f"road.bank_deg={BANK_5_PCT_DEG}"]
    ctx = context_from_config(load_config(CONFIG, bank).config)
    probe, _ = _turns([0.0, -2.0 * DEG], bank, t_end=10.0)
    r0, r1 = probe.signals["yaw_rate_rad_s"][:, -1]
    straight = -r0 * (-2.0 * DEG) / (r1 - r0)
    resp, _ = _turns([straight, _handwheel(0.4, ctx), _handwheel(-0.4, ctx)], bank)
    err, _ = _errors_after(resp, 22.0)
    assert abs(resp.signals["yaw_rate_rad_s"][0, -1]) < 2e-4
    assert np.all(np.abs(err) < 1.5), err
    old, _ = _turns([straight], bank + ["controller.side_slip_estimator.method=integral"])
    assert abs(_errors_after(old, 22.0)[0][0]) > 10.0


def test_in_the_controlled_sine_with_dwell_the_estimate_follows():
    """The controlled 270 deg SwD (the default controller): the estimate within 2 deg of the true
    side slip throughout (1.5 deg measured; the thesis's integral 0.95 deg on this short run)."""
    cfg = load_config(CONFIG).config
    ctx = context_from_config(cfg)
    hw = maneuvers.Profile(maneuvers.swd_handwheel, {"amplitude_rad": [270 * DEG], "direction": [1.0]},
                           t_start_s=1.0)
    batch, params = make_batch(ctx, hw, ["swd"], speed_mps=80 * KPH, hold_speed=False, mu=0.9, afs=True, dyc=True,
                               t_end_s=5.0)
    run = simulate(ctx, batch, params).run(0)
    err = np.abs(run["side_slip_est_rad"] - run["side_slip_rad"]) / DEG
    assert np.nanmax(np.abs(run["side_slip_rad"])) / DEG > 3.0
    assert np.nanmax(err) < 2.0
