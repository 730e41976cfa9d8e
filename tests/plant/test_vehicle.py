"""The plant against closed-form answers: bicycle gains, free rolling, coast-down, signs."""

import numpy as np
import pytest

from ivdc_bench.controller.references import desired_side_slip, desired_yaw_rate
from ivdc_bench.plant import tire
from ivdc_bench.plant import vehicle as veh
from ivdc_bench.plant.load_transfer import static_axle_loads, wheel_loads
from ivdc_bench.plant.tire import cornering_stiffness
from ivdc_bench.sim import simulate as sim
from ivdc_bench.units import DEG, KPH, G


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
    """Steady-state yaw rate and side slip of a small steer: the bicycle of eq. 4.3 with the
    plant's axle cornering stiffnesses (calibrated to 40 kN/rad per tire at the static loads) and
    its compliance steer, which adds c m l_r / L to the understeer coefficient."""
    hw = 8.0 * DEG
    res = _run(vehicle, controller_factory, _ramp(hw), speed_kph, 8.0)
    run = res.run(0)
    fz_f, fz_r = static_axle_loads(vehicle)
    t = tire.record(vehicle.tire)[0]
    cf = vehicle.cornering_stiffness_scale_front * cornering_stiffness(fz_f, t)
    cr = vehicle.cornering_stiffness_scale_rear * cornering_stiffness(fz_r, t)
    assert (cf, cr) == pytest.approx((40000.0, 40000.0))
    vx = run["vx_mps"][-1]
    wheelbase = vehicle.lf_m + vehicle.lr_m
    k_c = vehicle.compliance_steer_rad_per_n * vehicle.mass_kg * vehicle.lr_m / wheelbase   # [rad s^2/m]
    delta = hw / vehicle.steering_ratio
    r_bicycle = desired_yaw_rate(delta, vx, vehicle.mass_kg, vehicle.lf_m, vehicle.lr_m, cf, cr)
    expected_r = r_bicycle / (1.0 + k_c * vx * vx * r_bicycle / (vx * delta))      # the compliance's extra term
    assert run["yaw_rate_rad_s"][-1] == pytest.approx(expected_r, rel=0.02)
    # the side slip of the bicycle at the steer the tires see (the compliance takes c F_yf off)
    front_force = vehicle.mass_kg * vx * expected_r * vehicle.lr_m / wheelbase
    delta_eff = delta - vehicle.compliance_steer_rad_per_n * front_force
    expected_beta = desired_side_slip(delta_eff, vx, vehicle.mass_kg, vehicle.lf_m, vehicle.lr_m, cf, cr)
    assert run["side_slip_rad"][-1] == pytest.approx(expected_beta, rel=0.05, abs=0.02 * DEG)
    assert run["ay_mps2"][-1] == pytest.approx(vx * run["yaw_rate_rad_s"][-1], rel=0.01)


def test_steering_ratio_is_handwheel_over_road_wheel(vehicle, controller_factory):
    res = _run(vehicle, controller_factory, _ramp(160 * DEG), 40.0, 3.0)
    run = res.run(0)
    assert run["handwheel_rad"][-1] / run["road_wheel_rad"][-1] == pytest.approx(vehicle.steering_ratio)


def _rhs(vehicle, x, delta=0.0, brake=(0.0, 0.0, 0.0, 0.0), drive=0.0, mu=0.9, ax=0.0, ay=0.0, fy_front=0.0):
    """The plant's right-hand side at state ``x``: (dx, jac, derived outputs, wheel rows)."""
    dx, jac, out = np.empty(veh.N_STATES), np.empty(4), np.empty(veh.N_DERIVED)
    ws = np.empty((veh.N_WHEEL_ROWS, 4))
    prev = np.zeros(veh.N_DERIVED)
    prev[veh.D_AX], prev[veh.D_AY], prev[veh.D_FY_FRONT] = ax, ay, fy_front
    veh.rhs(x, delta, np.array(brake, float), drive, mu, prev, veh.record(vehicle, 1, 1e-3)[0],
            tire.record(vehicle.tire)[0], dx, jac, out, ws)
    return dx, jac, out, ws


def test_free_rolling_keeps_slip_ratio_near_zero(vehicle):
    x = veh.initial_state(1, 80 * KPH, vehicle)[0]
    dx, _, out, ws = _rhs(vehicle, x)
    assert np.all(np.abs(ws[veh.W_KAPPA]) < 1e-12)
    assert np.all(np.abs(out[veh.D_ALPHA:veh.D_ALPHA + 4]) < 1e-12)
    # Straight at 80 km/h: no lateral or yaw acceleration, rolling resistance slows the wheels.
    assert dx[veh.VY] == 0.0 and dx[veh.R] == 0.0 and np.all(dx[veh.WHEELS] < 0)


def test_cg_acceleration_and_accelerometer_follow_eq_3_4(vehicle):
    """The CG's lateral acceleration is the total lateral tire force over the mass; by eq. 3.4 it
    is v_y' + v_x r - (m_s h_s / m) phi''. The body-fixed accelerometer at the sprung CG reads
    (v_y' + v_x r - h_s phi'') cos(phi) + g sin(phi): more than the CG's in a left turn (roll)."""
    vx, r = 22.0, 0.1
    x = veh.initial_state(1, vx, vehicle)[0]
    x[veh.R], x[veh.PHI] = r, 0.02
    delta = (vehicle.lf_m + vehicle.lr_m) * r / vx
    dx, _, out, _ = _rhs(vehicle, x, delta=delta, ay=vx * r)
    hs = vehicle.cg_height_m - vehicle.roll_axis_height_m
    m, ms = vehicle.mass_kg, vehicle.sprung_mass_kg
    assert out[veh.D_AY] == pytest.approx(dx[veh.VY] + vx * r - ms * hs / m * dx[veh.PHI_DOT], rel=1e-9)
    sensor = (dx[veh.VY] + vx * r - hs * dx[veh.PHI_DOT]) * np.cos(0.02) + G * np.sin(0.02)
    assert out[veh.D_AY_SENSOR] == pytest.approx(sensor, rel=1e-12)
    assert out[veh.D_AY_SENSOR] > out[veh.D_AY]


def test_compliance_steer_turns_the_front_wheels_out_of_the_turn(vehicle):
    x = veh.initial_state(1, 22.0, vehicle)[0]
    prev = 2000.0                                   # N of front lateral force (left turn)
    dx, _, out, _ = _rhs(vehicle, x, delta=0.03, fy_front=prev)
    assert out[veh.D_COMPLIANCE_STEER] == pytest.approx(-vehicle.compliance_steer_rad_per_n * prev)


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


def _loads(vehicle, ax, ay, phi, phi_dot):
    fz = np.empty(4)
    wheel_loads(ax, ay, phi, phi_dot, veh.record(vehicle, 1, 1e-3)[0], fz)
    return fz


def test_static_loads_sum_to_weight(vehicle):
    fz = _loads(vehicle, 0.0, 0.0, 0.0, 0.0)
    assert fz.sum() == pytest.approx(vehicle.mass_kg * G)
    assert fz[:2] == pytest.approx([static_axle_loads(vehicle)[0]] * 2)


def test_load_transfer_conserves_weight_and_splits_by_roll_stiffness(vehicle):
    ay, phi = 4.0, 0.03
    fz = _loads(vehicle, -2.0, ay, phi, 0.0)
    assert fz.sum() == pytest.approx(vehicle.mass_kg * G)
    # Braking moves load forward by m h a_x / L.
    front_gain = fz[:2].sum() - 2 * static_axle_loads(vehicle)[0]
    assert front_gain == pytest.approx(vehicle.mass_kg * vehicle.cg_height_m * 2.0 / (vehicle.lf_m + vehicle.lr_m))
    # Lateral transfer (Gillespie ch. 8): the roll moment splits by the front share, the
    # geometric part at the roll-axis height, the unsprung part at the wheel centre.
    v = vehicle
    L = v.lf_m + v.lr_m
    m_roll = v.roll_stiffness_nm_per_rad * phi
    want_f = (v.roll_stiffness_front_fraction * m_roll + v.sprung_mass_kg * v.lr_m / L * v.roll_axis_height_m * ay
              + 0.5 * (v.mass_kg - v.sprung_mass_kg) * v.wheel_radius_m * ay) / v.track_m
    assert (fz[1] - fz[0]) / 2 == pytest.approx(want_f)


def test_batch_equals_single_runs(vehicle, controller_factory):
    amps = np.array([10.0, 40.0]) * DEG
    both = _run(vehicle, controller_factory, lambda t: amps * min(t, 1.0), 80.0, 2.0, n=2)
    one = _run(vehicle, controller_factory, lambda t: amps[1:] * min(t, 1.0), 80.0, 2.0, n=1)
    assert np.allclose(both.run(1)["yaw_rate_rad_s"], one.run(0)["yaw_rate_rad_s"], rtol=1e-12, atol=1e-15)


# --- A banked road ---------------------------------------------------------------------------
BANK = np.arctan(0.05)     # a 5 % cross slope, the right side lower


def _steady_on_bank(vehicle, controller_factory, hw_rad, bank_rad=BANK):
    res = _run(vehicle._replace(road_bank_rad=bank_rad), controller_factory, _ramp(hw_rad), 80.0, 10.0)
    return res.run(0)


def test_driving_straight_on_a_bank(vehicle, controller_factory):
    """Straight (r = 0) at 80 km/h on a 5 % bank: the car needs the tire force m g sin(bank) up the
    slope; the accelerometer reads g sin(bank + phi), and roll-corrected g sin(bank), the specific
    force; the body leans down the slope by the roll equation's K phi = m_s h_s g sin(phi + bank).
    (At rest the slip-based tire model creeps down the slope: a car standing still is not a steady
    state of this plant.) The handwheel that holds the car straight is found by one secant step."""
    h1 = -2.0 * DEG
    r0 = _steady_on_bank(vehicle, controller_factory, 0.0)["yaw_rate_rad_s"][-1]
    r1 = _steady_on_bank(vehicle, controller_factory, h1)["yaw_rate_rad_s"][-1]
    assert r0 < -0.005        # left alone the car turns down the slope (right)
    run = _steady_on_bank(vehicle, controller_factory, -r0 * h1 / (r1 - r0))
    r, phi = run["yaw_rate_rad_s"][-1], run["roll_rad"][-1]
    assert abs(r) < 1e-4
    g_lat = G * np.sin(BANK)
    assert run["ay_mps2"][-1] == pytest.approx(g_lat, rel=2e-3)                   # sum F_y / m
    assert run["ay_sensor_mps2"][-1] == pytest.approx(G * np.sin(BANK + phi), rel=2e-3)
    assert (run["ay_sensor_mps2"][-1] - G * np.sin(phi)) / np.cos(phi) == pytest.approx(g_lat, rel=3e-3)
    hs = vehicle.cg_height_m - vehicle.roll_axis_height_m
    assert vehicle.roll_stiffness_nm_per_rad * phi == pytest.approx(
        vehicle.sprung_mass_kg * hs * G * np.sin(phi + BANK), rel=3e-3)
    assert phi > 0.0                                     # down the slope: the right side lower
    # the loads: the weight's normal component, cos(bank) of the level road's
    fz = [run[f"fz_{w}_n"][-1] for w in ("lf", "rf", "lr", "rr")]
    assert sum(fz) == pytest.approx(vehicle.mass_kg * G * np.cos(BANK), rel=1e-6)
    assert fz[1] > fz[0] and fz[3] > fz[2]               # the lower (right) wheels carry more


def test_a_steady_turn_on_a_bank_balances_gravity(vehicle, controller_factory):
    """Any steady state on the bank: sum F_y / m = v_x r + g sin(bank) (gravity pulls right), and a
    level road (bank 0) is the plant as before, sample for sample."""
    run = _steady_on_bank(vehicle, controller_factory, 40.0 * DEG)
    vx, r = run["vx_mps"][-1], run["yaw_rate_rad_s"][-1]
    assert r > 0.1
    assert run["ay_mps2"][-1] == pytest.approx(vx * r + G * np.sin(BANK), rel=2e-3)
    level = _steady_on_bank(vehicle, controller_factory, 40.0 * DEG, bank_rad=0.0)
    plain = _run(vehicle, controller_factory, _ramp(40.0 * DEG), 80.0, 10.0).run(0)
    for name in ("yaw_rate_rad_s", "ay_sensor_mps2", "roll_rad", "fz_rf_n"):
        assert np.array_equal(level[name], plain[name]), name
