"""The brake system in the loop: hydraulics (dead time, rate limits, lag, gain) and the ABS's slip band."""
from __future__ import annotations

import numpy as np
import pytest

from ivdc_bench.controller.interface import Commands


class FullBrake:
    """A test controller: asks every wheel for ``torque_nm`` from 1 s on (the driver's full stop)."""

    def __init__(self, torque_nm=3000.0, wheels=(0, 1, 2, 3)):
        self.torque, self.wheels = float(torque_nm), tuple(wheels)

    def reset(self, n_runs, period_s):
        self.n = n_runs

    def step(self, m):
        brake = np.zeros((self.n, 4))
        if m.time_s >= 1.0:
            brake[:, list(self.wheels)] = self.torque
        return Commands(np.zeros(self.n), brake)


def _production(**changes):
    import yaml

    from ivdc_bench.config.schema_hardware import HardwareConfig
    from ivdc_bench.procedures import context as cx

    raw = yaml.safe_load(open("configs/hardware/production.yaml"))
    raw.update(changes)
    return cx.hardware_chain(HardwareConfig(**raw), 0.001)


def _stop(chain, mu, torque_nm=3000.0, t_end_s=5.0, speed_kph=80.0, output_rate_hz=None):
    from ivdc_bench.controller.interface import PythonControllerSpec
    from tests.sim.test_chain import _ctx, _straight

    spec = PythonControllerSpec("tests.sim.test_abs:FullBrake", (("torque_nm", torque_nm),))
    ctx = _ctx(chain, period_s=0.01, external=spec)._replace(road_mu=mu)
    if output_rate_hz is not None:
        ctx = ctx._replace(settings=ctx.settings._replace(output_rate_hz=output_rate_hz))
    return _straight(ctx, t_end_s=t_end_s, hold_speed=False, speed_mps=speed_kph / 3.6).signals


def test_abs_keeps_every_wheel_in_its_slip_band_in_a_straight_stop_at_mu_03():
    """Full braking (3000 N m asked of every wheel) at mu 0.3: with the ABS no wheel locks, each
    wheel's slip cycles about the band (8-15 %, its mean within 3-20 %), the car decelerates at more
    than 65 % of mu g; without the ABS the wheels lock (slip -1)."""
    s = _stop(_production(), 0.3)
    braking = (s["time_s"] > 1.2) & (s["vx_mps"][0] > 5.0)
    g = 9.80665
    for w in ("lf", "rf", "lr", "rr"):
        slip = s[f"wheel_slip_{w}"][0, braking]
        assert slip.min() > -0.5, w
        assert -0.20 < slip.mean() < -0.03, (w, slip.mean())
        assert (s[f"abs_mode_{w}"][0, braking] == 2).any(), w        # it releases, and builds again
        assert (s[f"abs_mode_{w}"][0, braking] == 0).any(), w
    t, v = s["time_s"][braking], s["vx_mps"][0, braking]
    decel = -np.polyfit(t, v, 1)[0]
    assert decel > 0.65 * 0.3 * g
    locked = _stop(_production(abs=None), 0.3)
    assert locked["wheel_slip_lf"][0, (locked["time_s"] > 1.5) & (locked["vx_mps"][0] > 5.0)].min() < -0.9


def test_the_brake_dead_time_delays_a_pressure_step_by_exactly_its_steps():
    """A step request at 1 s (the ECU period's start, step 1000): the delivered torque is zero
    up to step 1000 + 15 (15 ms of 1 ms steps), the step the request arrives, and rises over
    that step, by no more than the build rate a step (recorded every step: a sample is the
    torque at its step's start, what that step's plant acts with)."""
    s = _stop(_production(abs=None), 0.9, torque_nm=500.0, t_end_s=1.2, output_rate_hz=1000.0)
    chain = _production(abs=None)
    dead_s, build = chain.hydraulics[0], chain.hydraulics[1]
    t = s["time_s"]
    first = t[np.argmax(s["brake_lf_nm"][0] > 0.0)]
    assert first == pytest.approx(1.0 + dead_s + 0.001, abs=1e-9)
    k = np.searchsorted(t, first - 1e-9)
    assert s["brake_lf_nm"][0, k - 1] == 0.0
    assert 0.0 < s["brake_lf_nm"][0, k] <= chain.hydraulics[4] * build * 0.001 + 1e-9   # one step's build


def test_abs_keeps_each_wheel_in_its_band_on_a_mu_split():
    """Full braking with the left wheels on mu 0.3 and the right on 0.9 (60 km/h): no wheel locks,
    the low-mu wheels cycle about their band while the high-mu wheels brake harder (larger torque),
    and without the ABS the low-mu wheels lock."""
    from ivdc_bench.controller.interface import PythonControllerSpec
    from ivdc_bench.procedures import context as cx
    from tests.sim.test_chain import _ctx

    def stop(chain):
        spec = PythonControllerSpec("tests.sim.test_abs:FullBrake", (("torque_nm", 3000.0),))
        ctx = _ctx(chain, period_s=0.01, external=spec)
        hw = lambda t: np.zeros(np.broadcast(t, np.zeros(1)).shape)      # noqa: E731 - straight ahead
        batch, params = cx.make_batch(ctx, hw, ["split"], speed_mps=60 / 3.6, hold_speed=False, mu=0.9,
                                      afs=True, dyc=True, t_end_s=2.5)
        batch = batch._replace(mu_wheels=np.array([[0.3, 0.9, 0.3, 0.9]]))
        return cx.simulate(ctx, batch, params).signals

    s = stop(_production())
    braking = (s["time_s"] > 1.2) & (s["vx_mps"][0] > 5.0)
    for w in ("lf", "rf", "lr", "rr"):
        slip = s[f"wheel_slip_{w}"][0, braking]
        assert slip.min() > -0.5, w
        assert -0.20 < slip.mean() < -0.02, (w, slip.mean())
    for front, rear in (("lf", "lr"), ("rf", "rr")):
        assert (s[f"abs_mode_{front}"][0, braking] == 2).any() or (s[f"abs_mode_{rear}"][0, braking] == 2).any()
    assert s["brake_rf_nm"][0, braking].mean() > 1.5 * s["brake_lf_nm"][0, braking].mean()
    locked = stop(_production(abs=None))
    assert locked["wheel_slip_lf"][0, (locked["time_s"] > 1.5) & (locked["vx_mps"][0] > 5.0)].min() < -0.9
