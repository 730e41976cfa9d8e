"""The linear bicycle (single-track) model of a plant in closed form: what ISO 7401's results of
the plant in its linear range are read against (:mod:`ivdc_bench.procedures.iso7401`).

Two states, the lateral velocity ``v`` and the yaw rate ``r`` of the body at the held speed ``u``;
the input is the front road-wheel angle ``delta = delta_H / i_s``; each axle's lateral force is its
cornering stiffness times its slip angle (the plant's tires at the static axle loads,
:func:`ivdc_bench.plant.vehicle.plant_cornering_stiffnesses`, two tires an axle)::

    m (v' + u r) = F_f + F_r                    I_z r' = l_f F_f - l_r F_r
    F_f = C_af (delta - c F_f - (v + l_f r) / u)    F_r = -C_ar (v - l_r r) / u
    a_y = (F_f + F_r) / m

The front compliance steer ``c`` (the plant's, :mod:`ivdc_bench.plant.steering`) turns the front
wheels out of the turn by ``c F_f``: solved for ``F_f`` it divides the front axle's stiffness,
``C_af = 2 C_f / (1 + 2 C_f c)`` (:func:`front_axle_stiffness`), which gives the plant's linear
understeer gradient (:func:`ivdc_bench.plant.vehicle.linear_understeer_gradient`) exactly. The
plant's roll (its dynamics, and the roll steer, zero in the default plant), its lateral load
transfer, its wheel spins and the accelerometer's tilt are what the bicycle leaves out.

With ``x = (v, r)``, ``x' = A x + B delta``, ``a_y = C x + D delta`` (:func:`bicycle_matrices`) the
transfer functions are ``H(s) = C (s I - A)^-1 B + D`` of the 2 x 2 system in closed form
(:func:`bicycle_transfer`): yaw rate over road-wheel angle ``(b1 s + b0) / (s^2 + a1 s + a0)``
(Mitschke and Wallentowitz; Gillespie ch. 6). Its response to any piecewise-linear handwheel is
exact by the matrix exponential (:func:`response`, first-order hold).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._kernels.jit import kernel, plain
from ..plant.vehicle import plant_cornering_stiffnesses


@kernel
def front_axle_stiffness(tire_stiffness_n_per_rad, compliance_rad_per_n):
    """The front axle's cornering stiffness with its compliance steer [N/rad]:
    ``2 C_f / (1 + 2 C_f c)`` (``c F_f`` of the axle's force turns its wheels back)."""
    axle = 2.0 * tire_stiffness_n_per_rad
    return axle / (1.0 + axle * compliance_rad_per_n)


@kernel
def bicycle_matrices(mass_kg, yaw_inertia_kgm2, lf_m, lr_m, caf_n_per_rad, car_n_per_rad, speed_mps):
    """``(a11, a12, a21, a22, b1, b2, c1, c2, d)`` of the bicycle at ``speed_mps``: ``A``, ``B``
    of ``(v, r)`` [SI] and ``C``, ``D`` of ``a_y`` (the module docstring); axle stiffnesses [N/rad]."""
    m, iz, u = mass_kg, yaw_inertia_kgm2, speed_mps
    yaw_moment = lr_m * car_n_per_rad - lf_m * caf_n_per_rad      # d(l_f F_f - l_r F_r)/d(-v/u)
    c1 = -(caf_n_per_rad + car_n_per_rad) / (m * u)
    c2 = yaw_moment / (m * u)
    a11, a12 = c1, c2 - u
    a21 = yaw_moment / (iz * u)
    a22 = -(lf_m * lf_m * caf_n_per_rad + lr_m * lr_m * car_n_per_rad) / (iz * u)
    return a11, a12, a21, a22, caf_n_per_rad / m, lf_m * caf_n_per_rad / iz, c1, c2, caf_n_per_rad / m


@kernel
def bicycle_transfer(s, a11, a12, a21, a22, b1, b2, c1, c2, d):
    """``(yaw rate, a_y)`` over road-wheel angle at the complex frequency ``s`` [1/s, m/s^2 per rad]:
    ``(s I - A)^-1 B`` by the 2 x 2 inverse; the yaw rate is its second state, ``a_y = C x + D``."""
    det = (s - a11) * (s - a22) - a12 * a21
    v = ((s - a22) * b1 + a12 * b2) / det
    r = (a21 * b1 + (s - a11) * b2) / det
    return r, c1 * v + c2 * r + d


class Bicycle(NamedTuple):
    """A plant's bicycle: mass [kg], yaw inertia [kg m^2], CG to axles [m], axle stiffnesses
    [N/rad] (the front with its compliance steer), steering ratio [-]."""

    mass_kg: float
    yaw_inertia_kgm2: float
    lf_m: float
    lr_m: float
    caf_n_per_rad: float
    car_n_per_rad: float
    steering_ratio: float

    def matrices(self, speed_mps: float) -> tuple:
        return plain(bicycle_matrices)(self.mass_kg, self.yaw_inertia_kgm2, self.lf_m, self.lr_m,
                                       self.caf_n_per_rad, self.car_n_per_rad, speed_mps)

    def frequency_response(self, speed_mps: float, frequency_hz) -> tuple[np.ndarray, np.ndarray]:
        """``(H_r, H_ay)`` over the *handwheel* angle at ``frequency_hz`` (complex arrays;
        [1/s], [m/s^2 per rad])."""
        s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
        r, ay = plain(bicycle_transfer)(s, *self.matrices(speed_mps))
        return r / self.steering_ratio, ay / self.steering_ratio

    def response(self, speed_mps: float, t_s, handwheel_rad) -> tuple[np.ndarray, np.ndarray]:
        """``(yaw rate [rad/s], a_y [m/s^2])`` from rest to the handwheel angle sampled at ``t_s``
        (uniform), exact for its linear interpolation (first-order hold: the matrix exponential
        of the system augmented by the input and its slope)."""
        from scipy.linalg import expm

        a11, a12, a21, a22, b1, b2, c1, c2, d = self.matrices(speed_mps)
        t = np.asarray(t_s, dtype=float)
        u = np.asarray(handwheel_rad, dtype=float) / self.steering_ratio
        h = float(t[1] - t[0])
        big = np.zeros((4, 4))
        big[:2, :2] = [[a11, a12], [a21, a22]]
        big[:2, 2] = [b1, b2]
        big[2, 3] = 1.0 / h
        e = expm(big * h)
        phi, gam0, gam1 = e[:2, :2], e[:2, 2], e[:2, 3]     # x+ = phi x + gam0 u_k + gam1 (u_k+1 - u_k)
        x = np.zeros((len(t), 2))
        for k in range(len(t) - 1):
            x[k + 1] = phi @ x[k] + (gam0 - gam1) * u[k] + gam1 * u[k + 1]
        return x[:, 1], c1 * x[:, 0] + c2 * x[:, 1] + d * u

    def steady_yaw_rate_gain(self, speed_mps: float) -> float:
        """Steady-state yaw rate over handwheel angle [1/s]: ``H_r(0)``."""
        return float(np.real(self.frequency_response(speed_mps, 0.0)[0]))


def plant_bicycle(vehicle) -> Bicycle:
    """The bicycle of a plant (:class:`ivdc_bench.plant.vehicle.VehicleParams`, the nominal one):
    its tires' stiffness at the static loads, the front's with its compliance steer."""
    cf, cr = plant_cornering_stiffnesses(vehicle)
    return Bicycle(float(vehicle.mass_kg), float(vehicle.yaw_inertia_kgm2), float(vehicle.lf_m), float(vehicle.lr_m),
                   float(plain(front_axle_stiffness)(cf, float(vehicle.compliance_steer_rad_per_n))), 2.0 * cr,
                   float(vehicle.steering_ratio))
