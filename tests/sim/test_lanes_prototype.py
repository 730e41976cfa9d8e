"""The lanes prototype of issue 32 (benchmarks/lanes_loop.py, measured by benchmarks/lanes_prototype.py;
the package steps batches by the scalar loop): the shipped series stepped in lanes give the scalar
loop's results, every recorded channel, outcome, event time and record end; runs that end early leave
the lanes without changing the others; batches the lanes cannot take are refused. It keeps the
prototype's figure reproducible, and the right-hand side's stages (vehicle.wheel_slips, the tire
forces, vehicle.body_derivatives) what the whole right-hand side computes."""

from pathlib import Path

import numpy as np
import pytest

from benchmarks import lanes_loop
from ivdc_bench.config import load_config
from ivdc_bench.procedures.context import context_from_config
from ivdc_bench.procedures.dlc import plan_dlc
from ivdc_bench.procedures.swd import plan_swd
from ivdc_bench.sim import cosimulation
from ivdc_bench.sim.cosimulation import simulate_here

REPO = Path(__file__).resolve().parents[2]
DEFAULT = REPO / "configs" / "fmvss126.yaml"
IDEAL = REPO / "configs" / "fmvss126_ideal_chain.yaml"
#: The plant's A with the controller on [deg] (README): the series 1.5A .. 300 deg, both directions.
A_DEG = 30.18


def _both(task, **kw):
    """The task in lanes and by the scalar loop."""
    fast = lanes_loop.simulate(task.vehicle, task.controller, task.batch, task.settings, **kw)
    slow = simulate_here(task.vehicle, task.controller, task.batch, task.settings, **kw)
    return fast, slow


def _assert_same(a, b):
    assert a.outcome == b.outcome
    np.testing.assert_array_equal(a.n_valid, b.n_valid)
    np.testing.assert_allclose(a.event_time_s, b.event_time_s, rtol=1e-12, atol=0.0, equal_nan=True)
    assert set(a.signals) == set(b.signals)
    for name in a.signals:
        np.testing.assert_allclose(a.signals[name], b.signals[name], rtol=1e-12, atol=0.0, equal_nan=True,
                                   err_msg=name)


def _tasks(path, **overrides):
    cfg = load_config(path, overrides=[f"{k}={v}" for k, v in overrides.items()]).config
    ctx = context_from_config(cfg)
    swd, _ = plan_swd(ctx, cfg.procedures.swd, A_DEG, cfg.simulation.spin_heading_deg)
    return ctx, swd, plan_dlc(ctx, cfg.procedures.dlc)


@pytest.mark.parametrize("config", [DEFAULT, IDEAL], ids=["production chain", "ideal chain"])
def test_the_shipped_series_in_lanes_are_the_scalar_loops(config):
    """The default config's SwD series (both vehicles, both directions, 1.5A to 300 deg) and its
    DLC cases, on the production hardware chain (seeded sensor noise, a 10 ms ECU with latency,
    hydraulics with ABS, the AFS motor, tire relaxation) and on the ideal one."""
    _, swd, dlc = _tasks(config)
    assert len(swd.batch.labels) >= 48
    for task in (swd, dlc):
        _assert_same(*_both(task))


def test_runs_that_end_early_leave_the_lanes():
    """With an abort bound the spinning runs stop integrating at different steps (their records end
    there): the lanes drop them and the rest, and the ended runs' records, are the scalar loop's."""
    _, swd, _ = _tasks(DEFAULT, **{"simulation.spin_side_slip_deg": 8, "simulation.max_side_slip_abort_deg": 10})
    fast, slow = _both(swd)
    ended = np.asarray(slow.n_valid) < len(slow.signals["time_s"])
    assert 0 < ended.sum() < len(ended), "the test needs runs that end early and runs that do not"
    assert len(set(np.asarray(slow.n_valid)[ended])) > 1, "runs ending at different steps"
    _assert_same(fast, slow)


def test_part_of_a_batch_in_lanes():
    """A thread's runs of a batch (``only``): its rows in lanes are the scalar loop's."""
    _, swd, _ = _tasks(DEFAULT)
    only = np.arange(1, n_runs(swd), 3)
    fast, slow = _both(swd, only=only)
    for name, values in fast.signals.items():
        if name != "time_s":
            np.testing.assert_allclose(values[only], slow.signals[name][only], rtol=1e-12, atol=0.0, equal_nan=True,
                                       err_msg=name)


def test_batches_the_lanes_cannot_take_are_refused():
    _, swd, _ = _tasks(DEFAULT)
    records = cosimulation._records(swd.vehicle, swd.controller, swd.batch, swd.settings, len(swd.batch.labels),
                                    swd.settings.dt_s)
    runs, tires = records[1], records[3]
    assert lanes_loop.usable(runs, tires, swd.settings)
    other_mu = runs.copy()
    other_mu["mu"][0] = 0.5
    assert not lanes_loop.usable(other_mu, tires, swd.settings)                    # the tire call takes one mu
    split = runs.copy()
    split["mu_lf"][:] = 0.2
    assert not lanes_loop.usable(split, tires, swd.settings)                       # a mu-split
    other_tire = tires.copy()
    other_tire["p_kx1"][3] *= 1.1
    assert not lanes_loop.usable(runs, other_tire, swd.settings)                   # one tire record
    external = swd.settings._replace(external_controller=object())
    assert not lanes_loop.usable(runs, tires, external)
    with pytest.raises(ValueError, match="lanes take"):
        lanes_loop.simulate(swd.vehicle, swd.controller, swd.batch._replace(mu=np.linspace(0.5, 0.9, n_runs(swd))),
                            swd.settings)


def n_runs(task) -> int:
    return len(task.batch.labels)
