"""The default plant: the 8-DOF nonlinear vehicle of thesis section 3.2 (eqs. 3.4-3.8).

Degrees of freedom: longitudinal and lateral velocity, yaw, roll, and the spin of the four
wheels; plus global position and heading for the trajectory. The plant is the thesis's 8-DOF
model made complete enough to show what the homologation tests exist for (DESIGN.md s. 4):
Magic Formula tires with combined slip and load sensitivity (:mod:`ivdc_bench.tire`),
lateral and longitudinal load transfer (:mod:`ivdc_bench.load_transfer`), roll dynamics,
brake and drive torque on each wheel.

Sign convention (ISO 8855, written once here and in the package docstring): body axes x
forward, y left, z up. Positive road-wheel angle steers left; positive yaw rate turns left;
positive roll angle ``phi`` lowers the right side (the body leans right in a left turn);
the sprung mass's centre then sits ``-h_s*phi`` to the side of the roll axis.

Wheel order everywhere: 0 = front left (LF), 1 = front right (RF), 2 = rear left (LR),
3 = rear right (RR), as in the thesis's Appendix C.

The state is a 2-D array ``(n_runs, N_STATES)``: a single run is a batch of one.

References
----------
[1] W. Jung, MASc thesis, University of Windsor, 2020, eqs. 3.4-3.8, Table 3.1.
[2] R. Rajamani, *Vehicle Dynamics and Control*, 2nd ed., Springer, 2012, ch. 2-3, 13.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .load_transfer import wheel_loads
from .tire import TireParams, longitudinal_slip_stiffness, tire_forces
from .units import G

# State columns.
VX, VY, R, PHI, PHI_DOT, W_FL, W_FR, W_RL, W_RR, X, Y, PSI = range(12)
WHEELS = slice(W_FL, W_RR + 1)
N_STATES = 12
STATE_NAMES = ("vx", "vy", "yaw_rate", "roll", "roll_rate", "omega_fl", "omega_fr",
               "omega_rl", "omega_rr", "x", "y", "heading")

#: Below this speed [m/s] slips use it as denominator (low-speed guard of slip definitions).
V_SLIP_FLOOR_MPS = 1.0
#: Wheel speed [rad/s] over which rolling-resistance and brake torques reach full value.
OMEGA_SMOOTH_RAD_S = 0.5


class VehicleParams(NamedTuple):
    """Plant parameters, SI. Fields may be floats or ``(n_runs,)`` arrays (per-run variants)."""

    mass_kg: float
    sprung_mass_kg: float
    lf_m: float
    lr_m: float
    track_m: float
    cg_height_m: float
    roll_axis_height_m: float
    roll_inertia_kgm2: float
    yaw_inertia_kgm2: float
    roll_yaw_product_kgm2: float
    roll_stiffness_nm_per_rad: float
    roll_damping_nms_per_rad: float
    roll_stiffness_front_fraction: float
    wheel_radius_m: float
    wheel_inertia_kgm2: float
    steering_ratio: float
    rolling_resistance_coeff: float
    tire: TireParams
    brake_time_constant_s: float
    max_power_w: float
    max_wheel_torque_nm: float
    front_torque_fraction: float
    speed_gain_n_per_mps: float


class Inputs(NamedTuple):
    """What acts on the plant during one step; arrays with a leading run dimension.

    road_wheel_angle_rad : (n,) front road-wheel angle, both front wheels [rad]
    brake_torque_nm : (n, 4) brake torque at each wheel, >= 0 [N*m]
    drive_torque_nm : (n, 4) drive torque at each wheel [N*m]
    mu : (n,) road friction coefficient [-]
    ax_mps2, ay_mps2 : (n,) body accelerations of the previous step [m/s^2], used for the
        quasi-static load transfer (one-step lag breaks the algebraic loop)
    """

    road_wheel_angle_rad: np.ndarray
    brake_torque_nm: np.ndarray
    drive_torque_nm: np.ndarray
    mu: np.ndarray
    ax_mps2: np.ndarray
    ay_mps2: np.ndarray


class Derived(NamedTuple):
    """Quantities the right-hand side computes on the way (outputs, not states)."""

    ax_mps2: np.ndarray        # (n,) longitudinal acceleration of the CG, v_x_dot - v_y r [m/s^2]
    ay_mps2: np.ndarray        # (n,) lateral acceleration of the CG, v_y_dot + v_x r [m/s^2]
    side_slip_rad: np.ndarray  # (n,) body side slip atan(v_y/v_x) [rad]
    side_slip_rate_rad_s: np.ndarray  # (n,) its time derivative [rad/s]
    slip_angle_rad: np.ndarray  # (n, 4)
    slip_ratio: np.ndarray      # (n, 4)
    fz_n: np.ndarray            # (n, 4)
    fx_n: np.ndarray            # (n, 4) wheel-frame longitudinal tire forces
    fy_n: np.ndarray            # (n, 4) wheel-frame lateral tire forces


def per_wheel(value):
    """A per-run parameter ((n,) array or float) shaped to broadcast against (n, 4) arrays."""
    return np.asarray(value, float)[..., None] if np.ndim(value) else value


def wheel_positions(p: VehicleParams):
    """Contact-point coordinates in body axes [m]: (x_i, y_i), each shaped (4,) or (n, 4)."""
    lf, lr, half = np.asarray(p.lf_m), np.asarray(p.lr_m), 0.5 * np.asarray(p.track_m)
    x = np.stack(np.broadcast_arrays(lf, lf, -lr, -lr), axis=-1)
    y = np.stack(np.broadcast_arrays(half, -half, half, -half), axis=-1)
    return x, y


class Geometry(NamedTuple):
    """Constant quantities of a parameter set, computed once per simulation by :func:`geometry`."""

    minv: np.ndarray   # (3, 3) or (n, 3, 3) inverse mass matrix
    xi: np.ndarray     # (4,) or (n, 4) contact-point x [m]
    yi: np.ndarray     # (4,) or (n, 4) contact-point y [m]


def geometry(p: VehicleParams) -> Geometry:
    """The :class:`Geometry` of ``p``."""
    xi, yi = wheel_positions(p)
    return Geometry(mass_matrix_inverse(p), xi, yi)


def mass_matrix_inverse(p: VehicleParams):
    """Inverse of the constant mass matrix coupling (v_y_dot, r_dot, phi_ddot), eqs. 3.4, 3.5, 3.7.

    Rows: lateral force (3.4) ``m v_y_dot - m_s h_s phi_ddot``; yaw moment (3.5)
    ``I_zz r_dot - I_xz phi_ddot``; roll moment about the roll axis (3.7)
    ``I_xx phi_ddot - m_s h_s v_y_dot - I_xz r_dot``. Returned shaped (3, 3) or (n, 3, 3).
    """
    m, ms = np.asarray(p.mass_kg, float), np.asarray(p.sprung_mass_kg, float)
    hs = np.asarray(p.cg_height_m, float) - np.asarray(p.roll_axis_height_m, float)
    izz, ixx, ixz = (np.asarray(v, float) for v in (p.yaw_inertia_kgm2, p.roll_inertia_kgm2,
                                                      p.roll_yaw_product_kgm2))
    m, ms, hs, izz, ixx, ixz = np.broadcast_arrays(m, ms, hs, izz, ixx, ixz)
    zero = np.zeros_like(m)
    mm = np.stack([
        np.stack([m, zero, -ms * hs], -1),
        np.stack([zero, izz, -ixz], -1),
        np.stack([-ms * hs, -ixz, ixx], -1),
    ], -2)
    return np.linalg.inv(mm)


def initial_state(n_runs: int, speed_mps, p: VehicleParams) -> np.ndarray:
    """Straight-line state at ``speed_mps`` [m/s] with freely rolling wheels."""
    x = np.zeros((n_runs, N_STATES))
    x[:, VX] = speed_mps
    x[:, WHEELS] = (np.broadcast_to(speed_mps, (n_runs,)) / np.broadcast_to(p.wheel_radius_m, (n_runs,)))[:, None]
    return x


def rhs(t, x, u: Inputs, p: VehicleParams, geom: Geometry):
    """Right-hand side of the 8-DOF model, ``(t, x, u, params)`` order.

    Parameters
    ----------
    t : time [s] (the model is time invariant; kept for the common signature)
    x : (n, N_STATES) state, columns as the module constants
    u : :class:`Inputs`
    p : :class:`VehicleParams`
    geom : :func:`geometry` of ``p`` (constant, computed once per simulation)

    Returns
    -------
    dx : (n, N_STATES) time derivative of the state
    jac_wheels : (n, 4) d(omega_dot)/d(omega) of each wheel [1/s], an upper bound used by the
        linearly implicit step that keeps the stiff wheel spin stable at any step size
    derived : :class:`Derived`
    """
    vx, vy, r = x[:, VX], x[:, VY], x[:, R]
    phi, phid = x[:, PHI], x[:, PHI_DOT]
    omega = x[:, WHEELS]
    psi = x[:, PSI]
    xi, yi = geom.xi, geom.yi
    radius = per_wheel(p.wheel_radius_m)

    # Steer angle of each wheel: the AFS correction is already in the front road-wheel angle,
    # both front wheels alike (thesis section 4.6; no Ackermann).
    delta = np.zeros_like(omega)
    delta[:, 0] = u.road_wheel_angle_rad
    delta[:, 1] = u.road_wheel_angle_rad
    cos_d, sin_d = np.cos(delta), np.sin(delta)

    # Contact-point velocities in body axes, then in wheel axes.
    v_bx = vx[:, None] - r[:, None] * yi
    v_by = vy[:, None] + r[:, None] * xi
    v_long = v_bx * cos_d + v_by * sin_d
    v_lat = -v_bx * sin_d + v_by * cos_d
    v_den = np.maximum(np.abs(v_long), V_SLIP_FLOOR_MPS)
    alpha = np.arctan2(v_lat, v_den)                   # slip angle (eqs. 3.1-3.2, large-angle form)
    kappa = (omega * radius - v_long) / v_den          # slip ratio

    fz = wheel_loads(u.ax_mps2, u.ay_mps2, phi, phid, p)
    fx_w, fy_w = tire_forces(kappa, alpha, fz, u.mu[:, None], p.tire)

    # Tire forces in body axes and their resultants.
    fx_b = fx_w * cos_d - fy_w * sin_d
    fy_b = fx_w * sin_d + fy_w * cos_d
    sum_fx = fx_b.sum(axis=1)
    sum_fy = fy_b.sum(axis=1)
    sum_mz = (xi * fy_b - yi * fx_b).sum(axis=1)

    m = p.mass_kg
    ms = p.sprung_mass_kg
    hs = p.cg_height_m - p.roll_axis_height_m
    # Eqs. 3.4, 3.5, 3.7 solved together for (v_y_dot, r_dot, phi_ddot).
    b_lat = sum_fy - m * vx * r
    b_yaw = sum_mz
    b_roll = (ms * hs * vx * r + ms * G * hs * np.sin(phi)
              - p.roll_stiffness_nm_per_rad * phi - p.roll_damping_nms_per_rad * phid)
    mi = geom.minv
    vy_dot = mi[..., 0, 0] * b_lat + mi[..., 0, 1] * b_yaw + mi[..., 0, 2] * b_roll
    r_dot = mi[..., 1, 0] * b_lat + mi[..., 1, 1] * b_yaw + mi[..., 1, 2] * b_roll
    phi_ddot = mi[..., 2, 0] * b_lat + mi[..., 2, 1] * b_yaw + mi[..., 2, 2] * b_roll
    # Eq. 3.6: longitudinal motion.
    vx_dot = sum_fx / m + vy * r - (ms * hs / m) * r * phid

    # Eq. 3.8: wheel spin. Rolling resistance and brake torque oppose the spin and fade out
    # smoothly through zero wheel speed (no chatter at standstill).
    iw = per_wheel(p.wheel_inertia_kgm2)
    fr = per_wheel(p.rolling_resistance_coeff)
    smooth = np.tanh(omega / OMEGA_SMOOTH_RAD_S)
    t_resist = (u.brake_torque_nm + fr * fz * radius) * smooth
    omega_dot = (u.drive_torque_nm - radius * fx_w - t_resist) / iw
    # Upper bound of the wheel's self-coupling: tire slip stiffness plus the smoothed torques.
    d_smooth = (1.0 - smooth * smooth) / OMEGA_SMOOTH_RAD_S
    jac_wheels = -(radius * radius * longitudinal_slip_stiffness(fz, p.tire) / v_den
                   + (u.brake_torque_nm + fr * fz * radius) * d_smooth) / iw

    cpsi, spsi = np.cos(psi), np.sin(psi)
    dx = np.empty_like(x)
    dx[:, VX] = vx_dot
    dx[:, VY] = vy_dot
    dx[:, R] = r_dot
    dx[:, PHI] = phid
    dx[:, PHI_DOT] = phi_ddot
    dx[:, WHEELS] = omega_dot
    dx[:, X] = vx * cpsi - vy * spsi
    dx[:, Y] = vx * spsi + vy * cpsi
    dx[:, PSI] = r

    speed2 = np.maximum(vx * vx + vy * vy, 1e-6)
    derived = Derived(
        ax_mps2=vx_dot - vy * r,
        ay_mps2=vy_dot + vx * r,
        side_slip_rad=np.arctan2(vy, vx),
        side_slip_rate_rad_s=(vx * vy_dot - vy * vx_dot) / speed2,
        slip_angle_rad=alpha,
        slip_ratio=kappa,
        fz_n=fz,
        fx_n=fx_w,
        fy_n=fy_w,
    )
    return dx, jac_wheels, derived


def params_from_config(v) -> VehicleParams:
    """Build :class:`VehicleParams` (SI) from a validated vehicle config model."""
    from .tire import make_tire_params

    t = v.tire
    return VehicleParams(
        mass_kg=v.mass_kg,
        sprung_mass_kg=v.sprung_mass_kg,
        lf_m=v.lf_m,
        lr_m=v.lr_m,
        track_m=v.track_m,
        cg_height_m=v.cg_height_m,
        roll_axis_height_m=v.roll_axis_height_m,
        roll_inertia_kgm2=v.roll_inertia_kgm2,
        yaw_inertia_kgm2=v.yaw_inertia_kgm2,
        roll_yaw_product_kgm2=v.roll_yaw_product_kgm2,
        roll_stiffness_nm_per_rad=v.roll_stiffness_nm_per_rad,
        roll_damping_nms_per_rad=v.roll_damping_nms_per_rad,
        roll_stiffness_front_fraction=v.roll_stiffness_front_fraction,
        wheel_radius_m=v.wheel_radius_m,
        wheel_inertia_kgm2=v.wheel_inertia_kgm2,
        steering_ratio=v.steering_ratio,
        rolling_resistance_coeff=v.rolling_resistance_coeff,
        tire=make_tire_params(
            t.nominal_load_n, t.cornering_stiffness_per_load, t.cornering_stiffness_load_shape,
            t.lateral_shape_c, t.lateral_curvature_e, t.longitudinal_slip_stiffness_per_load,
            t.longitudinal_shape_c, t.longitudinal_curvature_e, t.load_sensitivity,
            t.peak_friction_scale),
        brake_time_constant_s=v.brake.time_constant_s,
        max_power_w=v.powertrain.max_power_w,
        max_wheel_torque_nm=v.powertrain.max_wheel_torque_nm,
        front_torque_fraction=v.powertrain.front_torque_fraction,
        speed_gain_n_per_mps=v.powertrain.speed_gain_n_per_mps,
    )
