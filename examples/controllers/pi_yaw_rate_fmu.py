"""The yaw-rate PI controller of ``pi_yaw_rate.py`` as an FMI 2.0 co-simulation FMU (pythonfmu).

Build it (from the repository root; ``pip install pythonfmu``)::

    pythonfmu build -f examples/controllers/pi_yaw_rate_fmu.py examples/controllers/pi_yaw_rate.py -d build

and run the FMVSS 126 job with it: ``ivdc-bench run examples/controllers/pi_yaw_rate_fmu.yaml``.
Its variables use a car's units and signs, not the bench's (the YAML maps them): handwheel in
deg, yaw rate in deg/s, lateral acceleration in g, speed in km/h, brake torques in N m; the
parameters are the PI's (the controller's own model of the car and its gains).
"""

import numpy as np
from pi_yaw_rate import PiYawRateController  # shipped in the FMU's resources
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

DEG = np.pi / 180.0
G = 9.80665
WHEELS = ("fl", "fr", "rl", "rr")
PARAMETERS = {"kp_nms_per_rad": 20000.0, "ki_nm_per_rad": 40000.0, "deadband_deg_s": 3.0, "wheelbase_m": 2.662,
              "track_m": 1.4376, "wheel_radius_m": 0.285, "steering_ratio": 18.4,
              "understeer_gradient_rad_s2_per_m": 0.0035, "mu_estimate": 0.9, "max_brake_torque_nm": 2000.0}


class PiYawRateFmu(Fmi2Slave):
    author = "ivdc-bench example"
    description = "Yaw-rate PI controller with differential braking"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.steer_sw_deg = self.yaw_rate_deg_s = self.ay_g = self.speed_kph = 0.0
        self.yaw_rate_ref_deg_s = 0.0
        for w in WHEELS:
            setattr(self, f"brake_{w}_nm", 0.0)
        for name, value in PARAMETERS.items():
            setattr(self, name, value)
        for name in ("steer_sw_deg", "yaw_rate_deg_s", "ay_g", "speed_kph"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in (*(f"brake_{w}_nm" for w in WHEELS), "yaw_rate_ref_deg_s"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        for name in PARAMETERS:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self._pi = None

    def do_step(self, current_time, step_size):
        if self._pi is None:   # built at the first step, with the parameters as set
            self._pi = PiYawRateController(**{name: getattr(self, name) for name in PARAMETERS})
            self._pi.reset(1, step_size)
        m = _Measurements(np.array([self.steer_sw_deg * DEG]), np.array([self.yaw_rate_deg_s * DEG]),
                          np.array([self.ay_g * G]), np.array([self.speed_kph / 3.6]))
        cmd = self._pi.step(m)
        for k, w in enumerate(WHEELS):
            setattr(self, f"brake_{w}_nm", float(cmd.brake_torque_nm[0, k]))
        self.yaw_rate_ref_deg_s = float(cmd.yaw_rate_des_rad_s[0]) / DEG
        return True


class _Measurements:
    """What the PI controller reads."""

    def __init__(self, handwheel_rad, yaw_rate_rad_s, ay_mps2, vx_mps):
        self.handwheel_rad, self.yaw_rate_rad_s = handwheel_rad, yaw_rate_rad_s
        self.ay_mps2, self.vx_mps = ay_mps2, vx_mps
