"""A sine-with-dwell run in closed form, shared by the evaluator's and the log readers' tests.

Handwheel: the ideal 0.7 Hz sine with dwell from ``t0``. Yaw rate: ``K_YAW`` x handwheel delayed
by ``TAU_YAW``, then an exponential decay starting ``DELTA`` before COS + TAU_YAW (known peak
``-d K_YAW A`` and ratios). Lateral acceleration: ``a0/A`` x handwheel delayed by ``TAU_AY``,
whose double integral over the first lobe is ``d a0/w^2 (w u - sin w u)``.
"""

import numpy as np

from ivdc_bench.procedures.maneuvers import swd_cos_time, swd_handwheel
from ivdc_bench.regulation.rules import BOS_HANDWHEEL_RAD
from ivdc_bench.units import DEG, G

OMEGA = 2.0 * np.pi * 0.7      # SwD angular frequency [rad/s]
K_YAW = 0.3                    # yaw rate per handwheel angle [1/s]
TAU_YAW = 0.25                 # yaw delay [s]
DELTA = 0.2                    # the yaw rate starts decaying DELTA before COS + TAU_YAW [s]
TAU_AY = 0.15                  # lateral acceleration delay [s]


class ClosedFormSwd:
    """One closed-form SwD run of amplitude ``amp_deg`` starting at ``t0`` [s]."""

    def __init__(self, amp_deg, direction=1, decay_s=0.6, ay_peak_g=0.8, t0=1.5):
        self.a, self.d, self.decay, self.t0 = amp_deg * DEG, direction, decay_s, t0
        self.cos = float(swd_cos_time(t0))
        self.tc = self.cos + TAU_YAW - DELTA
        self.vc = K_YAW * swd_handwheel(self.tc - TAU_YAW, self.a, direction, t_start_s=t0)
        self.a0 = ay_peak_g * G

    def hw(self, t):
        return swd_handwheel(t, self.a, self.d, t_start_s=self.t0)

    def r(self, t):
        delayed = K_YAW * swd_handwheel(t - TAU_YAW, self.a, self.d, t_start_s=self.t0)
        return np.where(t >= self.tc, self.vc * np.exp(-(t - self.tc) / self.decay), delayed)

    def ay(self, t):
        return self.a0 / self.a * swd_handwheel(t - TAU_AY, self.a, self.d, t_start_s=self.t0)

    def bos(self):
        return self.t0 + np.arcsin(BOS_HANDWHEEL_RAD / self.a) / OMEGA

    def y(self, t):
        """Lateral position for t in [t0 + TAU_AY, t0 + TAU_AY + 0.75/f] (closed form)."""
        u = np.clip(t - self.t0 - TAU_AY, 0.0, None)
        return self.d * self.a0 / OMEGA**2 * (OMEGA * u - np.sin(OMEGA * u))

    def displacement(self, bos=None):
        """Lateral displacement in the initial steer direction from BOS to BOS + 1.07 s [m]."""
        bos = self.bos() if bos is None else bos
        return self.d * (self.y(bos + 1.07) - self.y(bos))

    def peak(self):
        return -self.d * K_YAW * self.a

    def ratio(self, t_eval):
        return float(self.r(t_eval) / self.peak())

    def true(self, t_end, drift_mps=0.05, roll_per_mps2=0.4 * DEG, speed_mps=80.0 / 3.6, dt=1e-4):
        """The true signals on a fine time base for :func:`ivdc_bench.measured.synthetic.logger_frame`:
        ``(t, channel -> SI array)``; the lateral position is the double integral of the lateral
        acceleration with a lateral drift of ``drift_mps`` (the car not quite aligned with the path)."""
        from ivdc_bench.regulation.signal_processing import cumulative_trapezoid

        t = np.arange(0.0, t_end, dt)
        ay = self.ay(t)
        y = cumulative_trapezoid(cumulative_trapezoid(ay, t) + drift_mps, t)
        return t, {"handwheel": self.hw(t), "yaw_rate": self.r(t), "lateral_acceleration": ay,
                   "roll": roll_per_mps2 * ay, "speed": np.full_like(t, speed_mps), "lateral_position": y}
