"""A yaw-rate PI controller with differential braking: an example of the controller interface.

Selected in YAML (see ``examples/controllers/pi_yaw_rate.yaml``)::

    controller:
      type: python
      class: "examples/controllers/pi_yaw_rate.py:PiYawRateController"
      params: {kp_nms_per_rad: 20000, ...}

The bench calls ``reset(n_runs, period_s)`` once per simulation and ``step(measurements)``
every ECU period with ``(n,)`` arrays of what a car measures (handwheel angle, yaw rate,
accelerometer, speed, wheel speeds; SI, ISO 8855 signs: positive to the left); it returns the
AFS road-wheel correction (none here) and four brake torque requests. Nothing else of the bench
is imported: a controller is plain numpy.

The law, per run:

* reference yaw rate of the steady-state bicycle, ``r_ref = v delta / (L + K v^2)`` with
  ``delta = handwheel / steering ratio``, bounded by what the road can carry, ``|r_ref| <=
  mu g / v``;
* error ``e = r - r_ref``; the controller acts while ``|e|`` exceeds a deadband, with the yaw
  moment ``M = -(kp e + ki integral e dt)`` (the integral runs only while it acts, and is
  released otherwise);
* differential braking: ``M > 0`` (more yaw to the left) brakes the left side, ``M < 0`` the
  right; oversteer (``|r| > |r_ref|``) brakes the front wheel of that side, understeer the rear;
  the torque makes the moment over the half track, ``T = |M| R_w / (t / 2)``, up to a limit.
"""

import numpy as np

G_MPS2 = 9.80665


class PiYawRateController:
    """Yaw-rate PI with differential braking (parameters SI, names with their units)."""

    def __init__(self, kp_nms_per_rad=20000.0, ki_nm_per_rad=40000.0, deadband_deg_s=3.0,
                 wheelbase_m=2.662, track_m=1.4376, wheel_radius_m=0.285, steering_ratio=18.4,
                 understeer_gradient_rad_s2_per_m=0.0035, mu_estimate=0.9, max_brake_torque_nm=2000.0,
                 min_speed_mps=5.0):
        self.kp = float(kp_nms_per_rad)
        self.ki = float(ki_nm_per_rad)
        self.deadband = np.deg2rad(float(deadband_deg_s))
        self.wheelbase = float(wheelbase_m)
        self.half_track = 0.5 * float(track_m)
        self.radius = float(wheel_radius_m)
        self.ratio = float(steering_ratio)
        self.k_us = float(understeer_gradient_rad_s2_per_m)
        self.mu = float(mu_estimate)
        self.t_max = float(max_brake_torque_nm)
        self.v_min = float(min_speed_mps)

    def reset(self, n_runs, period_s):
        self.dt = float(period_s)
        self.integral = np.zeros(n_runs)

    def reference_yaw_rate(self, handwheel_rad, vx_mps):
        """The bounded steady-state yaw rate of the bicycle model [rad/s]."""
        v = np.maximum(vx_mps, self.v_min)
        r_ss = v * (handwheel_rad / self.ratio) / (self.wheelbase + self.k_us * v * v)
        bound = self.mu * G_MPS2 / v
        return np.clip(r_ss, -bound, bound)

    def step(self, m):
        from ivdc_bench.controller.interface import Commands  # the interface's return type

        r, v = m.yaw_rate_rad_s, m.vx_mps
        r_ref = self.reference_yaw_rate(m.handwheel_rad, v)
        e = r - r_ref
        active = (np.abs(e) > self.deadband) & (v > self.v_min)
        self.integral = np.where(active, self.integral + e * self.dt, 0.0)
        moment = np.where(active, -(self.kp * e + self.ki * self.integral), 0.0)
        torque = np.minimum(np.abs(moment) * self.radius / self.half_track, self.t_max)
        oversteer = np.abs(r) > np.abs(r_ref)
        left = moment > 0.0
        brake = np.zeros((len(r), 4))            # LF, RF, LR, RR
        brake[:, 0] = np.where(left & oversteer, torque, 0.0)
        brake[:, 1] = np.where(~left & oversteer, torque, 0.0)
        brake[:, 2] = np.where(left & ~oversteer, torque, 0.0)
        brake[:, 3] = np.where(~left & ~oversteer, torque, 0.0)
        return Commands(np.zeros(len(r)), brake, r_ref)
