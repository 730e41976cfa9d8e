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
(``doStep(t, period)``: inputs at t, outputs read after the step), in the runs where the
controller acts only. An instance that fails at a step (an FMI error status, an exception in
it) ends its run with the outcome ``controller-error``, naming the FMI function, its status and
the FMU's last log lines (its warning and error log categories are enabled, never printed);
the other runs go on. A crash or a hang is contained (:mod:`ivdc_bench.sim.contained`). The FMU
must hold the binary FMPy loads on this machine (checked at validation, :func:`platform_problem`).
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
    "N-m": ("N.m", 1.0), "1/s": ("rad/s", 1.0),
}
#: Spellings of :data:`UNITS` that are another tool's: accepted, and said so (a note of validate and run).
UNIT_ALIASES = {"N-m": "N.m (CarSim's spelling)", "1/s": "rad/s (FMI's base-unit spelling: the radian is 1)"}

#: An FMI ``BaseUnit``'s exponents (kg, m, s, rad) -> the SI unit of :data:`UNITS` it is.
_BASE_UNITS = {(0, 0, 0, 1): "rad", (0, 0, 0, 0): "1", (0, 0, -1, 1): "rad/s", (0, 0, -1, 0): "rad/s",
               (0, 1, -2, 0): "m/s2", (0, 1, -1, 0): "m/s", (1, 2, -2, 0): "N.m", (1, 2, -2, 1): "N.m",
               (0, 1, 0, 0): "m", (1, 1, -2, 0): "N"}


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


def _declared_units(md) -> dict:
    """The FMU's own unit definitions: name -> ``(SI unit of UNITS, SI value of one unit)`` for
    those of a quantity the bench exchanges (``UnitDefinitions``' ``BaseUnit``, no offset)."""
    out = {}
    for u in getattr(md, "unitDefinitions", None) or []:
        b = getattr(u, "baseUnit", None)
        if b is None or not u.name or getattr(b, "offset", 0.0):
            continue
        if any(getattr(b, k, 0) for k in ("A", "K", "mol", "cd")):
            continue
        si = _BASE_UNITS.get((b.kg, b.m, b.s, b.rad))
        if si is not None:
            out[u.name] = (si, float(b.factor))
    return out


def platform_problem(path: Path, model_identifier: str):
    """None when the FMU has the binary FMPy loads on this machine
    (``binaries/<platform>/<model identifier><extension>``), else what is missing."""
    import zipfile

    import fmpy

    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
    except (OSError, zipfile.BadZipFile) as exc:
        return f"not a readable FMU: {exc}"
    wanted = f"binaries/{fmpy.platform}/{model_identifier}{fmpy.sharedLibraryExtension}"
    if wanted in names:
        return None
    has = fmpy.supported_platforms(str(path))
    if fmpy.platform in has:
        return f"{path.name} has no {wanted} (its {fmpy.platform} binaries are named for another model identifier)"
    listed = ", ".join("c-code (sources only: compile it for this machine)" if p == "c-code" else p for p in has)
    return f"{path.name} has no {fmpy.platform} binary (it has: {listed or 'none'})"


def check_fmu(cfg: dict, interface_inputs=INPUTS, interface_outputs=OUTPUTS, what: str = "controller",
              need_co_simulation: bool = True, run_parameter_names: tuple = ()):
    """Check a mapping ``cfg`` (the ``fmu:`` mapping of the YAML) against its FMU.

    Returns ``(problems, spec_parts)``: ``problems`` a list of ``(key, message)``; when empty,
    ``spec_parts`` holds the absolute path, the model description and the resolved channels
    (``inputs``, ``outputs``: :class:`Channel` tuples; ``parameters``: ``(reference, value)``),
    and ``notes``: ``(key, text)`` of what was read in another tool's spelling (:data:`UNIT_ALIASES`)
    or from the FMU's own unit definitions.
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
    if md.coSimulation is not None:
        missing = platform_problem(path, md.coSimulation.modelIdentifier)
        if missing:
            return problems + [("path", missing)], None
    variables = {v.name: v for v in md.modelVariables}
    own_units = _declared_units(md)
    notes = []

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
        known = {**own_units, **UNITS}     # the bench's names first: a definition may not redefine deg
        if declared is not None and declared not in known:
            problems.append((f"{key}.unit", f"{path.name} declares the unit {declared!r} for {name!r}, which the bench "
                             f"does not know and the FMU does not define (known: {', '.join(UNITS)})"))
            return None
        unit = given if given is not None else (declared or si_unit(signal))
        table = UNITS if given is not None else known     # no unit mapped: the FMU's declared one
        if unit not in table:
            problems.append((f"{key}.unit", f"unknown unit {unit!r} (known: {', '.join(UNITS)})"))
            return None
        if declared is not None and known[declared] != table[unit]:
            problems.append((f"{key}.unit", f"unit mismatch: the mapping says {unit!r}, {path.name} declares "
                             f"{declared!r} for {name!r}"
                             + (f" (= {known[declared][1]:g} {known[declared][0]})"
                                if declared not in UNITS or declared in UNIT_ALIASES else "")))
            return None
        if table[unit][0] != si_unit(signal):
            problems.append((f"{key}.unit", f"unit mismatch: {signal} is in {si_unit(signal)}, {unit!r} is not"))
            return None
        for u in sorted({declared, unit} & set(UNIT_ALIASES)):
            notes.append((f"{key}.unit", f"{path.name}'s {name!r}: {u!r} read as {UNIT_ALIASES[u]}"))
        if declared is not None and declared not in UNITS:
            notes.append((f"{key}.unit", f"{path.name}'s {name!r}: {declared!r} read from its unit definition as "
                          f"{known[declared][1]:g} {known[declared][0]}"))
        return Channel(signal, name, v.valueReference, sign * table[unit][1])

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
             "outputs": channels["outputs"], "parameters": tuple(params), "notes": tuple(notes)}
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
    notes: tuple = ()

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


def config_notes(cfg) -> list:
    """The notes on a validated bench config's FMUs (``"plant.fmu.inputs.brake_lf_nm.unit: ..."``):
    what was read in another tool's spelling or from the FMU's own unit definitions."""
    out = []
    c = cfg.controller
    if c.enabled and c.type == "fmu" and c.fmu is not None:
        out += [f"controller.fmu.{k}: {m}" for k, m in (check_fmu(c.fmu)[1] or {}).get("notes", ())]
    if cfg.plant.type == "fmu" and cfg.plant.fmu is not None:
        from ..sim.fmu_plant import check_plant_fmu

        out += [f"plant.fmu.{k}: {m}" for k, m in (check_plant_fmu(cfg.plant.fmu)[1] or {}).get("notes", ())]
    return out


#: The FMI functions a call into an FMU is (the code the watchdog of ivdc_bench.sim.contained reads).
FMI_FUNCTIONS = ("fmi2Instantiate", "fmi2EnterInitializationMode", "fmi2SetReal", "fmi2DoStep", "fmi2GetReal",
                 "fmi2Terminate", "fmi2FreeInstance")
F_INSTANTIATE, F_INITIALIZE, F_SET_REAL, F_DO_STEP, F_GET_REAL, F_TERMINATE, F_FREE = range(len(FMI_FUNCTIONS))
#: Which FMU a call is into (the watchdog's code).
COMPONENT_PLANT, COMPONENT_CONTROLLER = 0, 1
#: How many of an instance's last log lines are kept as evidence.
LOG_LINES = 3
_STATUS = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")


class FmuCallError(Exception):
    """A call into an FMU instance failed (an FMI status above warning, or an exception of FMPy)."""


class FmuInstances:
    """``n`` instances of one co-simulation FMU, extracted once (FMPy's ``FMU2Slave``).

    Every call into an instance goes through :meth:`set_real`, :meth:`do_step`, :meth:`get_real`
    (and the start and end here): each tells the watchdog of the worker process it runs in which
    function of which run it is in (:mod:`ivdc_bench.sim.contained`: a crash or a hang is then
    named), and a failure is an :class:`FmuCallError` whose text is the evidence: the FMI function
    and its status, and the instance's last log lines. The FMU's log messages are kept per
    instance (the last :data:`LOG_LINES`), never printed."""

    def __init__(self, path: str, guid: str, model_identifier: str, parameters: tuple, label: str,
                 component: int = COMPONENT_PLANT):
        from fmpy import extract

        from ..sim import contained

        self.label = label
        self._dir = extract(path, unzipdir=tempfile.mkdtemp(prefix="ivdc-fmu-", dir=contained.scratch_dir()))
        self._guid, self._mid, self._parameters = guid, model_identifier, parameters
        self._component = component
        self._watch = contained.watch()
        self.slaves = []
        self.failed = np.zeros(0, bool)
        self.messages = []
        self.logs = []
        self.batch_runs = None       # instance -> run of the batch (None: the same index)
        self._callbacks = None
        self._error_categories = _error_log_categories(self._dir)

    def _logger_callbacks(self):
        """FMI callbacks whose logger keeps each instance's messages (FMPy's default prints them)."""
        from ctypes import byref

        from fmpy.fmi2 import (
            calloc,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
            free,
        )

        def log(_env, instance, status, _category, message):
            try:
                i = int(instance.decode().rsplit("run", 1)[1])
                text = " ".join(message.decode("utf-8", "replace").split())
                label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
            except Exception:  # noqa: BLE001 - a log line the bench cannot read is dropped
                return
            if 0 <= i < len(self.logs):
                self.logs[i].append(f"[{label}] {text}")
                del self.logs[i][:-LOG_LINES]
            if self._watch is not None:
                self._watch.log(self._component, self._run(i), f"[{label}] {text}")

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy  # formats the variadic message in C

            addLoggerProxy(byref(cb))
        except Exception:  # noqa: BLE001 - without the proxy the unformatted message is logged
            pass
        return cb

    def _run(self, i: int) -> int:
        return int(i if self.batch_runs is None else self.batch_runs[i])

    def _enter(self, i, function, t=None):
        if self._watch is not None:
            self._watch.enter(self._component, function, self._run(i), t)

    def _leave(self):
        if self._watch is not None:
            self._watch.leave()

    def _error(self, i: int, function: int, exc: Exception) -> FmuCallError:
        status = getattr(exc, "status", None)
        if status is not None and 0 <= status < len(_STATUS):
            what = f"{FMI_FUNCTIONS[function]} returned {_STATUS[status]}"
        else:
            what = f"{FMI_FUNCTIONS[function]} failed: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
        return FmuCallError(what + log_tail(self.logs[i] if i < len(self.logs) else ()))

    def start(self, n: int, start_time_s: float = 0.0):
        return self.start_runs(n, [()] * n, start_time_s)

    def start_runs(self, n: int, run_parameters, start_time_s: float = 0.0, which=None) -> list:
        """``n`` fresh instances (only those of the ``which`` mask, when given); instance ``i``
        gets the shared parameters, then ``run_parameters[i]`` (``(reference, value)`` pairs),
        before its initialization. Returns ``[(i, evidence)]`` of the instances that failed to
        start (marked failed)."""
        from fmpy.fmi2 import FMU2Slave

        self.close_instances()
        self.failed = np.zeros(n, bool)
        self.messages = [None] * n
        self.logs = [[] for _ in range(n)]
        if self._callbacks is None:
            self._callbacks = self._logger_callbacks()
        self.slaves = [None] * n
        started_failed = []
        for i in range(n):
            if which is not None and not which[i]:
                self.failed[i] = True
                continue
            step = F_INSTANTIATE
            try:
                self._enter(i, step)
                s = FMU2Slave(guid=self._guid, unzipDirectory=self._dir, modelIdentifier=self._mid,
                              instanceName=f"run{i}")
                s.instantiate(callbacks=self._callbacks)
                self.slaves[i] = s
                if self._error_categories:      # its warnings and errors, not its debug log
                    s.setDebugLogging(True, self._error_categories)
                step = F_INITIALIZE
                self._enter(i, step, start_time_s)
                s.setupExperiment(startTime=start_time_s)
                values = list(self._parameters) + list(run_parameters[i])
                if values:
                    s.setReal([r for r, _ in values], [v for _, v in values])
                s.enterInitializationMode()
                s.exitInitializationMode()
            except Exception as exc:  # noqa: BLE001 - an instance that cannot start ends its run
                err = self._error(i, step, exc)
                self.fail(i, err)
                started_failed.append((i, str(err)))
            finally:
                self._leave()
        return started_failed

    def set_real(self, i: int, refs, values) -> None:
        self._enter(i, F_SET_REAL)
        try:
            self.slaves[i].setReal(refs, values)
        except Exception as exc:  # noqa: BLE001 - any failure of the FMU is this error
            raise self._error(i, F_SET_REAL, exc) from None
        finally:
            self._leave()

    def do_step(self, i: int, t: float, dt: float) -> None:
        self._enter(i, F_DO_STEP, t)
        try:
            self.slaves[i].doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        except Exception as exc:  # noqa: BLE001 - any failure of the FMU is this error
            raise self._error(i, F_DO_STEP, exc) from None
        finally:
            self._leave()

    def get_real(self, i: int, refs) -> list:
        self._enter(i, F_GET_REAL)
        try:
            return self.slaves[i].getReal(refs)
        except Exception as exc:  # noqa: BLE001 - any failure of the FMU is this error
            raise self._error(i, F_GET_REAL, exc) from None
        finally:
            self._leave()

    def fail(self, i: int, exc: Exception):
        self.failed[i] = True
        self.messages[i] = str(exc) if isinstance(exc, FmuCallError) else f"{type(exc).__name__}: {exc}"
        s = self.slaves[i] if i < len(self.slaves) else None
        if s is None:
            return
        try:
            self._enter(i, F_TERMINATE)
            s.terminate()
        except Exception:  # noqa: BLE001 - an instance that failed may not terminate cleanly
            pass
        finally:
            self._leave()

    def evidence(self, i: int) -> str:
        """Why instance ``i`` failed (the FMI function and status, its last log lines)."""
        return self.messages[i] or "failed"

    def close_instances(self):
        for i, s in enumerate(self.slaves):
            if s is None:
                continue
            try:
                if not self.failed[i]:
                    self._enter(i, F_TERMINATE)
                    s.terminate()
                self._enter(i, F_FREE)
                s.freeInstance()
            except Exception:  # noqa: BLE001 - best effort at the end of a simulation
                pass
            finally:
                self._leave()
        self.slaves = []

    def close(self):
        self.close_instances()
        shutil.rmtree(self._dir, ignore_errors=True)


def _error_log_categories(unzipped: str) -> list:
    """The FMU's log categories of warnings and errors (``logStatusError`` ...): enabled so that
    its failures say why, without its debug messages."""
    try:
        from fmpy import read_model_description

        md = read_model_description(unzipped, validate=False)
    except Exception:  # noqa: BLE001 - without categories the FMU logs what it logs by default
        return []
    words = ("error", "fatal", "warning", "discard")
    return [c.name for c in md.logCategories if c.name and any(w in c.name.lower() for w in words)
            and "all" not in c.name.lower()]


def log_tail(lines) -> str:
    """``"; its last log lines: '...' | '...'"`` for an FMU's log lines (nothing without any)."""
    lines = [ln for ln in lines if ln]
    if not lines:
        return ""
    return "; its last log line" + ("s" if len(lines) > 1 else "") + ": " + " | ".join(repr(ln)[1:-1] for ln in lines)


class FmuController:
    """The controller interface on a co-simulation FMU, one instance per run."""

    def __init__(self, spec: FmuControllerSpec):
        self.spec = spec
        self._fmu = FmuInstances(spec.path, spec.guid, spec.model_identifier, spec.parameters, spec.label,
                                 COMPONENT_CONTROLLER)
        self._in_refs = [c.reference for c in spec.inputs]
        self._out_refs = [c.reference for c in spec.outputs]

    def assign_runs(self, runs) -> None:
        """The batch's run of each of this controller's runs (so that a crash names it)."""
        self._fmu.batch_runs = np.asarray(runs)

    def reset(self, n_runs: int, period_s: float) -> None:
        self.n, self.period_s = n_runs, float(period_s)
        self._fmu.start(n_runs)
        self._afs = np.zeros(n_runs)
        self._brake = np.zeros((n_runs, 4))
        self._r_des = np.full(n_runs, np.nan) if any(c.signal == "yaw_rate_des_rad_s" for c in self.spec.outputs) \
            else None

    def failure_evidence(self, i: int) -> str:
        """Why run ``i`` of this controller failed (FMI function and status, the FMU's last log lines)."""
        return self._fmu.evidence(i)

    def step(self, m: Measurements) -> Commands:
        ins = np.stack([m.signal(c.signal) / c.scale for c in self.spec.inputs], axis=1) if self.spec.inputs \
            else np.zeros((self.n, 0))
        fmu = self._fmu
        for i in range(self.n):
            if fmu.failed[i]:
                continue
            try:
                if self._in_refs:
                    fmu.set_real(i, self._in_refs, [float(v) for v in ins[i]])
                fmu.do_step(i, m.time_s, self.period_s)
                values = fmu.get_real(i, self._out_refs)
            except FmuCallError as exc:  # an FMU failing at a step is that run's outcome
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
