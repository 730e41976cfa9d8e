"""A run whose simulation could not be completed never reads as a vehicle FAIL (issue 29), end to
end through the CLI: a user's plant or controller FMU that fails, emits NaN, crashes or hangs at
a step, an FMU without this machine's binary or with units the mapping contradicts, and the
built-in plant diverging numerically. For each: the exit code, the line the user reads, the
manifest's cause, the results directory; a crash and a hang end only their run, the others
complete. The FMUs are tests/fault_fmus.py's (pythonfmu)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from ivdc_bench.cli.commands import cli
from ivdc_bench.cli.exit_codes import EXIT_INCOMPLETE
from tests.fault_fmus import (
    CONTROLLER_MAPPING,
    FAULT_ERROR,
    FAULT_HANG,
    FAULT_NAN,
    FAULT_SEGV,
    PLANT_MAPPING,
    declare_unit,
    repackaged,
)

REPO = Path(__file__).resolve().parents[2]
QUICK = REPO / "configs" / "quick.yaml"
#: Two SwD runs (60 and 270 deg) at a given A: the faults are set to hit the 270 deg run only.
SWD_ONLY = {"procedures": {"sis": None, "dlc": None,
                           "swd": {"amplitude_deg": 22.0, "fixed_amplitudes_deg": [60, 270],
                                   "vehicles": ["controlled"]}},
            "simulation": {"fmu_call_timeout_s": 1.5}}


def _config(tmp_path: Path, extra: dict, base: dict = SWD_ONLY) -> Path:
    merged = {"extends": str(QUICK), **base}
    for key, value in extra.items():
        merged[key] = {**merged.get(key, {}), **value} if isinstance(value, dict) and key in merged else value
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump(merged))
    return path


def _run(config: Path, out: Path, *extra):
    return CliRunner().invoke(cli, ["run", str(config), "-o", str(out), "--no-report", "-j", "1", *extra])


def _plant(fmus, fault, **params):
    # The AFS off: the plant FMU's steer is the driver's, so the fault hits the 270 deg run, not the 60 deg
    # one, whatever the AFS's tuning (tests/sim/test_fault_fmus.py).
    return {"plant": {"type": "fmu", "fmu": {"path": str(fmus["plant"]), **PLANT_MAPPING,
                                             "parameters": {"fault": fault, "fault_min_steer_deg": 8.0, **params}}},
            "controller": {"afs": {"enabled": False}}}


def _controller(fmus, fault, **params):
    return {"controller": {"type": "fmu", "fmu": {
        "path": str(fmus["controller"]), **CONTROLLER_MAPPING,
        "parameters": {"fault": fault, "fault_min_steer_deg": 120.0, **params}}}}


def _assert_incomplete(res, out: Path, outcome: str, words: list):
    """Exit 6, the verdict line INCOMPLETE naming the failed run, the manifest's cause, and the
    results directory with the run that completed judged."""
    assert res.exit_code == EXIT_INCOMPLETE, res.output
    assert "Traceback" not in res.output
    line = res.stdout.splitlines()[0]
    assert line.startswith("INCOMPLETE: the simulation could not be completed, no FMVSS 126"), line
    assert "the sine-with-dwell series could not be completed: 1 of 2 runs (first: swd_controlled_ccw_02: " in line
    assert all(w in line for w in words), line
    assert "FAIL" not in line and "A not reached" not in line
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["simulation_completed"] is False
    (cause,) = manifest["incomplete_runs"]
    assert cause["run_id"] == "swd_controlled_ccw_02" and cause["outcome"] == outcome
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"]["state"] == "incomplete" and summary["incomplete_runs"] == manifest["incomplete_runs"]
    first, second = summary["tables"]["swd"]
    assert first["outcome"] == "ok" and first["passed"] in (True, False)      # the other run: judged
    assert second["outcome"] == outcome and second["passed"] is None
    assert (out / "timeseries" / "swd.parquet").is_file()
    return cause


@pytest.mark.parametrize("fault, params, outcome, words", [
    (FAULT_ERROR, {}, "plant-error", ["plant error (plant FMU ToyPlant.fmu) at t = 1.", "fmi2DoStep returned",
                                      "tire table lookup out of range"]),
    (FAULT_NAN, {}, "invalid-signal", ["(plant FMU ToyPlant.fmu) at t = 1.",
                                       "plant output AVz (yaw_rate_rad_s) is NaN"]),
    (FAULT_NAN, {"nan_output": 1}, "invalid-signal", ["plant output Beta (side_slip_rad) is NaN"]),
    (FAULT_SEGV, {}, "plant-crash", ["plant crash (plant FMU ToyPlant.fmu) at t = 1.", "(SIGSEGV) in fmi2DoStep"]),
    (FAULT_HANG, {}, "plant-timeout", ["plant timeout (plant FMU ToyPlant.fmu) at t = 1.",
                                       "fmi2DoStep did not return within 1.5 s"]),
], ids=["error", "nan", "nan-optional", "segfault", "hang"])
def test_a_plant_fmu_that_fails_is_named_and_the_bench_goes_on(fault_fmus, tmp_path, fault, params, outcome, words):
    out = tmp_path / "out"
    res = _run(_config(tmp_path, _plant(fault_fmus, fault, **params)), out)
    cause = _assert_incomplete(res, out, outcome, words)
    assert cause["component"] == "plant FMU ToyPlant.fmu" and 1.0 < cause["time_s"] < 2.0


@pytest.mark.parametrize("fault, outcome, words", [
    (FAULT_ERROR, "controller-error", ["controller error (controller FMU ToyController.fmu) at t = 1.",
                                       "tire table lookup out of range"]),
    (FAULT_NAN, "invalid-signal", ["controller output brake_lf_nm is NaN"]),
    (FAULT_SEGV, "controller-crash", ["controller crash (controller FMU ToyController.fmu)",
                                      "(SIGSEGV) in fmi2DoStep"]),
    (FAULT_HANG, "controller-timeout", ["controller timeout (controller FMU ToyController.fmu)",
                                        "did not return within 1.5 s"]),
], ids=["error", "nan", "segfault", "hang"])
def test_a_controller_fmu_that_fails_is_named_and_the_bench_goes_on(fault_fmus, tmp_path, fault, outcome, words):
    out = tmp_path / "out"
    res = _run(_config(tmp_path, _controller(fault_fmus, fault)), out)
    _assert_incomplete(res, out, outcome, words)


def test_the_controller_off_characterization_does_not_depend_on_the_controller_fmu(fault_fmus, tmp_path):
    """An FMU that crashes in every run it acts in: the SIS (controller on) could not be completed;
    the controller-off characterization and DLC's reference case never call it."""
    base = {"procedures": {"dlc": {"cases": ["none", "afs_dyc"], "end_s": 8.0}}}
    out = tmp_path / "out"
    res = _run(_config(tmp_path, _controller(fault_fmus, FAULT_SEGV, fault_at_s=0.0, fault_min_steer_deg=0.0),
                       base=base), out)
    assert res.exit_code == EXIT_INCOMPLETE, res.output
    line = res.stdout.splitlines()[0]
    assert line.startswith("INCOMPLETE:") and "the slowly increasing steer could not be completed: 2 of 2 runs" in line
    summary = json.loads((out / "summary.json").read_text())
    char = summary["characterization"]
    assert char["a_deg"] > 10 and char["circle"]["understeer_gradient_deg_per_g"] > 0 and not char["incomplete_runs"]
    dlc = {r["case"]: r["outcome"] for r in summary["tables"]["dlc"]}
    assert dlc == {"none": "spin-out", "afs_dyc": "controller-crash"}


def test_an_fmu_without_this_machines_binary_is_refused_at_validate(fault_fmus, tmp_path):
    fmu = repackaged(fault_fmus["plant"], tmp_path / "VehiclePlant_win64.fmu", keep=lambda n: "/linux64/" not in n)
    plant = {"plant": {"type": "fmu", "fmu": {"path": str(fmu), **PLANT_MAPPING}}}
    config = _config(tmp_path, plant)
    for args in (["validate", str(config)], ["run", str(config), "-o", str(tmp_path / "out"), "-q"]):
        res = CliRunner().invoke(cli, args)
        assert res.exit_code == 2, res.output
        assert "plant.fmu: path: VehiclePlant_win64.fmu has no linux64 binary (it has: win64)" in res.stderr
    assert not (tmp_path / "out").exists()


def test_declared_units_are_checked_never_dropped(fault_fmus, tmp_path):
    fmu = repackaged(fault_fmus["plant"], tmp_path / "CarSimLike.fmu",
                     edit_xml=lambda x: declare_unit(declare_unit(x, "M_B_L1", "N-m"), "AVz", "1/s"))
    mapping = json.loads(json.dumps(PLANT_MAPPING))
    mapping["inputs"]["brake_lf_nm"]["unit"] = "N.m"
    config = _config(tmp_path, {"plant": {"type": "fmu", "fmu": {"path": str(fmu), **mapping}}})
    res = CliRunner().invoke(cli, ["validate", str(config)])
    assert res.exit_code == 2, res.output      # AVz declared 1/s (rad/s), mapped deg/s: 57 times off
    assert ("outputs.yaw_rate_rad_s.unit: unit mismatch: the mapping says 'deg/s', CarSimLike.fmu declares '1/s' "
            "for 'AVz' (= 1 rad/s)") in res.stderr
    mapping["outputs"]["yaw_rate_rad_s"]["unit"] = "rad/s"
    config = _config(tmp_path, {"plant": {"type": "fmu", "fmu": {"path": str(fmu), **mapping}}})
    res = CliRunner().invoke(cli, ["validate", str(config)])
    assert res.exit_code == 0, res.output
    assert "note: plant.fmu.inputs.brake_lf_nm.unit: CarSimLike.fmu's 'M_B_L1': 'N-m' read as N.m (CarSim's spelling)" \
        in res.stderr
    unknown = repackaged(fault_fmus["plant"], tmp_path / "Odd.fmu", edit_xml=lambda x: declare_unit(x, "Vx", "kph"))
    config = _config(tmp_path, {"plant": {"type": "fmu", "fmu": {"path": str(unknown), **PLANT_MAPPING}}})
    res = CliRunner().invoke(cli, ["validate", str(config)])
    assert res.exit_code == 2
    assert "Odd.fmu declares the unit 'kph' for 'Vx', which the bench does not know" in res.stderr


# --------------------------------------------------------------------------------------------
# The built-in plant diverging numerically: "could not be completed", never a verdict quoting 9e76 g
# --------------------------------------------------------------------------------------------

_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[+-]?\d+)?")


@pytest.mark.parametrize("overrides", [
    ["vehicle.mass_kg=5000", "vehicle.sprung_mass_kg=4800"],
    ["vehicle.roll_damping_nms_per_rad=100000", "simulation.dt_s=0.005", "simulation.controller_period_s=null",
     "simulation.output_rate_hz=100"],
], ids=["5000 kg", "dt too large"])
def test_a_diverged_simulation_is_incomplete_with_its_time_and_state(tmp_path, overrides):
    out = tmp_path / "out"
    sets = [a for o in [*overrides, "procedures.dlc=null"] for a in ("--set", o)]
    res = CliRunner().invoke(cli, ["run", str(QUICK), "-o", str(out), "--no-report", "-j", "1", *sets])
    assert res.exit_code == EXIT_INCOMPLETE, res.output
    line = res.stdout.splitlines()[0]
    assert line.startswith("INCOMPLETE:") and "A not reached" not in line
    assert re.search(r"sis_ccw_1: numerical divergence \(built-in plant\) at t = \d\.\d{3} s: the plant's [a-z ]+"
                     r"\S* reached ", line), line
    # the figures the line quotes: the time, the runs, the quantity that ran away (one step past its
    # bound) and the bound; nothing like the 9e76 g a judged record of a diverged run holds
    assert "e+" not in line and all(abs(float(v)) < 1e4 for v in _NUMBER.findall(line)), line
    summary = json.loads((out / "summary.json").read_text())
    assert summary["sis"]["completed"] is False and summary["sis"]["a_deg"] is None
    assert {r["outcome"] for r in summary["incomplete_runs"]} == {"diverged"}
    assert all(r["max_abs_ay_g"] is None for r in summary["tables"]["sis"])
