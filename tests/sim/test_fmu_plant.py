"""A plant FMU (FMI 2.0 co-simulation) in place of the built-in plant, built at test time with
pythonfmu: an FMU whose doStep integrates the bench's own 8-DOF model (its right-hand side and
integrator, one step of dt) gives the compiled path's verdict and SwD metrics, with the IVDC
and with a Python controller; a bad plant FMU is a config problem, one failing at a step ends
that run only.

Stated tolerance: an FMU's outputs after a step are the state at its end with the inputs held,
so the ECU reads the lateral acceleration one input step (1 ms) later than in the compiled
loop, and the record shows it one step on; the SwD metrics agree within the peak yaw rate's 1 %,
the ratios' 0.1 percentage points and the displacement's 0.01 m (measured with the IVDC at
e851ec0: 0.001 %, 0.0002 percentage points, 0.001 m; before the actuators moved to the step's
end 0.1 %, 0.001, 0.004 m).
"""

from pathlib import Path

import pytest
from click.testing import CliRunner
from pythonfmu.builder import FmuBuilder

from ivdc_bench.cli.commands import cli
from ivdc_bench.config import load_config
from ivdc_bench.controller.interface import PythonControllerSpec
from ivdc_bench.procedures.context import context_from_config
from ivdc_bench.procedures.swd import judge_swd, plan_swd
from ivdc_bench.sim import simulate as sim
from ivdc_bench.sim.fmu_plant import check_plant_fmu, plant_spec_from_config
from tests.conftest import IDEAL_CHAIN

REPO = Path(__file__).resolve().parents[2]
QUICK = REPO / "configs" / "quick.yaml"

PLANT_FMU = '''
import math, sys
sys.path.insert(0, {repo!r})
import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

OUTS = ("r", "ay", "ay_acc", "vx", "vy", "x", "y", "psi", "phi", "beta", "w_fl", "w_fr", "w_rl", "w_rr")


class Plant8Dof(Fmi2Slave):
    """The bench's 8-DOF plant, one step of its integrator per doStep (steer in deg)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.delta_deg = self.t_fl = self.t_fr = self.t_rl = self.t_rr = self.t_drive = 0.0
        self.v0 = 22.0
        self.mu = 0.9
        self.fail_after_s = 1.0e9
        for o in OUTS:
            setattr(self, o, 0.0)
        for name in ("delta_deg", "t_fl", "t_fr", "t_rl", "t_rr", "t_drive"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in OUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        for name in ("v0", "mu", "fail_after_s"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self._m = None

    def _start(self, dt):
        from ivdc_bench.plant import tire
        from ivdc_bench.plant import vehicle as veh
        from ivdc_bench.config import load_part
        from ivdc_bench.sim import loop

        p = veh.params_from_config(load_part({vehicle!r}, "vehicle").config)
        self._veh, self._loop, self._dt = veh, loop, dt
        self._p = veh.record(p, 1, dt).view(np.ndarray)[0]
        self._t = tire.record(p.tire, 1).view(np.ndarray)[0]
        self._w = loop.scratch()
        self._x = veh.initial_state(1, self.v0, p)[0]
        self._prev = np.zeros(veh.N_DERIVED)
        self._prev2 = np.zeros(veh.N_DERIVED)
        self._dx_prev = np.zeros(veh.N_STATES)
        self._w_prev = np.zeros(4)
        self._first = True

    def _rhs(self, x, dx, der):
        """The right-hand side with the algebraic loops' inputs extrapolated from the last two steps."""
        w, u = self._w, np.array([self.t_fl, self.t_fr, self.t_rl, self.t_rr])
        lagged = np.zeros(self._veh.N_DERIVED)
        self._veh.extrapolate_lagged(self._prev, self._prev2, lagged)
        self._veh.rhs(x, self.delta_deg * math.pi / 180.0, u, self.t_drive, self.mu, lagged, self._p, self._t, dx,
                      w.jac, der, w.wheels)

    def _outputs(self, x, der):
        veh = self._veh
        self.r, self.vx, self.vy, self.phi = x[veh.R], x[veh.VX], x[veh.VY], x[veh.PHI]
        self.x, self.y, self.psi = x[veh.X], x[veh.Y], x[veh.PSI]
        self.w_fl, self.w_fr, self.w_rl, self.w_rr = (float(v) for v in x[veh.W_FL:veh.W_RR + 1])
        self.ay, self.ay_acc, self.beta = der[veh.D_AY], der[veh.D_AY_SENSOR], der[veh.D_BETA]

    def exit_initialization_mode(self):
        self._start(1e-3)
        der, dx = np.zeros(self._veh.N_DERIVED), np.zeros(self._veh.N_STATES)
        self._rhs(self._x, dx, der)
        self._outputs(self._x, der)

    def do_step(self, t, dt):
        """One step of the bench's integrator (ivdc_bench.sim.loop.integrate), as the loop takes it."""
        if t >= self.fail_after_s:
            return False
        veh, w = self._veh, self._w
        dx, der, x_new = np.zeros(veh.N_STATES), np.zeros(veh.N_DERIVED), np.zeros(veh.N_STATES)
        self._rhs(self._x, dx, der)
        self._loop.integrate(self._x, dx, self._dx_prev, self._w_prev, self._first, w.jac, dt, x_new)
        self._first = False
        self._prev2, self._prev = self._prev, der
        self._w_prev = self._x[veh.W_FL:veh.W_RR + 1].copy()
        self._dx_prev, self._x = dx, x_new
        out_der = np.zeros(veh.N_DERIVED)
        self._rhs(self._x, np.zeros(veh.N_STATES), out_der)   # outputs at the step's end, inputs held
        self._outputs(self._x, out_der)
        return True
'''

MAPPING = {
    "inputs": {"road_wheel_rad": {"variable": "delta_deg", "unit": "deg"}, "brake_lf_nm": {"variable": "t_fl"},
               "brake_rf_nm": {"variable": "t_fr"}, "brake_lr_nm": {"variable": "t_rl"},
               "brake_rr_nm": {"variable": "t_rr"}, "drive_torque_nm": {"variable": "t_drive"}},
    "outputs": {"yaw_rate_rad_s": {"variable": "r"}, "ay_mps2": {"variable": "ay"},
                "ay_sensor_mps2": {"variable": "ay_acc"}, "vx_mps": {"variable": "vx"}, "vy_mps": {"variable": "vy"},
                "x_m": {"variable": "x"}, "y_m": {"variable": "y"}, "heading_rad": {"variable": "psi"},
                "roll_rad": {"variable": "phi"}, "side_slip_rad": {"variable": "beta"},
                "wheel_speed_lf_rad_s": {"variable": "w_fl"}, "wheel_speed_rf_rad_s": {"variable": "w_fr"},
                "wheel_speed_lr_rad_s": {"variable": "w_rl"}, "wheel_speed_rr_rad_s": {"variable": "w_rr"}},
    "run_parameters": {"initial_speed_mps": {"variable": "v0"}, "mu": {"variable": "mu"}},
}


@pytest.fixture(scope="module")
def plant_fmu(tmp_path_factory):
    base = tmp_path_factory.mktemp("plant")
    script = base / "plant_8dof.py"
    script.write_text(PLANT_FMU.format(repo=str(REPO),
                                       vehicle=str(REPO / "configs" / "vehicles" / "thesis_table31.yaml")))
    return Path(FmuBuilder.build_FMU(script, dest=base))


class _PlantCfg:
    def __init__(self, fmu):
        self.type, self.fmu = "fmu", fmu


#: The test FMU is the 8-DOF model with the instant tires, the compiled plant the same on the ideal
#: chain (the production chain's accelerometer lever arms need the yaw acceleration an FMU does not give).
INSTANT_TIRES = IDEAL_CHAIN


def _task(*overrides):
    cfg = load_config(QUICK, ["procedures.swd.vehicles=[controlled]", *INSTANT_TIRES, *overrides]).config
    ctx = context_from_config(cfg)
    task, plan = plan_swd(ctx, cfg.procedures.swd, 30.2, 90.0)
    return ctx, cfg, task, plan


def _judge(ctx, cfg, task, plan, **settings):
    resp = sim.simulate(task.vehicle, task.controller, task.batch, task.settings._replace(**settings))
    return resp, judge_swd(ctx, resp, plan, cfg.procedures.swd, 30.2)


def _assert_close(rows_a, rows_b):
    for a, b in zip(rows_a, rows_b):
        assert a["passed"] == b["passed"] and a["outcome"] == b["outcome"], a["run_id"]
        assert b["peak_yaw_rate_deg_s"] == pytest.approx(a["peak_yaw_rate_deg_s"], rel=0.01)
        assert abs(b["ratio_1_pct"] - a["ratio_1_pct"]) < 0.1 and abs(b["ratio_175_pct"] - a["ratio_175_pct"]) < 0.1
        assert abs(b["displacement_m"] - a["displacement_m"]) < 0.01


@pytest.mark.parametrize("controller", ["ivdc", "python"])
def test_plant_fmu_of_the_8dof_gives_the_compiled_verdict_and_metrics(plant_fmu, controller):
    ctx, cfg, task, plan = _task()
    spec = plant_spec_from_config(_PlantCfg({"path": str(plant_fmu), **MAPPING}))
    ext = None if controller == "ivdc" else PythonControllerSpec(
        f"{REPO / 'examples' / 'controllers' / 'pi_yaw_rate.py'}:PiYawRateController", ())
    _, (rows_c, res_c) = _judge(ctx, cfg, task, plan, external_controller=ext)
    resp, (rows_f, res_f) = _judge(ctx, cfg, task, plan, external_controller=ext, plant=spec)
    assert res_c["verdicts"] == res_f["verdicts"]
    _assert_close(rows_c, rows_f)
    assert resp.signals["brake_lf_nm"][1].max() > 100.0 or resp.signals["brake_rf_nm"][1].max() > 100.0


def test_plant_fmu_failing_at_a_step_ends_that_run_only(plant_fmu):
    _, _, task, _ = _task()
    mapping = {"path": str(plant_fmu), **MAPPING, "parameters": {"fail_after_s": 1.5}}
    spec = plant_spec_from_config(_PlantCfg(mapping))
    two = task.batch._replace(t_end_s=1.0)      # ends before the failure: both ok
    ok = sim.simulate(task.vehicle, task.controller, two, task.settings._replace(plant=spec))
    assert ok.outcome == ("ok", "ok")
    bad = sim.simulate(task.vehicle, task.controller, task.batch, task.settings._replace(plant=spec))
    assert bad.outcome == ("plant-error", "plant-error") and bad.event_time_s[0] == pytest.approx(1.5)


@pytest.mark.parametrize("edit, key, words", [
    (lambda m: m["outputs"].pop("vx_mps"), "outputs.vx_mps", "a plant FMU must give it"),
    (lambda m: m["inputs"].pop("road_wheel_rad"), "inputs", "the plant must be steered"),
    (lambda m: m["inputs"].update(handwheel_rad={"variable": "t_drive"}), "inputs", "map either it"),
    (lambda m: m["outputs"].update(yaw_rate_rad_s={"variable": "yaw"}), "outputs.yaw_rate_rad_s.variable",
     "no variable 'yaw'"),
    (lambda m: m["run_parameters"].update(mu={"variable": "t_fl"}), "run_parameters.mu.variable",
     "has causality 'input'"),
    (lambda m: m["outputs"].update(vx_mps={"variable": "vx", "unit": "deg"}), "outputs.vx_mps.unit",
     "unit mismatch"),
])
def test_bad_plant_mappings_name_the_key(plant_fmu, edit, key, words):
    mapping = {"path": str(plant_fmu), **{k: dict(v) for k, v in MAPPING.items()}}
    edit(mapping)
    problems, _ = check_plant_fmu(mapping)
    assert any(k == key and words in m for k, m in problems), problems


def test_cli_runs_a_swd_on_the_plant_fmu_and_refuses_a_bad_one(plant_fmu, tmp_path):
    import yaml

    good = {"extends": str(QUICK), "plant": {"type": "fmu", "fmu": {"path": str(plant_fmu), **MAPPING}}}
    f = tmp_path / "plant.yaml"
    f.write_text(yaml.safe_dump(good))
    small = ["--set", "procedures.sis=null", "--set", "procedures.dlc=null", "--set", "procedures.swd.amplitude_deg=30",
             "--set", "procedures.swd.fixed_amplitudes_deg=[270]", "--set", "procedures.swd.vehicles=[controlled]",
             "-q", "--no-report", "--no-gate"]
    res = CliRunner().invoke(cli, ["run", str(f), "-o", str(tmp_path / "out"), *small])
    assert res.exit_code == 0, res.output
    bad = {**good, "plant": {"type": "fmu", "fmu": {**good["plant"]["fmu"], "outputs": {"vx_mps": {"variable": "vx"}}}}}
    f.write_text(yaml.safe_dump(bad))
    res = CliRunner().invoke(cli, ["run", str(f), "-o", str(tmp_path / "bad"), *small])
    assert res.exit_code == 2 and "plant.fmu" in res.output and "yaw_rate_rad_s" in res.output
    assert "Traceback" not in res.output
