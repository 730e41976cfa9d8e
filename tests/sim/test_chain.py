"""The ESC's hardware chain in the loop (ivdc_bench.sim.chain): sensors, bus latency, the speed
estimate, each against a closed-form or constructed answer; the ideal chain is the old bench."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ivdc_bench.config.loader import load_config
from ivdc_bench.config.schema_hardware import HardwareConfig
from ivdc_bench.controller.interface import Commands, PythonControllerSpec
from ivdc_bench.plant import sensors as sn
from ivdc_bench.procedures import context as cx
from ivdc_bench.procedures import maneuvers
from ivdc_bench.sim.chain import HardwareChain
from ivdc_bench.units import DEG, KPH

QUICK = "configs/quick.yaml"
#: The quick config on the ideal hardware chain (the default config runs the production one).
IDEAL = ["controller.hardware=configs/hardware/ideal.yaml", "vehicle.tire.relaxation_length_lateral_m=null",
         "vehicle.tire.relaxation_length_longitudinal_m=null"]
ZERO = HardwareChain(ecu_period_s=0.001, seed=0, gyro=(0.0, 0.0, 0.0, None, 0.0), ay=(0.0, 0.0, 0.0, None, 0.0),
                     ax=(0.0, 0.0, 0.0, None, 0.0), accelerometer_position_m=(0.0, 0.0, 0.0), steering_offset_rad=0.0,
                     steering_resolution_rad=0.0, wheel_speed_teeth=0, latency_periods=(0, 0, 0, 0, 0),
                     speed_from_wheels=False, reference_max_decel_mps2=13.0, reference_max_accel_mps2=5.0)


def _ctx(chain=None, period_s=None, external=None):
    """The quick config's context on the ideal chain, with ``chain`` in the loop (None: none)."""
    ctx = cx.context_from_config(load_config(QUICK, overrides=IDEAL).config)
    s = ctx.settings._replace(hardware=chain)
    if period_s is not None:
        s = s._replace(controller_period_s=period_s)
    if external is not None:
        s = s._replace(external_controller=external)
    return ctx._replace(settings=s)


def _swd(ctx, amps_deg=(60.0, 270.0), dirs=(1.0, -1.0), labels=None):
    hw = maneuvers.Profile(maneuvers.swd_handwheel, {"amplitude_rad": np.array(amps_deg) * DEG,
                                                     "direction": np.array(dirs)},
                           frequency_hz=0.7, dwell_s=0.5, t_start_s=1.5)
    labels = labels or [f"swd_{a:g}_{d:+g}" for a, d in zip(amps_deg, dirs)]
    batch, params = cx.make_batch(ctx, hw, labels, speed_mps=80 * KPH, hold_speed=False, mu=ctx.road_mu,
                                  afs=True, dyc=True, t_end_s=5.0)
    return cx.simulate(ctx, batch, params, spin_heading_rad=90 * DEG)


def _straight(ctx, t_end_s=10.0, handwheel=None, labels=("straight",), speed_mps=80 * KPH, afs=True, dyc=True,
              hold_speed=True):
    hw = handwheel or (lambda t: np.zeros(np.broadcast(t, np.zeros(len(labels))).shape))
    batch, params = cx.make_batch(ctx, hw, list(labels), speed_mps=speed_mps, hold_speed=hold_speed, mu=ctx.road_mu,
                                  afs=afs, dyc=dyc, t_end_s=t_end_s)
    return cx.simulate(ctx, batch, params)


def _chain(**changes):
    return ZERO._replace(**changes)


def test_a_zero_noise_chain_with_the_ideal_benchs_latency_is_the_ideal_bench_bit_for_bit():
    """The chain's kernels with every part ideal give the old bench's series exactly (1 ms ECU):
    the ideal bench's ECU reads the accelerometers of its previous period, so the chain with one
    period of bus latency on them and nothing else gives the record of every signal but the
    accelerometer readings (the ideal chain's recorded at their sample, what the ECU reads one
    period later) to the bit."""
    ideal, zero = _swd(_ctx()), _swd(_ctx(_chain(latency_periods=(0, 0, 1, 1, 0))))
    assert ideal.outcome == zero.outcome
    for name, values in ideal.signals.items():
        if name not in ("ay_meas_mps2", "ax_meas_mps2"):
            np.testing.assert_array_equal(values, zero.signals[name], err_msg=name)


def test_the_shipped_ideal_set_is_no_chain_at_all():
    cfg = load_config(QUICK, overrides=IDEAL).config
    assert cfg.controller.hardware.in_loop_ideal()
    assert cx.context_from_config(cfg).settings.hardware is None


def test_the_gyros_noise_rms_and_bias_match_its_data():
    """Straight ahead (yaw rate 0): the gyro's reading has the mean of its bias and the rms
    ``n sqrt(pi f_c / 2)`` of its noise density behind its filter (1000 samples: 5 % on the rms)."""
    density, bias, bandwidth = 0.02 * DEG, 0.4 * DEG, 30.0
    chain = _chain(gyro=(density, bias, 0.0, bandwidth, 0.0), ecu_period_s=0.01)
    res = _straight(_ctx(chain, period_s=0.01), t_end_s=10.0, afs=False, dyc=False)
    t = res.signals["time_s"]
    samples = res.signals["yaw_rate_meas_rad_s"][0, (t > 0.0) & (np.round(t / 0.01, 6) % 1 == 0)]
    truth = np.abs(res.signals["yaw_rate_rad_s"]).max()
    assert truth < 1e-3 * density       # the car drives straight: the reading is the sensor's own
    expected_rms = density * math.sqrt(0.5 * math.pi * bandwidth)
    assert samples.size >= 990
    assert abs(samples.mean() - bias) < 4 * expected_rms / math.sqrt(samples.size)
    assert samples.std() == pytest.approx(expected_rms, rel=0.05)


def test_the_noise_is_the_runs_whatever_its_batch():
    """A run's noise depends on its label and the seed, not on the batch it is in or its place."""
    chain = _chain(gyro=(0.05 * DEG, 0.0, 0.0, 40.0, 0.0), ecu_period_s=0.01)
    ctx = _ctx(chain, period_s=0.01)
    alone = _straight(ctx, t_end_s=2.0, labels=("b",))
    batch = _straight(ctx, t_end_s=2.0, labels=("a", "b", "c"))
    np.testing.assert_array_equal(alone.signals["yaw_rate_meas_rad_s"][0], batch.signals["yaw_rate_meas_rad_s"][1])
    assert not np.array_equal(batch.signals["yaw_rate_meas_rad_s"][0], batch.signals["yaw_rate_meas_rad_s"][1])
    other_seed = _straight(_ctx(chain._replace(seed=1), period_s=0.01), t_end_s=2.0, labels=("b",))
    assert not np.array_equal(alone.signals["yaw_rate_meas_rad_s"][0], other_seed.signals["yaw_rate_meas_rad_s"][0])


def test_a_bus_latency_delays_a_step_by_exactly_its_periods():
    """A handwheel step at 1 s reaches the ECU 3 periods (30 ms) later with a latency of 3."""
    period = 0.01

    def step(t):
        return np.where(np.asarray(t) >= 1.0 - 1e-9, 10.0 * DEG, 0.0) * np.ones(1)

    t_first = {}
    for latency in (0, 3):
        chain = _chain(latency_periods=(latency, 0, 0, 0, 0), ecu_period_s=period)
        res = _straight(_ctx(chain, period_s=period), t_end_s=1.5, handwheel=step, afs=False, dyc=False)
        t = res.signals["time_s"]
        t_first[latency] = t[np.argmax(res.signals["handwheel_meas_rad"][0] > 5.0 * DEG)]
    assert t_first[0] == pytest.approx(1.0, abs=1e-9)
    assert t_first[3] - t_first[0] == pytest.approx(3 * period, abs=1e-9)


def _accelerometer_error(dt, latency):
    """Largest |ECU's lateral accelerometer reading - the plant's at that sample's step| [m/s^2]
    over a controlled 270 deg SwD run, the zero chain with ``latency`` periods of 1 ms on the
    accelerometers, step ``dt`` (the reading of a latency compared with the plant that many periods before)."""
    ctx = _ctx(_chain(latency_periods=(0, 0, latency, latency, 0)))
    ctx = ctx._replace(settings=ctx.settings._replace(dt_s=dt, output_rate_hz=1000.0))
    s = _swd(ctx, amps_deg=(270.0,), dirs=(1.0,)).signals
    truth = s["ay_sensor_mps2"][0]
    truth = truth if latency == 0 else np.concatenate([np.full(latency, truth[0]), truth[:-latency]])
    return float(np.max(np.abs(s["ay_meas_mps2"][0] - truth)))


def test_the_ecu_reads_the_accelerometer_at_its_sample_through_a_bus_latency():
    """With a bus latency the reading is the plant's a whole number of periods before, exactly,
    whatever the step (the bus takes it after the sample's step's right-hand side). Without one the
    ECU reads before that stage, the filters as the last step left them: one integration step old,
    an error that halves with the step (the production chain's accelerometers have a latency)."""
    assert _accelerometer_error(1e-3, 1) == 0.0
    assert _accelerometer_error(5e-4, 1) == 0.0
    e1, e2 = _accelerometer_error(1e-3, 0), _accelerometer_error(5e-4, 0)
    assert 0.0 < e2 < 0.6 * e1


@pytest.mark.parametrize("r, r_dot, p, p_dot, pos, ay_cg, expected", [
    (0.5, 0.0, 0.0, 0.0, (0.0, 0.4, 0.0), 5.0, 5.0 - 0.25 * 0.4),      # steady turn: centripetal r^2 y
    (0.0, 2.0, 0.0, 0.0, (0.3, 0.0, 0.0), 0.0, 0.6),                   # yaw acceleration: r' x
    (0.0, 0.0, 0.0, 1.5, (0.0, 0.0, -0.2), 1.0, 1.0 + 0.3),            # roll acceleration: -p' z
])
def test_the_lateral_lever_arm_by_hand(r, r_dot, p, p_dot, pos, ay_cg, expected):
    assert sn.lateral_lever_arm(ay_cg, r, r_dot, p, p_dot, *pos) == pytest.approx(expected, rel=1e-12)


def test_the_longitudinal_lever_arm_by_hand():
    """A steady turn at r = 0.5 rad/s, sensor 0.3 m ahead, 0.1 m left: a_x = -r^2 x - r' y."""
    assert sn.longitudinal_lever_arm(0.0, 0.5, 0.0, 0.0, 0.3, 0.1, 0.0) == pytest.approx(-0.075, rel=1e-12)
    assert sn.longitudinal_lever_arm(0.0, 0.0, 2.0, 0.0, 0.3, 0.1, 0.0) == pytest.approx(-0.2, rel=1e-12)


def test_the_accelerometer_on_its_lever_arm_in_a_steady_turn():
    """In the loop, a steady turn: an accelerometer 0.5 m left of the CG reads ``-r^2 y`` less
    than one at the CG (the difference of the two runs' readings at the same yaw rate)."""
    hw = maneuvers.Profile(maneuvers.constant_handwheel, {"angle_rad": np.full(1, 40.0 * DEG)}, t_start_s=0.5,
                           ramp_s=0.5)
    out = {}
    for y in (0.0, 0.5):
        chain = _chain(accelerometer_position_m=(0.0, y, 0.0))
        ctx = _ctx(chain)
        batch, params = cx.make_batch(ctx, hw, ["turn"], speed_mps=60 * KPH, hold_speed=True, mu=ctx.road_mu,
                                      afs=False, dyc=False, t_end_s=6.0)
        out[y] = cx.simulate(ctx, batch, params).signals
    r = out[0.0]["yaw_rate_rad_s"][0, -1]
    assert abs(out[0.0]["yaw_rate_rad_s"][0, -1] - out[0.5]["yaw_rate_rad_s"][0, -1]) < 1e-12
    assert r > 0.1
    delta = out[0.5]["ay_meas_mps2"][0, -1] - out[0.0]["ay_meas_mps2"][0, -1]
    assert delta == pytest.approx(-r * r * 0.5, rel=1e-3)


class OneWheelBrake:
    """A test controller: brakes the left front wheel with ``torque_nm`` from 1 s to 3 s, and keeps
    the speed estimates it was given (to compare with the truth)."""

    def __init__(self, torque_nm=1500.0):
        self.torque = float(torque_nm)

    def reset(self, n_runs, period_s):
        self.n = n_runs

    def step(self, m):
        brake = np.zeros((self.n, 4))
        if 1.0 <= m.time_s < 3.0:
            brake[:, 0] = self.torque
        return Commands(np.zeros(self.n), brake)


def test_the_wheel_speed_reference_stays_within_1_percent_while_the_esc_brakes_one_wheel():
    """Coasting (as in the SwD), the left front wheel braked to lock (no ABS here): the reference
    speed from the four tone wheels (44 teeth, edge-timed) that a controller of the interface is
    given stays within 1 % of the true speed."""
    chain = _chain(wheel_speed_teeth=44, speed_from_wheels=True, ecu_period_s=0.01)
    spec = PythonControllerSpec("tests.sim.test_chain:OneWheelBrake", (("torque_nm", 1500.0),))
    res = _straight(_ctx(chain, period_s=0.01, external=spec), t_end_s=4.0, hold_speed=False)
    s = res.signals
    braking = (s["time_s"] > 1.1) & (s["time_s"] < 3.0)
    assert s["wheel_slip_lf"][0, braking].min() < -0.05       # the braked wheel is well below the car
    err = np.abs(s["vx_est_mps"][0] / s["vx_mps"][0] - 1.0)
    assert np.nanmax(err[s["time_s"] > 0.0]) < 0.01


def test_a_stopping_wheel_reads_towards_zero():
    """No tooth edge since the last one 0.2 s ago (44 teeth): the reading is at most a tooth per 0.2 s."""
    pitch = 2 * math.pi / 44
    assert sn.wheel_speed_reading(5.0, 0.8, 5.0, 0.8, 44.0, 1.0, 70.0) == pytest.approx(pitch / 0.2)
    assert sn.wheel_speed_reading(7.0, 0.9, 5.0, 0.8, 44.0, 1.0, 70.0) == pytest.approx(2 * pitch / 0.1)


def test_the_hardware_config_defaults_are_the_ideal_chain():
    assert HardwareConfig().in_loop_ideal()
    assert not HardwareConfig(ecu={"latency_periods": {"yaw_rate": 1}}).in_loop_ideal()


class Recorder:
    """A test controller that commands nothing and keeps what it was given each period."""

    seen: list = []

    def reset(self, n_runs, period_s):
        self.n = n_runs
        Recorder.seen = []

    def step(self, m):
        Recorder.seen.append((m.time_s, m.yaw_rate_rad_s.copy(), m.vx_mps.copy(), m.handwheel_rad.copy()))
        return Commands(np.zeros(self.n), np.zeros((self.n, 4)))


def test_a_controller_of_the_interface_gets_the_sensed_signals_not_the_truth():
    """With a gyro bias, a steering-angle offset and the wheel-speed speed, a Python controller is
    given the readings the loop records as the ECU's (``*_meas``, ``vx_est_mps``), not the truth."""
    chain = _chain(gyro=(0.0, 0.5 * DEG, 0.0, None, 0.0), steering_offset_rad=1.0 * DEG, wheel_speed_teeth=44,
                   speed_from_wheels=True, ecu_period_s=0.01)
    spec = PythonControllerSpec("tests.sim.test_chain:Recorder", ())
    s = _straight(_ctx(chain, period_s=0.01, external=spec), t_end_s=1.0).signals
    times = np.array([t for t, *_ in Recorder.seen])
    r = np.array([v[0] for _, v, _, _ in Recorder.seen])
    vx = np.array([v[0] for _, _, v, _ in Recorder.seen])
    hw = np.array([v[0] for *_, v in Recorder.seen])
    k = np.searchsorted(s["time_s"], times[1:-1])
    np.testing.assert_allclose(r[1:-1], s["yaw_rate_meas_rad_s"][0, k], rtol=0, atol=1e-12)
    np.testing.assert_allclose(vx[1:-1], s["vx_est_mps"][0, k], rtol=0, atol=1e-12)
    assert np.allclose(r, 0.5 * DEG, atol=1e-3 * DEG)          # the bias: the car drives straight
    assert np.allclose(hw, 1.0 * DEG)                            # the offset
    assert np.max(np.abs(s["yaw_rate_rad_s"])) < 1e-4
