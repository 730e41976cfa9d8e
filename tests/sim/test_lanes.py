"""Runs side by side in SIMD lanes (ivdc_bench.sim.lanes): the shipped series stepped in lanes give
the scalar loop's results, every recorded channel, outcome, event time and record end; runs that end
early leave the lanes without changing the others; batches the lanes cannot take step by the scalar
loop."""

from pathlib import Path

import numpy as np
import pytest

from ivdc_bench.config import load_config
from ivdc_bench.procedures.context import context_from_config
from ivdc_bench.procedures.dlc import plan_dlc
from ivdc_bench.procedures.swd import plan_swd
from ivdc_bench.sim import cosimulation, lanes
from ivdc_bench.sim.cosimulation import simulate_here

REPO = Path(__file__).resolve().parents[2]
DEFAULT = REPO / "configs" / "fmvss126.yaml"
IDEAL = REPO / "configs" / "fmvss126_ideal_chain.yaml"
#: The plant's A with the controller on [deg] (README): the series 1.5A .. 300 deg, both directions.
A_DEG = 30.18


def _simulate(task, lanes_on: bool, monkeypatch, **kw):
    """The task simulated here, in lanes or by the scalar loop; which path ran is checked."""
    used = []
    advance = lanes.advance

    def spy(*args):
        used.append(True)
        return advance(*args)

    monkeypatch.setattr(lanes, "ENABLED", lanes_on)
    monkeypatch.setattr(cosimulation.lanes, "advance", spy)
    response = simulate_here(task.vehicle, task.controller, task.batch, task.settings, **kw)
    monkeypatch.setattr(cosimulation.lanes, "advance", advance)
    return response, bool(used)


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
def test_the_shipped_series_in_lanes_are_the_scalar_loops(config, monkeypatch):
    """The default config's SwD series (both vehicles, both directions, 1.5A to 300 deg) and its
    DLC cases, on the production hardware chain (seeded sensor noise, a 10 ms ECU with latency,
    hydraulics with ABS, the AFS motor, tire relaxation) and on the ideal one."""
    monkeypatch.setattr(lanes, "MIN_RUNS", 2)          # the four DLC cases in lanes too
    _, swd, dlc = _tasks(config)
    assert len(swd.batch.labels) >= 48
    for task in (swd, dlc):
        fast, in_lanes = _simulate(task, True, monkeypatch)
        slow, scalar_in_lanes = _simulate(task, False, monkeypatch)
        assert in_lanes and not scalar_in_lanes
        _assert_same(fast, slow)


def test_runs_that_end_early_leave_the_lanes(monkeypatch):
    """With an abort bound the spinning runs stop integrating at different steps (their records end
    there): the lanes drop them and the rest, and the ended runs' records, are the scalar loop's."""
    _, swd, _ = _tasks(DEFAULT, **{"simulation.spin_side_slip_deg": 8, "simulation.max_side_slip_abort_deg": 10})
    fast, in_lanes = _simulate(swd, True, monkeypatch)
    slow, _ = _simulate(swd, False, monkeypatch)
    assert in_lanes
    ended = np.asarray(slow.n_valid) < len(slow.signals["time_s"])
    assert 0 < ended.sum() < len(ended), "the test needs runs that end early and runs that do not"
    assert len(set(np.asarray(slow.n_valid)[ended])) > 1, "runs ending at different steps"
    _assert_same(fast, slow)


def test_part_of_a_batch_in_lanes(monkeypatch):
    """A thread's runs of a batch (``only``): its rows in lanes are the scalar loop's."""
    _, swd, _ = _tasks(DEFAULT)
    n = len(swd.batch.labels)
    only = np.arange(1, n, 3)
    fast, in_lanes = _simulate(swd, True, monkeypatch, only=only)
    slow, _ = _simulate(swd, False, monkeypatch, only=only)
    assert in_lanes
    for name, values in fast.signals.items():
        if name != "time_s":
            np.testing.assert_allclose(values[only], slow.signals[name][only], rtol=1e-12, atol=0.0, equal_nan=True,
                                       err_msg=name)


def test_batches_the_lanes_cannot_take_step_by_the_scalar_loop(monkeypatch):
    _, swd, dlc = _tasks(DEFAULT)
    records = cosimulation._records(swd.vehicle, swd.controller, swd.batch, swd.settings, len(swd.batch.labels),
                                    swd.settings.dt_s)
    runs, tires = records[1], records[3]
    n = len(runs)
    assert lanes.usable(n, runs, tires, swd.settings)
    assert not lanes.usable(lanes.MIN_RUNS - 1, runs, tires, swd.settings)        # a small batch
    other_mu = runs.copy()
    other_mu["mu"][0] = 0.5
    assert not lanes.usable(n, other_mu, tires, swd.settings)                      # the tire call takes one mu
    split = runs.copy()
    split["mu_lf"][:] = 0.2
    assert not lanes.usable(n, split, tires, swd.settings)                         # a mu-split
    other_tire = tires.copy()
    other_tire["p_kx1"][3] *= 1.1
    assert not lanes.usable(n, runs, other_tire, swd.settings)                     # one tire record
    assert not lanes.usable(n, runs, tires, swd.settings._replace(external_controller=object()))
    monkeypatch.setattr(lanes, "ENABLED", False)
    assert not lanes.usable(n, runs, tires, swd.settings)
    # The DLC's four cases are below MIN_RUNS: the scalar loop.
    _, in_lanes = _simulate(dlc, True, monkeypatch)
    assert not in_lanes
