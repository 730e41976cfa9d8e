"""A controller FMU (FMI 2.0 co-simulation, through FMPy) behind the controller interface.

Selected in YAML::

    controller:
      type: fmu
      fmu:
        path: build/esc.fmu                 # relative to the working directory
        inputs:                             # interface signal -> the FMU's input variable
          handwheel_rad: {variable: steer_sw, unit: deg}
          yaw_rate_rad_s: {variable: yaw_rate, unit: deg/s}
          ay_mps2: {variable: ay, unit: g}
          vx_mps: {variable: v, unit: km/h}
        outputs:                            # interface signal -> the FMU's output variable
          afs_correction_rad: {variable: delta_afs, unit: deg, sign: -1}
          brake_lf_nm: {variable: t_fl}
        parameters: {k_p: 2.0}              # start values of the FMU's parameters

The mapping is checked against the FMU's ``modelDescription.xml`` when the config is
validated (:func:`check_fmu`): an FMU that is not FMI 2.0 co-simulation, a variable that does
not exist (with the closest name), an input that is not an input (causality), an output that
is not an output, a parameter that is not a parameter, a variable that is not Real, a unit the
bench does not know or one that contradicts the unit the FMU declares are config problems
(exit 2, nothing is run). A signal not mapped is not sent (inputs) or zero (outputs). Units:
:data:`UNITS`; ``sign: -1`` flips a signal whose FMU convention is not ISO 8855's.

Each run of a batch is one instance of the FMU, stepped every ECU period
(``doStep(t, period)``: inputs at t, outputs read after the step). An instance that fails at a
step (an FMI error status, an exception in it) ends its run with the outcome
``controller-error``; the other runs go on.
"""

from __future__ import annotations

import difflib
import math
import shutil
import tempfile
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .interface import INPUTS, OUTPUTS, WHEELS, Commands, Measurements

G_MPS2 = 9.80665

#: Units a mapping may name: unit -> (the SI unit of its quantity, SI value of one unit).
UNITS = {
    "rad": ("rad", 1.0), "deg": ("rad", math.pi / 180.0),
    "rad/s": ("rad/s", 1.0), "deg/s": ("rad/s", math.pi / 180.0), "rpm": ("rad/s", 2.0 * math.pi / 60.0),
    "m/s2": ("m/s2", 1.0), "m/s^2": ("m/s2", 1.0), "g": ("m/s2", G_MPS2),
    "m/s": ("m/s", 1.0), "km/h": ("m/s", 1.0 / 3.6),
    "N.m": ("N.m", 1.0), "N*m": ("N.m", 1.0), "Nm": ("N.m", 1.0), "N m": ("N.m", 1.0), "kN.m": ("N.m", 1e3),
    "m": ("m", 1.0), "N": ("N", 1.0), "1": ("1", 1.0),
}


def si_unit(signal: str) -> str:
    """The SI unit (a key of :data:`UNITS`) of an interface or plant signal, from its name's suffix."""
    for suffix, unit in (("_rad_s", "rad/s"), ("_mps2", "m/s2"), ("_mps", "m/s"), ("_nm", "N.m"), ("_rad", "rad"),
                         ("_m", "m"), ("_n", "N")):  # the longest suffix of a unit first
        if signal.endswith(suffix):
            return unit
    return "1"


class Channel(NamedTuple):
    """One mapped signal: the interface's ``signal``, the FMU's ``variable`` and its value
    reference, and ``scale``: SI value = ``scale`` x FMU value (the unit's factor times the sign)."""

    signal: str
    variable: str
    reference: int
    scale: float


def _fmu_unit(v):
    unit = getattr(v, "unit", None)
    if not unit and getattr(v, "declaredType", None) is not None:
        unit = getattr(v.declaredType, "unit", None)
    return unit or None


def _model_description(path: Path):
    from fmpy import read_model_description

    return read_model_description(str(path), validate=False)


def check_fmu(cfg: dict, interface_inputs=INPUTS, interface_outputs=OUTPUTS, what: str = "controller",
              need_co_simulation: bool = True, run_parameter_names: tuple = ()):
    """Check a mapping ``cfg`` (the ``fmu:`` mapping of the YAML) against its FMU.

    Returns ``(problems, spec_parts)``: ``problems`` a list of ``(key, message)``; when empty,
    ``spec_parts`` holds the absolute path, the model description and the resolved channels
    (``inputs``, ``outputs``: :class:`Channel` tuples; ``parameters``: ``(reference, value)``).
    """
    problems = []
    keys = {"path", "inputs", "outputs", "parameters"} | ({"run_parameters"} if run_parameter_names else set())
    for k in sorted(set(cfg) - keys):
        problems.append((k, f"unknown key (expected {', '.join(sorted(keys))})"))
    path_s = cfg.get("path")
    if not isinstance(path_s, str) or not path_s:
        return problems + [("path", "the FMU file is required (a path relative to the working directory)")], None
    path = Path(path_s)
    if not path.is_file():
        return problems + [("path", f"no FMU file {path_s} (relative to the working directory {Path.cwd()})")], None
    try:
        md = _model_description(path)
    except ImportError:
        return problems + [("path", "FMU support needs FMPy: pip install \".[fmi]\"")], None
    except Exception as exc:  # noqa: BLE001 - any unreadable FMU is this problem
        return problems + [("path", f"not a readable FMU: {type(exc).__name__}: {' '.join(str(exc).split())[:160]}")], \
            None
    if md.fmiVersion != "2.0":
        return problems + [("path", f"FMI {md.fmiVersion} FMU; the bench runs FMI 2.0")], None
    if need_co_simulation and md.coSimulation is None:
        return problems + [("path", f"{path.name} is not a co-simulation FMU (model exchange only); the {what} "
                                    "needs FMI 2.0 co-simulation")], None
    variables = {v.name: v for v in md.modelVariables}

    def resolve(section, signal, entry, causalities):
        key = f"{section}.{signal}"
        if not isinstance(entry, dict) or not isinstance(entry.get("variable"), str):
            problems.append((key, "must be a mapping {variable: NAME, unit: UNIT, sign: 1 | -1}"))
            return None
        extra = sorted(set(entry) - {"variable", "unit", "sign"})
        if extra:
            problems.append((f"{key}.{extra[0]}", "unknown key (expected variable, unit, sign)"))
        name = entry["variable"]
        v = variables.get(name)
        if v is None:
            close = difflib.get_close_matches(name, list(variables), n=1)
            problems.append((f"{key}.variable", f"no variable {name!r} in {path.name}"
                             + (f" (did you mean {close[0]!r}?)" if close else "")))
            return None
        if v.causality not in causalities:
            problems.append((f"{key}.variable", f"{name!r} has causality {v.causality!r}; a {what}'s "
                             f"{section[:-1].replace('_', ' ')} must be {' or '.join(causalities)}"))
            return None
        if v.type != "Real":
            problems.append((f"{key}.variable", f"{name!r} is {v.type}; the bench exchanges Real variables"))
            return None
        sign = entry.get("sign", 1)
        if sign not in (1, -1) or isinstance(sign, bool):
            problems.append((f"{key}.sign", f"must be 1 or -1 (got {sign!r})"))
            return None
        declared, given = _fmu_unit(v), entry.get("unit")
        unit = given if given is not None else (declared or si_unit(signal))
        if unit not in UNITS:
            problems.append((f"{key}.unit", f"unknown unit {unit!r} (known: {', '.join(UNITS)})"))
            return None
        if declared is not None and declared in UNITS and UNITS[declared] != UNITS[unit]:
            problems.append((f"{key}.unit", f"unit mismatch: the mapping says {unit!r}, {path.name} declares "
                             f"{declared!r} for {name!r}"))
            return None
        if UNITS[unit][0] != si_unit(signal):
            problems.append((f"{key}.unit", f"unit mismatch: {signal} is in {si_unit(signal)}, {unit!r} is not"))
            return None
        return Channel(signal, name, v.valueReference, sign * UNITS[unit][1])

    channels = {}
    sections = [("inputs", interface_inputs, ("input",)), ("outputs", interface_outputs, ("output",))]
    if run_parameter_names:
        sections.append(("run_parameters", run_parameter_names, ("parameter",)))
    for section, allowed, causalities in sections:
        mapping = cfg.get(section) or {}
        if not isinstance(mapping, dict):
            problems.append((section, "must be a mapping of signals to FMU variables"))
            mapping = {}
        out = []
        for signal, entry in mapping.items():
            if signal not in allowed:
                close = difflib.get_close_matches(str(signal), allowed, n=1)
                problems.append((f"{section}.{signal}", f"not a signal of the {what} interface"
                                 + (f" (did you mean {close[0]!r}?)" if close else f" (one of {', '.join(allowed)})")))
                continue
            ch = resolve(section, signal, entry, causalities)
            if ch is not None:
                out.append(ch)
        channels[section] = tuple(out)
    if not channels["outputs"]:
        problems.append(("outputs", f"maps no output of {path.name}: the {what} would do nothing"))
    params = []
    for name, value in (cfg.get("parameters") or {}).items():
        v = variables.get(name)
        if v is None:
            close = difflib.get_close_matches(str(name), list(variables), n=1)
            problems.append((f"parameters.{name}", f"no variable {name!r} in {path.name}"
                             + (f" (did you mean {close[0]!r}?)" if close else "")))
        elif v.causality != "parameter":
            problems.append((f"parameters.{name}", f"{name!r} has causality {v.causality!r}, not parameter"))
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            problems.append((f"parameters.{name}", f"must be a number (got {value!r})"))
        else:
            params.append((v.valueReference, float(value)))
    if problems:
        return problems, None
    parts = {"path": str(path.resolve()), "guid": md.guid, "model_identifier": md.coSimulation.modelIdentifier
             if md.coSimulation is not None else None, "inputs": channels["inputs"],
             "outputs": channels["outputs"], "parameters": tuple(params)}
    if run_parameter_names:
        parts["run_parameters"] = channels["run_parameters"]
    return [], parts


class FmuControllerSpec(NamedTuple):
    """A checked controller FMU (picklable: each worker process extracts and instantiates its own)."""

    path: str
    guid: str
    model_identifier: str
    inputs: tuple
    outputs: tuple
    parameters: tuple

    @property
    def label(self) -> str:
        return f"FMU {Path(self.path).name}"

    def make(self):
        return FmuController(self)


def fmu_spec_from_config(cfg: dict) -> FmuControllerSpec:
    """The spec of a validated ``fmu:`` mapping (checked again: the FMU may have changed)."""
    from ..errors import ControllerError

    problems, parts = check_fmu(cfg)
    if problems:
        raise ControllerError("; ".join(f"controller.fmu.{k}: {m}" for k, m in problems))
    return FmuControllerSpec(**parts)


class FmuInstances:
    """``n`` instances of one co-simulation FMU, extracted once (FMPy's ``FMU2Slave``)."""

    def __init__(self, path: str, guid: str, model_identifier: str, parameters: tuple, label: str):
        from fmpy import extract

        self.label = label
        self._dir = extract(path, unzipdir=tempfile.mkdtemp(prefix="ivdc-fmu-"))
        self._guid, self._mid, self._parameters = guid, model_identifier, parameters
        self.slaves = []
        self.failed = np.zeros(0, bool)
        self.messages = []

    def start(self, n: int, start_time_s: float = 0.0):
        self.start_runs(n, [()] * n, start_time_s)

    def start_runs(self, n: int, run_parameters, start_time_s: float = 0.0):
        """``n`` fresh instances; instance ``i`` gets the shared parameters, then
        ``run_parameters[i]`` (``(reference, value)`` pairs), before its initialization."""
        from fmpy.fmi2 import FMU2Slave

        self.close_instances()
        self.failed = np.zeros(n, bool)
        self.messages = [None] * n
        for i in range(n):
            s = FMU2Slave(guid=self._guid, unzipDirectory=self._dir, modelIdentifier=self._mid,
                          instanceName=f"run{i}")
            s.instantiate()
            s.setupExperiment(startTime=start_time_s)
            values = list(self._parameters) + list(run_parameters[i])
            if values:
                s.setReal([r for r, _ in values], [v for _, v in values])
            s.enterInitializationMode()
            s.exitInitializationMode()
            self.slaves.append(s)

    def fail(self, i: int, exc: Exception):
        self.failed[i] = True
        self.messages[i] = f"{type(exc).__name__}: {exc}"
        try:
            self.slaves[i].terminate()
        except Exception:  # noqa: BLE001 - an instance that failed may not terminate cleanly
            pass

    def close_instances(self):
        for i, s in enumerate(self.slaves):
            try:
                if not self.failed[i]:
                    s.terminate()
                s.freeInstance()
            except Exception:  # noqa: BLE001 - best effort at the end of a simulation
                pass
        self.slaves = []

    def close(self):
        self.close_instances()
        shutil.rmtree(self._dir, ignore_errors=True)


class FmuController:
    """The controller interface on a co-simulation FMU, one instance per run."""

    def __init__(self, spec: FmuControllerSpec):
        self.spec = spec
        self._fmu = FmuInstances(spec.path, spec.guid, spec.model_identifier, spec.parameters, spec.label)
        self._in_refs = [c.reference for c in spec.inputs]
        self._out_refs = [c.reference for c in spec.outputs]

    def reset(self, n_runs: int, period_s: float) -> None:
        self.n, self.period_s = n_runs, float(period_s)
        self._fmu.start(n_runs)
        self._afs = np.zeros(n_runs)
        self._brake = np.zeros((n_runs, 4))
        self._r_des = np.full(n_runs, np.nan) if any(c.signal == "yaw_rate_des_rad_s" for c in self.spec.outputs) \
            else None

    def step(self, m: Measurements) -> Commands:
        ins = np.stack([m.signal(c.signal) / c.scale for c in self.spec.inputs], axis=1) if self.spec.inputs \
            else np.zeros((self.n, 0))
        fmu = self._fmu
        for i in range(self.n):
            if fmu.failed[i]:
                continue
            s = fmu.slaves[i]
            try:
                if self._in_refs:
                    s.setReal(self._in_refs, [float(v) for v in ins[i]])
                s.doStep(currentCommunicationPoint=m.time_s, communicationStepSize=self.period_s)
                values = s.getReal(self._out_refs)
            except Exception as exc:  # noqa: BLE001 - an FMU failing at a step is that run's outcome
                fmu.fail(i, exc)
                continue
            for c, v in zip(self.spec.outputs, values):
                si = c.scale * v
                if c.signal == "afs_correction_rad":
                    self._afs[i] = si
                elif c.signal == "yaw_rate_des_rad_s":
                    self._r_des[i] = si
                else:
                    self._brake[i, WHEELS.index(c.signal[len("brake_"):-len("_nm")])] = si
        return Commands(self._afs.copy(), self._brake.copy(),
                        None if self._r_des is None else self._r_des.copy(), fmu.failed.copy())

    def close(self):
        self._fmu.close()
