"""Vertical wheel loads with longitudinal and lateral load transfer (quasi-static + roll).

Lateral load transfer per axle is split as a roll-axis model does it [1]: the sprung mass's
roll moment goes through the suspensions in proportion to their roll stiffness (and damping),
the geometric part acts at the roll-axis height, and the unsprung masses transfer their own
share at wheel-centre height. Longitudinal transfer is ``m h a_x / L``. A lifted wheel's load
is clipped at zero. Signs as :mod:`ivdc_bench.vehicle`: with ``a_y > 0`` (left turn) load
moves to the right wheels; with ``phi > 0`` the body leans right.

References
----------
[1] T. D. Gillespie, *Fundamentals of Vehicle Dynamics*, SAE, 1992, ch. 8 (lateral load
    transfer with roll stiffness distribution).
[2] W. Jung, MASc thesis, 2020, Table 3.1 (mass, CG position, track, CG height).
"""

import numpy as np

from .units import G


def static_axle_loads(p):
    """Static load of one front and one rear wheel [N]: ``m g l_r / 2L`` and ``m g l_f / 2L``."""
    wheelbase = p.lf_m + p.lr_m
    return p.mass_kg * G * p.lr_m / (2.0 * wheelbase), p.mass_kg * G * p.lf_m / (2.0 * wheelbase)


def wheel_loads(ax_mps2, ay_mps2, phi_rad, phi_dot_rad_s, p):
    """Vertical load of each wheel (LF, RF, LR, RR) [N], shaped (n, 4).

    Parameters
    ----------
    ax_mps2, ay_mps2 : (n,) CG accelerations in body axes [m/s^2]
    phi_rad, phi_dot_rad_s : (n,) roll angle [rad] and rate [rad/s]
    p : :class:`ivdc_bench.vehicle.VehicleParams`
    """
    wheelbase = p.lf_m + p.lr_m
    fz_f, fz_r = static_axle_loads(p)
    d_long = p.mass_kg * p.cg_height_m * ax_mps2 / (2.0 * wheelbase)  # per wheel, to the front
    unsprung_axle = 0.5 * (p.mass_kg - p.sprung_mass_kg)
    kf = p.roll_stiffness_front_fraction
    m_roll = p.roll_stiffness_nm_per_rad * phi_rad + p.roll_damping_nms_per_rad * phi_dot_rad_s
    geo_f = p.sprung_mass_kg * (p.lr_m / wheelbase) * p.roll_axis_height_m * ay_mps2
    geo_r = p.sprung_mass_kg * (p.lf_m / wheelbase) * p.roll_axis_height_m * ay_mps2
    uns = unsprung_axle * p.wheel_radius_m * ay_mps2
    d_lat_f = (kf * m_roll + geo_f + uns) / p.track_m   # moved from left to right wheel
    d_lat_r = ((1.0 - kf) * m_roll + geo_r + uns) / p.track_m
    fz = np.stack([
        fz_f - d_long - d_lat_f,
        fz_f - d_long + d_lat_f,
        fz_r + d_long - d_lat_r,
        fz_r + d_long + d_lat_r,
    ], axis=-1)
    return np.maximum(fz, 0.0)
