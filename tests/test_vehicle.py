"""The plant against closed-form answers: bicycle gains, free rolling, coast-down, signs."""

import numpy as np
import pytest

from ivdc_bench import simulation as sim
from ivdc_bench.controller.references import desired_side_slip, desired_yaw_rate
from ivdc_bench.load_transfer import static_axle_loads, wheel_loads
from ivdc_bench.tire import cornering_stiffness
from ivdc_bench.units import DEG, G, KPH


def _run(vehicle, controller_factory, handwheel, speed_kph, t_end, hold=True, n=1, mu=0.9):
    batch = sim.Batch(
        handwheel=handwheel, initial_speed_mps=np.full(n, speed_kph * KPH),
        target_speed_mps=np.full(n, speed_kph * KPH if hold else np.nan), mu=np.full(n, mu),
        actuate_afs=np.zeros(n, bool), actuate_dyc=np.zeros(n, bool), t_end_s=t_end,
        labels=tuple(str(i) for i in range(n)))
    return sim.simulate(vehicle, controller_factory(n), batch, sim.Settings(output_rate_hz=100))


def _ramp(angle_rad, t_ramp=1.0):
    return lambda t: np.array([angle_rad * min(t / t_ramp, 1.0)])


@pytest.mark.parametrize("speed_kph", [40.0, 80.0, 120.0])
def test_small_steer_yaw_rate_gain_matches_bicycle_eq_4_3(vehicle, controller_factory, speed_kph):
    hw = 8.0 * DEG
    res = _run(vehicle, controller_factory, _ramp(hw), speed_kph, 8.0)
    run = res.run(0)
    fz_f, fz_r = static_axle_loads(vehicle)
    cf, cr = cornering_stiffness(fz_f, vehicle.tire), cornering_stiffness(fz_r, vehicle.tire)
    vx = run["vx_mps"][-1]
    delta = hw / vehicle.steering_ratio
    expected_r = desired_yaw_rate(delta, vx, vehicle.mass_kg, vehicle.lf_m, vehicle.lr_m, cf, cr)
    expected_beta = desired_side_slip(delta, vx, vehicle.mass_kg, vehicle.lf_m, vehicle.lr_m, cf, cr)
    assert run["yaw_rate_rad_s"][-1] == pytest.approx(expected_r, rel=0.02)
    assert run["side_slip_rad"][-1] == pytest.approx(expected_beta, rel=0.05, abs=0.02 * DEG)
    assert run["ay_mps2"][-1] == pytest.approx(vx * run["yaw_rate_rad_s"][-1], rel=0.01)


def test_steering_ratio_is_handwheel_over_road_wheel(vehicle, controller_factory):
    res = _run(vehicle, controller_factory, _ramp(160 * DEG), 40.0, 3.0)
    run = res.run(0)
    assert run["handwheel_rad"][-1] / run["road_wheel_rad"][-1] == pytest.approx(vehicle.steering_ratio)


def test_free_rolling_keeps_slip_ratio_near_zero(vehicle):
    from ivdc_bench import vehicle as veh

    x = veh.initial_state(1, 80 * KPH, vehicle)
    u = veh.Inputs(np.zeros(1), np.zeros((1, 4)), np.zeros((1, 4)), np.full(1, 0.9), np.zeros(1), np.zeros(1))
    _, _, d = veh.rhs(0.0, x, u, vehicle, veh.geometry(vehicle))
    assert np.all(np.abs(d.slip_ratio) < 1e-12)


def test_coast_down_without_steering_stays_straight(vehicle, controller_factory):
    res = _run(vehicle, controller_factory, lambda t: np.zeros(1), 80.0, 5.0, hold=False)
    run = res.run(0)
    assert np.max(np.abs(run["y_m"])) < 1e-9
    assert np.max(np.abs(run["heading_rad"])) < 1e-12
    assert np.all(np.diff(run["vx_mps"]) <= 0)
    # Rolling resistance alone decelerates at f_r * g (aero is off, as in the thesis).
    decel = -np.mean(np.diff(run["vx_mps"][50:]) / np.diff(run["time_s"][50:]))
    assert decel == pytest.approx(vehicle.rolling_resistance_coeff * G, rel=0.05)
    assert np.max(np.abs(run["slip_angle_lf_rad"])) < 1e-12
    assert res.outcome == ("ok",)


def test_speed_hold(vehicle, controller_factory):
    res = _run(vehicle, controller_factory, lambda t: np.zeros(1), 120.0, 4.0, hold=True)
    assert res.run(0)["vx_mps"][-1] == pytest.approx(120 * KPH, abs=0.1)


def test_sign_convention_left_turn(vehicle, controller_factory):
    """Positive handwheel = counter-clockwise = left: yaw rate, a_y and y positive, body rolls right (phi > 0)."""
    res = _run(vehicle, controller_factory, _ramp(30 * DEG), 80.0, 3.0)
    run = res.run(0)
    assert run["yaw_rate_rad_s"][-1] > 0 and run["ay_mps2"][-1] > 0 and run["y_m"][-1] > 0
    assert run["roll_rad"][-1] > 0
    # Load moves to the outer (right) wheels.
    assert run["fz_rf_n"][-1] > run["fz_lf_n"][-1] and run["fz_rr_n"][-1] > run["fz_lr_n"][-1]


def test_static_loads_sum_to_weight(vehicle):
    fz = wheel_loads(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), vehicle)
    assert fz.sum() == pytest.approx(vehicle.mass_kg * G)


def test_load_transfer_conserves_weight_and_splits_by_roll_stiffness(vehicle):
    ay, phi = np.array([4.0]), np.array([0.03])
    fz = wheel_loads(np.array([-2.0]), ay, phi, np.zeros(1), vehicle)
    assert fz.sum() == pytest.approx(vehicle.mass_kg * G)
    # Braking moves load forward by m h a_x / L.
    front_gain = fz[0, :2].sum() - 2 * static_axle_loads(vehicle)[0]
    assert front_gain == pytest.approx(vehicle.mass_kg * vehicle.cg_height_m * 2.0 / (vehicle.lf_m + vehicle.lr_m))


def test_batch_equals_single_runs(vehicle, controller_factory):
    amps = np.array([10.0, 40.0]) * DEG
    both = _run(vehicle, controller_factory, lambda t: amps * min(t, 1.0), 80.0, 2.0, n=2)
    one = _run(vehicle, controller_factory, lambda t: amps[1:] * min(t, 1.0), 80.0, 2.0, n=1)
    assert np.allclose(both.run(1)["yaw_rate_rad_s"], one.run(0)["yaw_rate_rad_s"], rtol=1e-12, atol=1e-15)
