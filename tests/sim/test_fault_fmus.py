"""A user's FMU that fails, emits NaN, crashes or hangs ends only the runs it was stepping, each
named (cause, FMU, time, evidence), and the other runs complete with the results a clean batch
gives (tests/fault_fmus.py builds the FMUs; the faults hit the 270 deg run, not the 60 deg one)."""

import numpy as np
import pytest

from ivdc_bench.config import load_config
from ivdc_bench.controller.fmu import fmu_spec_from_config
from ivdc_bench.procedures.context import context_from_config
from ivdc_bench.procedures.swd import plan_swd
from ivdc_bench.sim import simulate as sim
from ivdc_bench.sim.fmu_plant import plant_spec_from_config
from tests.fault_fmus import (
    CONTROLLER_MAPPING,
    FAULT_ERROR,
    FAULT_HANG,
    FAULT_NAN,
    FAULT_SEGV,
    PLANT_MAPPING,
)

from .test_fmu_plant import QUICK, _PlantCfg

#: The fault from 1 s on, in the run whose steer reaches this (the 270 deg run, in its first lobe).
PLANT_STEER_DEG, CONTROLLER_STEER_DEG = 8.0, 120.0


def _task(*overrides):
    # The AFS off: the plant FMU's steer is then the driver's (handwheel / ratio), so which run reaches
    # PLANT_STEER_DEG does not depend on how the controller's AFS is tuned; the brakes still act.
    cfg = load_config(QUICK, ["procedures.swd.vehicles=[controlled]", "simulation.controller_period_s=0.005",
                              "simulation.fmu_call_timeout_s=1.5", "controller.afs.enabled=false",
                              *overrides]).config
    task, _ = plan_swd(context_from_config(cfg), cfg.procedures.swd, 22.0, 90.0)
    return task


def _plant(fmus, fault=0, **params):
    p = {"fault": fault, "fault_min_steer_deg": PLANT_STEER_DEG, **params}
    return plant_spec_from_config(_PlantCfg({"path": str(fmus["plant"]), **PLANT_MAPPING, "parameters": p}))


def _controller(fmus, fault=0):
    return fmu_spec_from_config({"path": str(fmus["controller"]), **CONTROLLER_MAPPING,
                                 "parameters": {"fault": fault, "fault_min_steer_deg": CONTROLLER_STEER_DEG}})


def _simulate(task, **settings):
    return sim.simulate(task.vehicle, task.controller, task.batch, task.settings._replace(**settings))


@pytest.fixture(scope="module")
def clean(fault_fmus):
    """The two runs (60 and 270 deg) with faultless FMUs: what the surviving run must equal."""
    task = _task()
    return task, {"plant": _simulate(task, plant=_plant(fault_fmus)),
                  "controller": _simulate(task, external_controller=_controller(fault_fmus))}


PLANT_CASES = [
    (FAULT_ERROR, {}, "plant-error", "plant error (plant FMU ToyPlant.fmu) at t = ",
     ["fmi2DoStep returned fmi2Discard", "[fmi2Error] tire table lookup out of range at t = "]),
    (FAULT_NAN, {}, "invalid-signal", "(plant FMU ToyPlant.fmu) at t = ", ["plant output AVz (yaw_rate_rad_s) is NaN"]),
    (FAULT_NAN, {"nan_output": 1}, "invalid-signal", "at t = ", ["plant output Beta (side_slip_rad) is NaN"]),
    (FAULT_SEGV, {}, "plant-crash", "plant crash (plant FMU ToyPlant.fmu) at t = ",
     ["the process running it died (SIGSEGV) in fmi2DoStep"]),
    (FAULT_HANG, {}, "plant-timeout", "plant timeout (plant FMU ToyPlant.fmu) at t = ",
     ["fmi2DoStep did not return within 1.5 s (simulation.fmu_call_timeout_s)"]),
]


@pytest.mark.parametrize("fault, params, outcome, head, words", PLANT_CASES,
                         ids=["error", "nan", "nan-optional", "segfault", "hang"])
def test_a_failing_plant_fmu_ends_only_its_run_named(fault_fmus, clean, fault, params, outcome, head, words):
    task, ok = clean
    resp = _simulate(task, plant=_plant(fault_fmus, fault, **params))
    assert resp.outcome[1] == outcome
    text = resp.failure_text(1)
    assert head in text and all(w in text for w in words), text
    assert 1.0 < resp.event_time_s[1] < 2.0 and f"t = {resp.event_time_s[1]:.3f} s" in text
    assert resp.outcome[0] == ok["plant"].outcome[0] == "ok" and resp.failure(0) is None
    np.testing.assert_array_equal(resp.run(0)["yaw_rate_rad_s"], ok["plant"].run(0)["yaw_rate_rad_s"])
    run = resp.run(1)                          # the failed run's record, up to its failure
    assert run["time_s"][-1] <= resp.event_time_s[1] and np.all(np.isfinite(run["yaw_rate_rad_s"]))


CONTROLLER_CASES = [
    (FAULT_ERROR, "controller-error", ["controller error (controller FMU ToyController.fmu) at t = 1.",
                                       "fmi2DoStep returned fmi2Discard", "tire table lookup out of range"]),
    (FAULT_NAN, "invalid-signal", ["(controller FMU ToyController.fmu) at t = 1.",
                                   "controller output brake_lf_nm is NaN"]),
    (FAULT_SEGV, "controller-crash", ["controller crash (controller FMU ToyController.fmu) at t = 1.",
                                      "died (SIGSEGV) in fmi2DoStep"]),
    (FAULT_HANG, "controller-timeout", ["controller timeout (controller FMU ToyController.fmu) at t = 1.",
                                        "fmi2DoStep did not return within 1.5 s"]),
]


@pytest.mark.parametrize("fault, outcome, words", CONTROLLER_CASES, ids=["error", "nan", "segfault", "hang"])
def test_a_failing_controller_fmu_ends_only_its_run_named(fault_fmus, clean, fault, outcome, words):
    task, ok = clean
    resp = _simulate(task, external_controller=_controller(fault_fmus, fault))
    assert resp.outcome[1] == outcome
    text = resp.failure_text(1)
    assert all(w in text for w in words), text
    assert 1.0 < resp.event_time_s[1] < 2.0 and f"t = {resp.event_time_s[1]:.3f} s" in text
    assert resp.outcome[0] == ok["controller"].outcome[0] and resp.failure(0) is None
    np.testing.assert_array_equal(resp.run(0)["brake_lf_nm"], ok["controller"].run(0)["brake_lf_nm"])


def test_the_controller_fmu_is_not_called_in_runs_where_it_does_not_act(fault_fmus):
    # an FMU that fails at once: the uncontrolled runs never call it and end as the bare car
    task = _task("procedures.swd.vehicles=[uncontrolled]")
    spec = fmu_spec_from_config({"path": str(fault_fmus["controller"]), **CONTROLLER_MAPPING,
                                 "parameters": {"fault": FAULT_SEGV, "fault_at_s": 0.0}})
    assert not task.batch.actuate_afs.any() and not task.batch.actuate_dyc.any()
    with_fmu = _simulate(task, external_controller=spec)
    bare = _simulate(task, external_controller=None)
    assert with_fmu.outcome == bare.outcome and "controller-crash" not in with_fmu.outcome
    np.testing.assert_array_equal(with_fmu.signals["yaw_rate_rad_s"], bare.signals["yaw_rate_rad_s"])
