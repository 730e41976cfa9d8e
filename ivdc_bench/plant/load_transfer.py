"""Vertical wheel loads with longitudinal and lateral load transfer (quasi-static + roll).

Lateral load transfer per axle is split as a roll-axis model does it [1]: the sprung mass's
roll moment goes through the suspensions in proportion to their roll stiffness (and damping),
the geometric part acts at the roll-axis height, and the unsprung masses transfer their own
share at wheel-centre height. Longitudinal transfer is ``m h a_x / L``. A lifted wheel's load
is clipped at zero. Signs as :mod:`ivdc_bench.plant.vehicle`: with ``a_y > 0`` (left turn) load
moves to the right wheels; with ``phi > 0`` the body leans right.

:func:`fields` computes the constants of the load-transfer equations once per parameter set
(they go into the plant's record, :func:`ivdc_bench.plant.vehicle.record`); :func:`wheel_loads` is
the per-step kernel.

References
----------
[1] T. D. Gillespie, *Fundamentals of Vehicle Dynamics*, SAE, 1992, ch. 8 (lateral load
    transfer with roll stiffness distribution).
[2] W. Jung, MASc thesis, 2020, Table 3.1 (mass, CG position, track, CG height).
"""

from __future__ import annotations

import numpy as np

from .._kernels.jit import kernel
from ..units import G


def static_axle_loads(p):
    """Static load of one front and one rear wheel [N]: ``m g l_r / 2L`` and ``m g l_f / 2L``."""
    wheelbase = p.lf_m + p.lr_m
    return p.mass_kg * G * p.lr_m / (2.0 * wheelbase), p.mass_kg * G * p.lf_m / (2.0 * wheelbase)


def fields(p) -> dict:
    """The load-transfer constants of a :class:`ivdc_bench.plant.vehicle.VehicleParams` (floats or (n,)).

    static_fz_front_n, static_fz_rear_n : static load of one front / rear wheel [N] (on a banked
        road, ``road_bank_rad``, times ``cos(bank)``: gravity's component normal to the road)
    long_transfer_kg_m : ``m h / 2L`` [kg], load per wheel moved forward per m/s^2 of a_x
    roll_front_share : roll stiffness (and damping) share of the front axle [-]
    roll_stiffness_nm_per_rad, roll_damping_nms_per_rad : total roll stiffness and damping
    geometric_front_kg_m, geometric_rear_kg_m : ``m_s (l_r / L) h_rc`` and ``m_s (l_f / L) h_rc``
        [kg m], roll-axis moment per m/s^2 of a_y taken by each axle
    unsprung_kg_m : ``(m - m_s) / 2 * R_w`` [kg m], each axle's unsprung moment per m/s^2
    track_m : track width [m]
    """
    v = {k: np.asarray(getattr(p, k), float) for k in (
        "mass_kg", "sprung_mass_kg", "lf_m", "lr_m", "cg_height_m", "roll_axis_height_m", "wheel_radius_m")}
    wheelbase = v["lf_m"] + v["lr_m"]
    fz_f, fz_r = static_axle_loads(p)
    normal = np.cos(np.asarray(getattr(p, "road_bank_rad", 0.0), float))
    return {
        "static_fz_front_n": fz_f * normal, "static_fz_rear_n": fz_r * normal,
        "long_transfer_kg_m": v["mass_kg"] * v["cg_height_m"] / (2.0 * wheelbase),
        "roll_front_share": p.roll_stiffness_front_fraction,
        "roll_stiffness_nm_per_rad": p.roll_stiffness_nm_per_rad,
        "roll_damping_nms_per_rad": p.roll_damping_nms_per_rad,
        "geometric_front_kg_m": v["sprung_mass_kg"] * (v["lr_m"] / wheelbase) * v["roll_axis_height_m"],
        "geometric_rear_kg_m": v["sprung_mass_kg"] * (v["lf_m"] / wheelbase) * v["roll_axis_height_m"],
        "unsprung_kg_m": 0.5 * (v["mass_kg"] - v["sprung_mass_kg"]) * v["wheel_radius_m"],
        "track_m": p.track_m,
    }


@kernel
def wheel_loads(ax_mps2, ay_mps2, phi_rad, phi_dot_rad_s, p, fz_n):
    """Vertical load of each wheel [N] into ``fz_n`` (4,), in the order LF, RF, LR, RR.

    Parameters
    ----------
    ax_mps2, ay_mps2 : CG accelerations in body axes [m/s^2]
    phi_rad, phi_dot_rad_s : roll angle [rad] and rate [rad/s]
    p : the plant's record (fields of :func:`fields`)
    """
    d_long = p.long_transfer_kg_m * ax_mps2                        # per wheel, to the front
    m_roll = p.roll_stiffness_nm_per_rad * phi_rad + p.roll_damping_nms_per_rad * phi_dot_rad_s
    uns = p.unsprung_kg_m * ay_mps2
    kf = p.roll_front_share
    # Moved from the left to the right wheel of each axle.
    d_lat_f = (kf * m_roll + p.geometric_front_kg_m * ay_mps2 + uns) / p.track_m
    d_lat_r = ((1.0 - kf) * m_roll + p.geometric_rear_kg_m * ay_mps2 + uns) / p.track_m
    fz_f, fz_r = p.static_fz_front_n, p.static_fz_rear_n
    fz_n[0] = max(fz_f - d_long - d_lat_f, 0.0)
    fz_n[1] = max(fz_f - d_long + d_lat_f, 0.0)
    fz_n[2] = max(fz_r + d_long - d_lat_r, 0.0)
    fz_n[3] = max(fz_r + d_long + d_lat_r, 0.0)
