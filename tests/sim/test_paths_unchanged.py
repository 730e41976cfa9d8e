"""The external stages give the numbers of the reference: a Python controller and a controller
FMU on the built-in plant (the shipped examples, examples/controllers/pi_yaw_rate*.yaml), and the
plant FMU of tests/sim/test_fmu_plant.py with the compiled IVDC, with the Python controller and
failing at a step, each compared with its records (tests/data/paths_reference.npz: the SwD series
of 60 and 270 deg, controlled; 16 signals at 20 Hz, the outcomes, the valid samples and the event
times).

Bit for bit: the reference was first written at the branch point of the one loop (f8928ca), whose
loop ran the arithmetic of the three loops it replaced in their order, and written again when the
actuators moved to the step's end (their outputs at the step's start in the right-hand side; the
commit that changed ``ivdc_bench/sim/loop.py``'s step order and this file together). Nothing else
may move, not even a last bit. The reference holds this machine's maths library's last bits
(numpy's and libm's sine, the FMUs' own numpy): on another, the controlled runs' sliding modes
turn such differences into visible ones, and the file is written again from the tree that wrote
it (``git archive COMMIT | tar -x -C OLD``) with this module's writer::

    PYTHONPATH=OLD python tests/sim/test_paths_unchanged.py --write tests/data/paths_reference.npz
"""

from __future__ import annotations

import sys
from pathlib import Path

if __name__ == "__main__":      # the writer: the tree on PYTHONPATH simulates, this one's tests give the cases
    sys.path.append(str(Path(__file__).resolve().parents[2]))

import numpy as np
import pytest

import ivdc_bench
from ivdc_bench.config import load_config
from ivdc_bench.controller.interface import PythonControllerSpec
from ivdc_bench.procedures.context import context_from_config
from ivdc_bench.procedures.swd import plan_swd
from ivdc_bench.sim import simulate as sim
from ivdc_bench.sim.fmu_plant import plant_spec_from_config
from tests.conftest import IDEAL_CHAIN
from tests.sim.test_fmu_plant import MAPPING, PLANT_FMU, _PlantCfg

REFERENCE = Path(__file__).resolve().parents[2] / "tests" / "data" / "paths_reference.npz"
#: The simulating tree: its configs, examples and plant (the writer's, when it writes).
ROOT = Path(ivdc_bench.__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "controllers"
QUICK = ROOT / "configs" / "quick.yaml"
#: The series of every case: both amplitudes of the quick config, counter-clockwise, controlled.
SERIES = ["procedures.swd.vehicles=[controlled]", "procedures.swd.directions=[ccw]",
          "procedures.swd.fixed_amplitudes_deg=[60,270]"]
SIGNALS = ("handwheel_rad", "road_wheel_rad", "afs_correction_rad", "yaw_rate_rad_s", "yaw_rate_des_rad_s",
           "ay_mps2", "ay_sensor_mps2", "vx_mps", "side_slip_rad", "y_m", "heading_rad", "brake_lf_nm",
           "brake_rf_nm", "brake_lr_nm", "brake_rr_nm", "drive_torque_nm")
#: Every 10th recorded sample (200 Hz recorded): 20 Hz (a change anywhere reaches every later sample).
EVERY = 10
CASES = ("python_pi", "fmu_pi", "fmu_plant_ivdc", "fmu_plant_python_pi", "fmu_plant_fails")


def build_fmus(base: Path) -> dict:
    """The example PI controller's FMU and the 8-DOF plant FMU, built with pythonfmu into ``base``."""
    from pythonfmu.builder import FmuBuilder

    script = base / "plant_8dof.py"
    script.write_text(PLANT_FMU.format(repo=str(ROOT), vehicle=str(ROOT / "configs" / "vehicles" /
                                                                    "thesis_table31.yaml")))
    return {"plant": Path(FmuBuilder.build_FMU(script, dest=base)),
            "pi": Path(FmuBuilder.build_FMU(EXAMPLES / "pi_yaw_rate_fmu.py", dest=base,
                                            project_files={EXAMPLES / "pi_yaw_rate.py"}))}


def _task(config: Path, *overrides):
    cfg = load_config(config, [*SERIES, *IDEAL_CHAIN, *overrides]).config      # the numbers of the ideal bench
    task, _ = plan_swd(context_from_config(cfg), cfg.procedures.swd, 30.2, 90.0)
    return task


def simulate_case(case: str, fmus: dict):
    """The Response of ``case`` (:data:`CASES`)."""
    python_pi = PythonControllerSpec(f"{EXAMPLES / 'pi_yaw_rate.py'}:PiYawRateController", ())
    plant = plant_spec_from_config(_PlantCfg({"path": str(fmus["plant"]), **MAPPING}))
    if case == "python_pi":
        task = _task(EXAMPLES / "pi_yaw_rate.yaml")
        settings = task.settings
    elif case == "fmu_pi":
        task = _task(EXAMPLES / "pi_yaw_rate_fmu.yaml", f"controller.fmu.path={fmus['pi']}")
        settings = task.settings
    elif case == "fmu_plant_ivdc":
        task = _task(QUICK)
        settings = task.settings._replace(plant=plant)
    elif case == "fmu_plant_python_pi":
        task = _task(QUICK, "simulation.controller_period_s=0.01")
        settings = task.settings._replace(plant=plant, external_controller=python_pi)
    else:
        failing = plant_spec_from_config(_PlantCfg({"path": str(fmus["plant"]), **MAPPING,
                                                    "parameters": {"fail_after_s": 1.5}}))
        task = _task(QUICK)
        settings = task.settings._replace(plant=failing)
    return sim.simulate(task.vehicle, task.controller, task.batch, settings)


def numbers(resp) -> dict:
    """What the reference keeps of a Response."""
    out = {name: resp.signals[name][:, ::EVERY] for name in SIGNALS}
    out["n_valid"] = np.asarray(resp.n_valid, np.int64)
    out["event_time_s"] = np.asarray(resp.event_time_s, float)
    out["outcome"] = np.array(resp.outcome)
    return out


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    return build_fmus(tmp_path_factory.mktemp("paths"))


@pytest.fixture(scope="module")
def reference():
    with np.load(REFERENCE) as f:
        return {k: f[k] for k in f.files}


@pytest.mark.parametrize("case", CASES)
def test_the_external_stages_give_the_numbers_of_before(case, fmus, reference):
    now = numbers(simulate_case(case, fmus))
    for key, value in now.items():
        np.testing.assert_array_equal(value, reference[f"{case}/{key}"], err_msg=f"{case}: {key}")


def test_the_reference_holds_what_the_cases_claim(reference):
    # the failing plant ends both runs at its step of 1.5 s; the others complete, the brakes acted
    assert list(reference["fmu_plant_fails/outcome"]) == ["plant-error", "plant-error"]
    np.testing.assert_allclose(reference["fmu_plant_fails/event_time_s"], 1.5)
    for case in CASES[:-1]:
        assert set(reference[f"{case}/outcome"]) <= {"ok", "spin-out"}, case
        assert np.nanmax(reference[f"{case}/brake_lf_nm"]) + np.nanmax(reference[f"{case}/brake_rf_nm"]) > 100.0


def _write(path: Path) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        built = build_fmus(Path(tmp))
        data = {f"{case}/{k}": v for case in CASES for k, v in numbers(simulate_case(case, built)).items()}
    np.savez_compressed(path, **data)
    print(f"{path}: {len(data)} arrays from {Path(ivdc_bench.__file__).parent}")


if __name__ == "__main__":
    if sys.argv[1:2] != ["--write"] or len(sys.argv) != 3:
        sys.exit("usage: PYTHONPATH=TREE python tests/sim/test_paths_unchanged.py --write FILE.npz")
    _write(Path(sys.argv[2]))
