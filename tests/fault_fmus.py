"""Small FMI 2.0 co-simulation FMUs that fail on purpose, built at test time with pythonfmu.

* ``ToyPlant``: a single-track car (saturating axle forces, differential braking's yaw moment,
  coasting), its variables named and scaled as CarSim's (road-wheel steer in deg, yaw rate
  ``AVz`` in deg/s, ``Ay`` in g, ``Vx`` in km/h, side slip ``Beta`` in deg, brake torques in N m);
* ``ToyController``: a yaw-rate controller braking the wheels of one side (deg, deg/s, km/h in,
  N m out).

Each takes the parameters ``fault`` (0 none, 1 doStep logs an error and fails: fmi2Discard,
2 an output turns NaN, 3 a segmentation fault, 4 a hang) from ``fault_at_s`` on, in the runs
whose steer (the plant's road-wheel angle, the controller's handwheel, in deg) has reached
``fault_min_steer_deg`` by then (0: every run); the plant's ``nan_output`` picks the output that
turns NaN (0 ``AVz``, required; 1 ``Beta``, optional).
:func:`build` makes the FMUs once (a few seconds); :func:`repackaged` copies one with its
modelDescription.xml edited or its binaries filtered.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

FAULT_NONE, FAULT_ERROR, FAULT_NAN, FAULT_SEGV, FAULT_HANG = 0, 1, 2, 3, 4

_FAULTS = '''
import ctypes, math, time
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status


def fault_now(slave, t, steer_deg):
    """Act out the configured fault from fault_at_s on, in a run whose |steer| has reached
    fault_min_steer_deg (0: every run): False = fail the step."""
    if slave.fault == 0 or t < slave.fault_at_s - 1e-9:
        return True
    slave._steered = getattr(slave, "_steered", False) or abs(steer_deg) >= slave.fault_min_steer_deg
    if not slave._steered:
        return True
    if slave.fault == 1:      # pythonfmu's fmi2DoStep then returns fmi2Discard (the step failed)
        slave.log(f"tire table lookup out of range at t = {t:.3f} s", Fmi2Status.error)
        return False
    if slave.fault == 3:
        ctypes.string_at(0)          # SIGSEGV
    if slave.fault == 4:
        time.sleep(3600.0)
    return True


def parameters(slave, names):
    for name in names:
        slave.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
'''

TOY_PLANT = _FAULTS + '''

class ToyPlant(Fmi2Slave):
    """A single-track car: lateral velocity, yaw rate, speed; steer in deg, outputs as CarSim's."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Steer_L1 = self.M_B_L1 = self.M_B_R1 = self.M_B_L2 = self.M_B_R2 = 0.0
        self.AVz = self.Ay = self.Beta = self.Roll = 0.0
        self.v0 = 22.2
        self.mu = 0.9
        self.Vx = self.v0 * 3.6
        self.fault, self.fault_at_s, self.fault_min_steer_deg, self.nan_output = 0.0, 1.0, 0.0, 0.0
        for name in ("Steer_L1", "M_B_L1", "M_B_R1", "M_B_L2", "M_B_R2"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in ("AVz", "Ay", "Vx", "Beta", "Roll"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        parameters(self, ("v0", "mu", "fault", "fault_at_s", "fault_min_steer_deg", "nan_output"))
        self._vy = self._r = 0.0
        self._vx = None

    def do_step(self, t, dt):
        if not fault_now(self, t, self.Steer_L1):
            return False
        if self._vx is None:
            self._vx = self.v0
        m, iz, lf, lr, track, radius = 1300.0, 1800.0, 1.2, 1.46, 1.5, 0.3
        vx = max(self._vx, 1.0)
        fmax_f, fmax_r = self.mu * m * 9.81 * lr / (lf + lr), self.mu * m * 9.81 * lf / (lf + lr)
        alpha_f = self.Steer_L1 * math.pi / 180.0 - (self._vy + lf * self._r) / vx
        alpha_r = -(self._vy - lr * self._r) / vx
        fy_f = fmax_f * math.tanh(160000.0 * alpha_f / fmax_f)
        fy_r = fmax_r * math.tanh(180000.0 * alpha_r / fmax_r)
        brakes = (self.M_B_L1, self.M_B_R1, self.M_B_L2, self.M_B_R2)
        mz = (brakes[0] + brakes[2] - brakes[1] - brakes[3]) / radius * track / 2.0
        ay = (fy_f + fy_r) / m
        self._vy += dt * (ay - vx * self._r)
        self._r += dt * ((lf * fy_f - lr * fy_r + mz) / iz)
        self._vx = max(1.0, self._vx - dt * (sum(brakes) / radius / m + 0.1))
        self.AVz = self._r * 180.0 / math.pi
        self.Ay = ay / 9.80665
        self.Vx = self._vx * 3.6
        self.Beta = math.atan2(self._vy, self._vx) * 180.0 / math.pi
        if self.fault == 2 and t >= self.fault_at_s - 1e-9 and self._steered:
            if self.nan_output == 0:
                self.AVz = float("nan")
            else:
                self.Beta = float("nan")
        return True
'''

TOY_CONTROLLER = _FAULTS + '''

class ToyController(Fmi2Slave):
    """Brakes the outer wheels in proportion to the yaw rate beyond a linear reference."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.steer_sw_deg = self.yaw_rate_deg_s = self.speed_kph = 0.0
        self.brake_fl_nm = self.brake_fr_nm = self.brake_rl_nm = self.brake_rr_nm = 0.0
        self.gain_nm_per_deg_s = 40.0
        self.fault, self.fault_at_s, self.fault_min_steer_deg = 0.0, 1.0, 0.0
        for name in ("steer_sw_deg", "yaw_rate_deg_s", "speed_kph"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in ("brake_fl_nm", "brake_fr_nm", "brake_rl_nm", "brake_rr_nm"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        parameters(self, ("gain_nm_per_deg_s", "fault", "fault_at_s", "fault_min_steer_deg"))

    def do_step(self, t, dt):
        if not fault_now(self, t, self.steer_sw_deg):
            return False
        v = self.speed_kph / 3.6
        ref = v * (self.steer_sw_deg / 16.0) / (2.66 + 0.0025 * v * v)
        excess = self.yaw_rate_deg_s - ref
        torque = min(1500.0, self.gain_nm_per_deg_s * max(0.0, abs(excess) - 2.0))
        left = excess < 0.0          # yawing right too much: brake the left wheels
        self.brake_fl_nm = torque if left else 0.0
        self.brake_fr_nm = 0.0 if left else torque
        self.brake_rl_nm = self.brake_rr_nm = 0.0
        if self.fault == 2 and t >= self.fault_at_s - 1e-9 and self._steered:
            self.brake_fl_nm = float("nan")
        return True
'''

#: The toy plant's mapping (plant.fmu of a config, without its path).
PLANT_MAPPING = {
    "inputs": {"road_wheel_rad": {"variable": "Steer_L1", "unit": "deg"},
               "brake_lf_nm": {"variable": "M_B_L1"}, "brake_rf_nm": {"variable": "M_B_R1"},
               "brake_lr_nm": {"variable": "M_B_L2"}, "brake_rr_nm": {"variable": "M_B_R2"}},
    "outputs": {"yaw_rate_rad_s": {"variable": "AVz", "unit": "deg/s"}, "ay_mps2": {"variable": "Ay", "unit": "g"},
                "vx_mps": {"variable": "Vx", "unit": "km/h"}, "side_slip_rad": {"variable": "Beta", "unit": "deg"},
                "roll_rad": {"variable": "Roll"}},
    "run_parameters": {"initial_speed_mps": {"variable": "v0"}, "mu": {"variable": "mu"}},
}

#: The toy controller's mapping (controller.fmu of a config, without its path).
CONTROLLER_MAPPING = {
    "inputs": {"handwheel_rad": {"variable": "steer_sw_deg", "unit": "deg"},
               "yaw_rate_rad_s": {"variable": "yaw_rate_deg_s", "unit": "deg/s"},
               "vx_mps": {"variable": "speed_kph", "unit": "km/h"}},
    "outputs": {"brake_lf_nm": {"variable": "brake_fl_nm"}, "brake_rf_nm": {"variable": "brake_fr_nm"},
                "brake_lr_nm": {"variable": "brake_rl_nm"}, "brake_rr_nm": {"variable": "brake_rr_nm"}},
}


def build(dest: Path) -> dict:
    """Build ``ToyPlant.fmu`` and ``ToyController.fmu`` into ``dest``; returns their paths by key."""
    from pythonfmu.builder import FmuBuilder

    dest = Path(dest)
    out = {}
    for key, name, source in (("plant", "ToyPlant", TOY_PLANT), ("controller", "ToyController", TOY_CONTROLLER)):
        script = dest / f"{name.lower()}.py"
        script.write_text(source)
        out[key] = Path(FmuBuilder.build_FMU(script, dest=dest))
    return out


def repackaged(fmu: Path, out: Path, edit_xml=None, keep=None) -> Path:
    """A copy of ``fmu`` at ``out``: its modelDescription.xml through ``edit_xml(text)``, and only
    the members for which ``keep(name)`` is true."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            if keep is not None and not keep(item.filename):
                continue
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml" and edit_xml is not None:
                data = edit_xml(data.decode()).encode()
            dst.writestr(item, data)
    return Path(out)


def declare_unit(xml: str, variable: str, unit: str) -> str:
    """``xml`` with ``unit`` declared on ``variable``'s Real element."""
    start = xml.index(f'name="{variable}"')
    real = xml.index("<Real", start)
    return xml[:real] + f'<Real unit="{unit}"' + xml[real + len("<Real"):]
