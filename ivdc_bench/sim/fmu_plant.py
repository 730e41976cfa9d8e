"""A plant FMU (FMI 2.0 co-simulation, through FMPy) in place of the built-in 8-DOF model.

The plant interface: what the bench sends a plant each step and what it reads back.

* inputs (:data:`PLANT_INPUTS`): the front road-wheel angle (handwheel / steering ratio + AFS
  correction) or the handwheel angle with the AFS correction apart, the four brake torques
  after the bench's brake actuators, the drive torque of the bench's longitudinal driver;
* outputs (:data:`PLANT_OUTPUTS`): yaw rate, lateral acceleration of the CG and speed are
  required; the accelerometer's lateral acceleration (default: the CG's), lateral velocity
  (default 0), position and heading (default: integrated by the bench from the speeds and the
  yaw rate), roll (default 0: the S7.11 roll correction then does nothing), side slip (default
  atan(v_y / v_x)), wheel speeds (default v_x / R_w) are read when mapped;
* run parameters (``run_parameters``): the initial speed and the road's mu of each run, set as
  the FMU's parameters before its initialization.

Selected in YAML with ``plant: {type: fmu, fmu: {path, inputs, outputs, parameters,
run_parameters}}`` (the mapping as for a controller FMU, :mod:`ivdc_bench.controller.fmu`).
The procedures, criteria and report run unchanged: :func:`simulate_fmu_plant` returns the same
:class:`~ivdc_bench.sim.response.Response` as the compiled loop (the signals the plant does not
give are NaN). The step, per run, in the compiled loop's order (:mod:`ivdc_bench.sim.loop`):
handwheel -> ECU (the compiled IVDC's kernel, or the configured controller, every ECU period)
-> actuators -> driver -> record -> ``doStep(t, dt)`` -> outcome. The FMU's outputs after a
step are its state at the step's end with the step's inputs held, so the ECU and the record see
the plant one input step later than in the compiled loop (the tests state the tolerance). Every
output read is checked (not finite, or beyond its envelope: ``invalid-signal``, naming the
output; a default stands in only for an output that is not mapped). A run whose FMU fails at a
step ends with the outcome ``plant-error`` (the FMI function and status, the FMU's last log
lines); one whose FMU crashes or hangs, ``plant-crash`` / ``plant-timeout``
(:mod:`ivdc_bench.sim.contained`); the other runs go on (:mod:`ivdc_bench.sim.outcomes`). Model
exchange plants (the bench integrating the FMU's derivatives) are not supported: a plant FMU
must be co-simulation. Open-loop maneuvers only (no closed-loop path driver).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..controller import ivdc
from ..controller.fmu import FmuCallError, FmuInstances, check_fmu
from ..controller.interface import WHEELS, Measurements
from ..errors import ControllerError
from ..plant import vehicle as veh
from ..plant.actuators import afs_actuator, brake_actuator
from ..plant.driver import drive_torque
from ..plant.steering import road_wheel_angle
from . import loop
from . import outcomes as oc
from .handwheel import handwheel_table, step_counts
from .response import OUTCOMES, Response
from .signals import N_RECORDED, NAMES

PLANT_INPUTS = ("road_wheel_rad", "handwheel_rad", "afs_correction_rad", *(f"brake_{w}_nm" for w in WHEELS),
                "drive_torque_nm")
PLANT_OUTPUTS = ("yaw_rate_rad_s", "ay_mps2", "ay_sensor_mps2", "vx_mps", "vy_mps", "x_m", "y_m", "heading_rad",
                 "roll_rad", "side_slip_rad", *(f"wheel_speed_{w}_rad_s" for w in WHEELS))
REQUIRED_OUTPUTS = ("yaw_rate_rad_s", "ay_mps2", "vx_mps")
RUN_PARAMETERS = ("initial_speed_mps", "mu")


def check_plant_fmu(cfg: dict):
    """``(problems, parts)`` of a plant FMU mapping (:func:`ivdc_bench.controller.fmu.check_fmu`),
    with the plant's own rules: the required outputs, one way of steering, the run parameters."""
    problems, parts = check_fmu(cfg, interface_inputs=PLANT_INPUTS, interface_outputs=PLANT_OUTPUTS, what="plant",
                                run_parameter_names=RUN_PARAMETERS)
    outs, ins = cfg.get("outputs") or {}, cfg.get("inputs") or {}
    if isinstance(outs, dict):
        problems += [(f"outputs.{name}", "a plant FMU must give it (the evaluation reads it)")
                     for name in REQUIRED_OUTPUTS if name not in outs]
    if isinstance(ins, dict):
        if "road_wheel_rad" not in ins and "handwheel_rad" not in ins:
            problems.append(("inputs", "map road_wheel_rad (or handwheel_rad): the plant must be steered"))
        if "road_wheel_rad" in ins and ("handwheel_rad" in ins or "afs_correction_rad" in ins):
            problems.append(("inputs", "road_wheel_rad holds the handwheel and the AFS correction; map either it "
                                       "or handwheel_rad and afs_correction_rad"))
    return (problems, None) if problems else ([], parts)


class FmuPlantSpec(NamedTuple):
    """A checked plant FMU (picklable)."""

    path: str
    guid: str
    model_identifier: str
    inputs: tuple
    outputs: tuple
    parameters: tuple
    run_parameters: tuple
    notes: tuple = ()

    @property
    def label(self) -> str:
        from pathlib import Path

        return f"plant FMU {Path(self.path).name}"


def plant_spec_from_config(plant_cfg):
    """The spec of a validated ``plant:`` config (None: the built-in plant); the FMU is checked again."""
    if plant_cfg is None or plant_cfg.type == "builtin":
        return None
    problems, parts = check_plant_fmu(plant_cfg.fmu)
    if problems:
        raise ControllerError("; ".join(f"plant.fmu.{k}: {m}" for k, m in problems))
    return FmuPlantSpec(**parts)


class _CompiledIvdc:
    """The compiled IVDC's kernel per run, stepped from Python (the plant is an FMU)."""

    def __init__(self, controller_params, runs, n):
        self.rec = ivdc.record(controller_params, n).view(np.ndarray)
        self.rho_chi = np.ascontiguousarray(controller_params.rho_chi, float)
        self.rho_values = np.ascontiguousarray(controller_params.rho_values, float)
        self.mem = np.zeros((n, ivdc.N_MEMORY))
        self.out = np.zeros((n, ivdc.N_OUTPUTS))
        self.afs_acts = np.asarray(runs["actuate_afs"], bool)
        self.dyc_acts = np.asarray(runs["actuate_dyc"], bool)

    def step(self, m: Measurements, period_s: float):
        for i in range(len(self.mem)):
            self.mem[i, ivdc.M_CORRECTION_PREV] = m.afs_angle_rad[i]
            ivdc.controller_step(self.mem[i], m.handwheel_rad[i], m.yaw_rate_rad_s[i], m.ay_mps2[i], m.vx_mps[i],
                                 period_s, self.rec[i], self.rho_chi, self.rho_values, self.out[i],
                                 bool(self.afs_acts[i]), True, bool(self.dyc_acts[i]), True)


def simulate_fmu_plant(vehicle, controller, batch, settings, progress=None, record=None, skip=None) -> Response:
    """:func:`ivdc_bench.sim.simulate.simulate` with the plant FMU ``settings.plant`` (module
    docstring; ``record`` and ``skip`` as there). Every output the plant gives is checked when
    read (:func:`ivdc_bench.sim.outcomes.envelope_problem`); how a run ends is
    :mod:`ivdc_bench.sim.outcomes`'."""
    from .simulate import acting_runs

    spec: FmuPlantSpec = settings.plant
    if batch.path_following is not None:
        raise ControllerError("a plant FMU runs open-loop maneuvers only (no closed-loop path driver)")
    n = len(batch.labels)
    dt, n_steps, every, ctrl_every, n_out = step_counts(batch.t_end_s, settings)
    plant = veh.record(vehicle, n, dt).view(np.ndarray)
    lag, brake_max, radius, ratio = (np.array(plant[f], float) for f in ("brake_lag_factor", "brake_max_torque_nm",
                                                                        "wheel_radius_m", "steering_ratio"))
    coast = np.isnan(np.asarray(batch.target_speed_mps, float))
    act_afs = np.asarray(batch.actuate_afs, float)
    act_dyc = np.asarray(batch.actuate_dyc, float)
    skip = np.zeros(n, bool) if skip is None else np.asarray(skip, bool)
    out = np.zeros((n, ivdc.N_OUTPUTS))
    if record is None:
        rec = np.full((N_RECORDED, n, n_out), np.nan)
    else:
        rec = record
        rec[...] = np.nan
    n_valid = np.full(n, n_out, np.int64)
    outcome = np.zeros(n, np.int64)
    event_t = np.full(n, np.nan)
    alive = ~skip
    states = oc.RunStates(alive, outcome, event_t, n_valid)
    failures = [None] * n
    max_step = settings.afs_max_rate_rad_s * dt
    spin_heading = math.nan if settings.spin_heading_rad is None else settings.spin_heading_rad
    external, acting = None, np.flatnonzero(acting_runs(batch) & ~skip)
    if settings.external_controller is not None:
        who = settings.external_controller.label
        out[:, ivdc.O_R_DES] = np.nan                  # a run without the controller has no target
        if acting.size:
            external = oc.start_controller(settings.external_controller, acting, dt * ctrl_every, states, failures)
    else:
        compiled = _CompiledIvdc(controller, {"actuate_afs": act_afs, "actuate_dyc": act_dyc}, n)
    plant_fails = lambda i, k, text, code=oc.CODE_PLANT_ERROR, n_ok=None: states.end(   # noqa: E731
        i, code, k * dt, k // every + 1 if n_ok is None else n_ok, failures, oc.Failure(spec.label, text))

    fmu = FmuInstances(spec.path, spec.guid, spec.model_identifier, spec.parameters, spec.label)
    try:
        started = fmu.start_runs(n, [[(c.reference, v / c.scale) for c, v in
                                      ((c, _run_value(c.signal, batch, i)) for c in spec.run_parameters)]
                                     for i in range(n)], which=alive.copy())
        for i, evidence in started:
            plant_fails(i, 0, evidence)
        out_refs = [c.reference for c in spec.outputs]
        in_refs = [c.reference for c in spec.inputs]
        reader = _Reader(spec)
        y = np.full((n, len(PLANT_OUTPUTS)), np.nan)
        for i in np.flatnonzero(alive):
            try:
                problem = reader.store(fmu.get_real(i, out_refs), i, y)
            except FmuCallError as exc:
                fmu.fail(i, exc)
                plant_fails(i, 0, str(exc))
                continue
            if problem is not None:
                plant_fails(i, 0, problem + " at the start", oc.CODE_INVALID_SIGNAL)
        pos = _Positions(y, n)
        heading0 = pos.heading().copy()
        correction = np.zeros(n)
        brake = np.zeros((n, 4))
        x = np.zeros(veh.N_STATES)
        der = np.full(veh.N_DERIVED, np.nan)
        chunk = max(1, 2000 // max(n, 1)) * 100
        for k0 in range(0, n_steps + 1, chunk):
            k1 = min(n_steps + 1, k0 + chunk)
            table = handwheel_table(batch.handwheel, k0, k1, dt, n)
            for k in range(k0, k1):
                hw = table[k - k0]
                sig = _Signals(y, pos, vehicle)
                if k % ctrl_every == 0:
                    m = Measurements(k * dt, hw.copy(), sig.get("yaw_rate_rad_s"), sig.get("ay_sensor_mps2"),
                                     sig.get("vx_mps"), sig.wheel_speeds(), correction.copy())
                    if external is None and settings.external_controller is None:
                        compiled.step(m, dt * ctrl_every)
                        out[:] = compiled.out
                    elif external is not None and alive[acting].any():
                        oc.controller_period(external, who, acting, _subset(m, acting), k * dt, k // every + 1,
                                             states, failures, out)
                vx_all, omega_all = sig.get("vx_mps"), sig.wheel_speeds().mean(axis=1)
                for i in np.flatnonzero(alive):
                    correction[i] = afs_actuator(correction[i], out[i, ivdc.O_AFS] * act_afs[i], max_step,
                                                 settings.afs_max_angle_rad)
                    for w in range(4):
                        brake[i, w] = brake_actuator(brake[i, w], out[i, ivdc.O_BRAKE + w] * act_dyc[i],
                                                     lag[i], brake_max[i])
                    # coasting (nan target) needs no call: the driver's torque is then 0
                    drive = 0.0 if coast[i] else drive_torque(vx_all[i], batch.target_speed_mps[i], omega_all[i],
                                                               radius[i], plant[i])
                    delta = road_wheel_angle(hw[i], ratio[i], correction[i])
                    if k % every == 0:
                        sig.state(i, x, der)
                        loop.record_step(rec, i, k // every, hw[i], delta, correction[i], x, out[i], der, brake[i],
                                         drive)
                    if k == n_steps:
                        continue
                    u = {"road_wheel_rad": delta, "handwheel_rad": hw[i], "afs_correction_rad": correction[i],
                         "drive_torque_nm": drive, **{f"brake_{w}_nm": brake[i, j] for j, w in enumerate(WHEELS)}}
                    try:
                        fmu.set_real(i, in_refs, [u[c.signal] / c.scale for c in spec.inputs])
                        fmu.do_step(i, k * dt, dt)
                        problem = reader.store(fmu.get_real(i, out_refs), i, y)
                    except FmuCallError as exc:      # a plant failing at a step is that run's outcome
                        fmu.fail(i, exc)
                        plant_fails(i, k, str(exc))
                        continue
                    if problem is not None:
                        plant_fails(i, k, problem, oc.CODE_INVALID_SIGNAL)
                        continue
                    pos.advance(i, y, dt)
                    code, event, stop = oc.motion_outcome(outcome[i], -1, abs(_side_slip(y, i)),
                                                          abs(pos.xy[i, 2] - heading0[i]),
                                                          settings.spin_side_slip_rad, spin_heading,
                                                          settings.abort_side_slip_rad)
                    if event:
                        outcome[i], event_t[i] = code, k * dt
                    if stop:
                        alive[i] = False
                        n_valid[i] = k // every + 1
            if progress is not None:
                progress(min(k1, n_steps) / n_steps if n_steps else 1.0)
            if not alive.any():
                break
    finally:
        fmu.close()
        if external is not None and callable(getattr(external, "close", None)):
            external.close()
    signals = {"time_s": np.arange(n_out) * every * dt}
    for s, name in enumerate(NAMES[1:]):
        signals[name] = rec[s]
    return Response(signals, n_valid, tuple(OUTCOMES[c] for c in outcome), event_t, tuple(batch.labels),
                    tuple(failures))


def _subset(m: Measurements, rows) -> Measurements:
    """The measurements of the runs ``rows`` (indices)."""
    return Measurements(m.time_s, *(v[rows] for v in m[1:]))


def _run_value(name, batch, i):
    return float(batch.initial_speed_mps[i]) if name == "initial_speed_mps" else float(batch.mu[i])


_COL = {name: k for k, name in enumerate(PLANT_OUTPUTS)}


class _Reader:
    """Stores the plant's outputs (SI) as read after a step, each checked on the way in: a value
    that is not finite or leaves its physical envelope is named (outputs the FMU does not give
    are not read; the bench's defaults stand in for them)."""

    def __init__(self, spec):
        self.channels = [(c.scale, _COL[c.signal], oc.ENVELOPES[c.signal], c) for c in spec.outputs]

    def store(self, values, i, y):
        """Write run ``i``'s ``values`` into ``y``; None, or the evidence of the first bad one."""
        for (scale, col, bound, c), v in zip(self.channels, values):
            si = scale * v
            y[i, col] = si
            if not abs(si) <= bound:
                return oc.envelope_problem("plant output", c.signal, si, c.variable)
        return None


def _side_slip(y, i) -> float:
    """Run ``i``'s body side slip [rad]: the plant's, else atan(v_y / v_x)."""
    beta = y[i, _COL["side_slip_rad"]]
    if not math.isnan(beta):
        return beta
    vy = y[i, _COL["vy_mps"]]
    return math.atan2(0.0 if math.isnan(vy) else vy, y[i, _COL["vx_mps"]])


class _Positions:
    """Position and heading: the FMU's when it gives them, else integrated by the bench."""

    def __init__(self, y, n):
        self.own = {k: np.isnan(y[:, _COL[k]]).all() for k in ("x_m", "y_m", "heading_rad")}
        self.xy = np.zeros((n, 3))       # x, y, heading
        for j, k in enumerate(("x_m", "y_m", "heading_rad")):
            if not self.own[k]:
                self.xy[:, j] = y[:, _COL[k]]

    def heading(self):
        return self.xy[:, 2]

    def advance(self, i, y, dt):
        vx, vy, r = y[i, _COL["vx_mps"]], y[i, _COL["vy_mps"]], y[i, _COL["yaw_rate_rad_s"]]
        vy = 0.0 if math.isnan(vy) else vy
        psi = self.xy[i, 2]
        own_x, own_y, own_psi = self.own["x_m"], self.own["y_m"], self.own["heading_rad"]
        self.xy[i, 0] = self.xy[i, 0] + dt * (vx * math.cos(psi) - vy * math.sin(psi)) if own_x else y[i, _COL["x_m"]]
        self.xy[i, 1] = self.xy[i, 1] + dt * (vx * math.sin(psi) + vy * math.cos(psi)) if own_y else y[i, _COL["y_m"]]
        self.xy[i, 2] = psi + dt * r if own_psi else y[i, _COL["heading_rad"]]


class _Signals:
    """The plant's signals at the current step, with the defaults of the module docstring."""

    def __init__(self, y, pos, vehicle):
        self.y, self.pos, self.radius = y, pos, np.broadcast_to(np.asarray(vehicle.wheel_radius_m, float), (len(y),))

    def get(self, name):
        v = self.y[:, _COL[name]].copy()
        if name == "ay_sensor_mps2":
            v = np.where(np.isnan(v), self.y[:, _COL["ay_mps2"]], v)
        if name == "vy_mps":
            v = np.where(np.isnan(v), 0.0, v)
        return v

    def wheel_speeds(self):
        w = self.y[:, [_COL[f"wheel_speed_{w}_rad_s"] for w in WHEELS]]
        rolling = (self.y[:, _COL["vx_mps"]] / self.radius)[:, None]
        return np.where(np.isnan(w), rolling, w)

    def state(self, i, x, der):
        """Run ``i``'s signals in the layout of the built-in plant's state and derived outputs
        (what :func:`ivdc_bench.sim.loop.record_step` records)."""
        y = self.y[i]
        vx, vy = y[_COL["vx_mps"]], self.get("vy_mps")[i]
        x[:] = np.nan
        x[veh.VX], x[veh.VY], x[veh.R] = vx, vy, y[_COL["yaw_rate_rad_s"]]
        roll = y[_COL["roll_rad"]]
        x[veh.PHI] = 0.0 if math.isnan(roll) else roll      # no roll given: no roll correction (S7.11.3)
        x[veh.X], x[veh.Y], x[veh.PSI] = self.pos.xy[i]
        x[veh.W_FL:veh.W_RR + 1] = self.wheel_speeds()[i]
        der[:] = np.nan
        der[veh.D_AY] = y[_COL["ay_mps2"]]
        der[veh.D_AY_SENSOR] = self.get("ay_sensor_mps2")[i]
        beta = y[_COL["side_slip_rad"]]
        der[veh.D_BETA] = math.atan2(vy, vx) if math.isnan(beta) else beta
