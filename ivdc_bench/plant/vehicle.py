"""The default plant: the 8-DOF nonlinear vehicle of thesis section 3.2 (eqs. 3.4-3.8).

Degrees of freedom: longitudinal and lateral velocity, yaw, roll, and the spin of the four
wheels; plus global position and heading for the trajectory. The plant is the thesis's 8-DOF
model made complete enough to show what the homologation tests exist for (``docs/model.md``):
Magic Formula tires with combined slip and load sensitivity (:mod:`ivdc_bench.plant.tire`),
lateral and longitudinal load transfer (:mod:`ivdc_bench.plant.load_transfer`), roll dynamics,
brake and drive torque on each wheel.

Sign convention (ISO 8855, written once here and in the package docstring): body axes x
forward, y left, z up. Positive road-wheel angle steers left; positive yaw rate turns left;
positive roll angle ``phi`` lowers the right side (the body leans right in a left turn);
the sprung mass's centre then sits ``-h_s*phi`` to the side of the roll axis.

Wheel order everywhere: 0 = front left (LF), 1 = front right (RF), 2 = rear left (LR),
3 = rear right (RR), as in the thesis's Appendix C.

:class:`VehicleParams` holds the parameters as the config gives them (SI; a field may be an
``(n,)`` array of per-run values); :func:`record` turns them into the plant's parameter record
with every derived constant computed once; :func:`rhs` is the right-hand side of one run.

References
----------
[1] W. Jung, MASc thesis, University of Windsor, 2020, eqs. 3.4-3.8, Table 3.1.
[2] R. Rajamani, *Vehicle Dynamics and Control*, 2nd ed., Springer, 2012, ch. 2-3, 13.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._kernels.elementary import atan
from .._kernels.jit import inlined_kernel, kernel, plain
from .._kernels.records import memoised, record_array
from ..controller.references import understeer_coefficient
from ..units import DEG, G
from . import driver, load_transfer
from .actuators import brake_lag_factor
from .load_transfer import wheel_loads
from .steering import compliance_steer
from .tire import TireParams, longitudinal_slip_stiffness, tire_forces

# State columns.
VX, VY, R, PHI, PHI_DOT, W_FL, W_FR, W_RL, W_RR, X, Y, PSI = range(12)
WHEELS = slice(W_FL, W_RR + 1)
N_STATES = 12
STATE_NAMES = ("vx", "vy", "yaw_rate", "roll", "roll_rate", "omega_fl", "omega_fr",
               "omega_rl", "omega_rr", "x", "y", "heading")

# Derived outputs of :func:`rhs` (what the recorder and the next step need), by index:
# CG accelerations (total tire force over mass), body side slip and its rate, the body-fixed
# accelerometer, the front axle's lateral force, the compliance and roll steer angle, and per
# wheel the slip angle, load and lateral force.
D_AX, D_AY, D_BETA, D_BETA_RATE, D_AY_SENSOR, D_FY_FRONT, D_COMPLIANCE_STEER = range(7)
D_ALPHA, D_FZ, D_FY, D_FX = 7, 11, 15, 19      # + wheel index
#: The derived outputs the plant's algebraic loops take from the steps before (:func:`extrapolate_lagged`).
LAGGED = (D_AX, D_AY, D_FY_FRONT)
N_DERIVED = 23
# Rows of the per-wheel scratch array of :func:`rhs`, ``(N_WHEEL_ROWS, 4)``.
W_FZ, W_INV_VDEN, W_VLAT, W_KAPPA, W_ALPHA, W_SMOOTH, W_KY_SCALE, W_FX, W_FY, W_COS, W_SIN = range(11)
N_WHEEL_ROWS = 11


@kernel
def extrapolate_lagged(prev, prev2, lagged):
    """The inputs of the plant's algebraic loops for this step, into ``lagged``.

    The quasi-static load transfer needs the CG accelerations and the compliance steer the
    front axle's lateral force, both outputs of the same step. The loops are broken by taking
    them from the steps before, extrapolated linearly, ``u_n = 2 u_(n-1) - u_(n-2)``: second-order
    accurate like the integrator (a plain one-step lag is first order and made the whole step
    first order). Stable for the loops' gains: the compliance-steer loop's is at most the
    compliance times the front axle's cornering stiffness (about 0.25 on the default car), the
    load transfer's smaller. ``prev`` / ``prev2`` are the ``D_*`` outputs of the last two steps.
    """
    for k in LAGGED:
        lagged[k] = 2.0 * prev[k] - prev2[k]


@kernel
def shift_lagged(out, prev, prev2):
    """After a step, for the :data:`LAGGED` outputs: the step's derived outputs ``out`` become
    the last step's (``prev``), and those the step before's (``prev2``)."""
    for k in LAGGED:
        prev2[k] = prev[k]
        prev[k] = out[k]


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
    cornering_stiffness_scale_front: float   # the front tires' cornering stiffness x this [-]
    cornering_stiffness_scale_rear: float    # the rear tires'
    compliance_steer_rad_per_n: float        # front compliance steer per N of front lateral force
    roll_steer_front_rad_per_rad: float      # front roll steer per rad of roll
    brake_time_constant_s: float
    brake_max_torque_nm: float
    max_power_w: float
    max_wheel_torque_nm: float
    front_torque_fraction: float
    speed_gain_n_per_mps: float
    #: The road's bank under the car [rad] (``road.bank_deg``; positive: right side lower). A road
    #: property the plant's record carries, so that the right-hand side keeps its arguments.
    road_bank_rad: float = 0.0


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


@memoised
def record(p: VehicleParams, n: int, dt_s: float) -> np.recarray:
    """The ``(n,)`` plant record: body constants, load transfer (:func:`load_transfer.fields`),
    driver (:func:`driver.fields`) and brake actuator, each computed once.

    Body fields: mass_kg, sprung_moment_kg_m (m_s h_s), sprung_moment_per_mass_m (m_s h_s / m),
    minv_RC (the inverse mass matrix, row R, column C, of :func:`mass_matrix_inverse`), lf_m,
    lr_m, half_track_m, wheel_radius_m, wheel_inertia_kgm2, rolling_resistance_coeff,
    steering_ratio, ky_scale_front / ky_scale_rear (the axles' cornering-stiffness scales),
    compliance_steer_rad_per_n, roll_steer_front_rad_per_rad, sprung_height_m (h_s, the sprung
    mass's CG over the roll axis); road: road_bank_rad and bank_gravity_mps2 (``g sin(bank)``);
    brake: brake_lag_factor (per step of ``dt_s``), brake_max_torque_nm.
    """
    hs = np.asarray(p.cg_height_m, float) - np.asarray(p.roll_axis_height_m, float)
    sprung_moment = np.asarray(p.sprung_mass_kg, float) * hs
    minv = mass_matrix_inverse(p)
    body = {
        "mass_kg": p.mass_kg, "sprung_moment_kg_m": sprung_moment,
        "sprung_moment_per_mass_m": sprung_moment / np.asarray(p.mass_kg, float),
        **{f"minv_{a}{b}": minv[..., a, b] for a in range(3) for b in range(3)},
        "lf_m": p.lf_m, "lr_m": p.lr_m, "half_track_m": 0.5 * np.asarray(p.track_m, float),
        "wheel_radius_m": p.wheel_radius_m, "wheel_inertia_kgm2": p.wheel_inertia_kgm2,
        "rolling_resistance_coeff": p.rolling_resistance_coeff, "steering_ratio": p.steering_ratio,
        "ky_scale_front": p.cornering_stiffness_scale_front, "ky_scale_rear": p.cornering_stiffness_scale_rear,
        "compliance_steer_rad_per_n": p.compliance_steer_rad_per_n,
        "roll_steer_front_rad_per_rad": p.roll_steer_front_rad_per_rad,
        "sprung_height_m": hs,
        "road_bank_rad": p.road_bank_rad, "bank_gravity_mps2": G * np.sin(np.asarray(p.road_bank_rad, float)),
        "brake_lag_factor": brake_lag_factor(dt_s, p.brake_time_constant_s),
        "brake_max_torque_nm": p.brake_max_torque_nm,
    }
    return record_array({**load_transfer.fields(p), **driver.fields(p), **body}, n)


def initial_state(n_runs: int, speed_mps, p: VehicleParams) -> np.ndarray:
    """Straight-line state at ``speed_mps`` [m/s] with freely rolling wheels, ``(n_runs, N_STATES)``."""
    x = np.zeros((n_runs, N_STATES))
    x[:, VX] = speed_mps
    x[:, WHEELS] = (np.broadcast_to(speed_mps, (n_runs,)) / np.broadcast_to(p.wheel_radius_m, (n_runs,)))[:, None]
    return x


@kernel
def rhs(x, road_wheel_angle_rad, brake_nm, drive_total_nm, mu, lagged, p, t, dx, jac, out, ws, relaxed=None,
        mu_wheels=None):
    """Right-hand side of the 8-DOF model for one run (eqs. 3.4-3.8), written into ``dx``.

    Parameters
    ----------
    x : (N_STATES,) state, columns as the module constants
    road_wheel_angle_rad : front road-wheel angle of the steering system, both front wheels
        (AFS correction included; thesis section 4.6, no Ackermann); the tires see it changed
        by compliance and roll steer (:mod:`ivdc_bench.plant.steering`); the rear wheels are not steered
    brake_nm : (4,) brake torque at each wheel, >= 0 [N m]
    drive_total_nm : total drive torque [N m], split by the driver's wheel shares
    mu : road friction coefficient [-]
    lagged : (N_DERIVED,) the inputs of the algebraic loops (:func:`extrapolate_lagged`): the CG
        accelerations for the quasi-static load transfer (``D_AX``, ``D_AY``) and the front
        axle's lateral force for the compliance steer (``D_FY_FRONT``)
    p, t : the plant record (:func:`record`) and the tire record (:func:`ivdc_bench.plant.tire.record`)
    dx : (N_STATES,) out: time derivative of the state
    jac : (4,) out: an upper bound of d(omega_dot)/d(omega) of each wheel [1/s], used by the
        linearly implicit step that keeps the stiff wheel spin stable at any step size
    out : (N_DERIVED,) out: the derived outputs (``D_*``)
    ws : scratch, ``(N_WHEEL_ROWS, 4)``
    relaxed : None (the tires make force the instant slip changes), or ``(16,)``: the tires' lagged
        slips (the relaxation lengths' states, :func:`ivdc_bench.plant.tire.relaxed_slip`), slip
        ratios then slip angles of the four wheels, which the tire forces take; the steady-state
        slips of the step are written into its entries 8-15 (the lag's input)
    mu_wheels : None (``mu`` under every wheel), or ``(4,)``: the road friction under each wheel
        (a mu-split), each tire's forces then evaluated with its own

    In three stages: :func:`wheel_slips` (the tires' inputs), the tire forces
    (:func:`ivdc_bench.plant.tire.tire_forces`), :func:`body_derivatives` (the rest), the first and
    the last inlined here (one function for the optimiser, as before the split); the lanes prototype
    of issue 32 (``benchmarks/lanes_loop.py``) calls the same stages with the tire forces of a whole
    batch in one call.
    """
    wheel_slips(x, road_wheel_angle_rad, lagged, p, out, ws, relaxed)
    if mu_wheels is None:
        tire_forces(ws[W_KAPPA], ws[W_ALPHA], ws[W_FZ], mu, t, ws[W_KY_SCALE], ws[W_FX], ws[W_FY])
    else:
        for w in range(4):
            tire_forces(ws[W_KAPPA, w:w + 1], ws[W_ALPHA, w:w + 1], ws[W_FZ, w:w + 1], mu_wheels[w], t,
                        ws[W_KY_SCALE, w:w + 1], ws[W_FX, w:w + 1], ws[W_FY, w:w + 1])
    body_derivatives(x, brake_nm, drive_total_nm, p, t, dx, jac, out, ws)


@inlined_kernel
def wheel_slips(x, road_wheel_angle_rad, lagged, p, out, ws, relaxed):
    """The first stage of :func:`rhs`: the tires' inputs of the step into ``ws`` (loads ``W_FZ``,
    slips ``W_KAPPA`` and ``W_ALPHA``, or the lagged ones of ``relaxed``, each wheel's cornering
    stiffness scale ``W_KY_SCALE``, its steer angle's cosine and sine ``W_COS``, ``W_SIN``, the
    spin smoothing ``W_SMOOTH``, the slips' denominator ``W_INV_VDEN``) and the compliance and roll
    steer into ``out[D_COMPLIANCE_STEER]`` (arguments as :func:`rhs`'s)."""
    vx, vy, r = x[VX], x[VY], x[R]
    phi, phid = x[PHI], x[PHI_DOT]
    radius = p.wheel_radius_m
    steer = compliance_steer(lagged[D_FY_FRONT], phi, p.compliance_steer_rad_per_n, p.roll_steer_front_rad_per_rad)
    delta_f = road_wheel_angle_rad + steer
    cos_f, sin_f = math.cos(delta_f), math.sin(delta_f)
    wheel_loads(lagged[D_AX], lagged[D_AY], phi, phid, p, ws[W_FZ])
    # Stage by stage over the four wheels (slips, then tire forces, then resultants): the same
    # equations, but consecutive library calls are independent and overlap in the CPU.
    for w in range(4):
        # Contact-point velocity in body axes, then in wheel axes; slips (eqs. 3.1-3.2, large-angle form).
        cos_d, sin_d = (cos_f, sin_f) if w < 2 else (1.0, 0.0)
        ws[W_COS, w], ws[W_SIN, w] = cos_d, sin_d
        v_bx = vx - r * (p.half_track_m if w % 2 == 0 else -p.half_track_m)
        v_by = vy + r * (p.lf_m if w < 2 else -p.lr_m)
        v_long = v_bx * cos_d + v_by * sin_d
        inv_den = 1.0 / max(abs(v_long), V_SLIP_FLOOR_MPS)
        ws[W_INV_VDEN, w] = inv_den
        ws[W_VLAT, w] = -v_bx * sin_d + v_by * cos_d
        ws[W_KAPPA, w] = (x[W_FL + w] * radius - v_long) * inv_den
    for w in range(ws.shape[1]):    # (no library call: the four arctangents run in SIMD lanes)
        ws[W_ALPHA, w] = atan(ws[W_VLAT, w] * ws[W_INV_VDEN, w])    # the denominator is positive
    if relaxed is not None:
        for w in range(4):
            relaxed[8 + w], relaxed[12 + w] = ws[W_KAPPA, w], ws[W_ALPHA, w]
            ws[W_KAPPA, w], ws[W_ALPHA, w] = relaxed[w], relaxed[4 + w]
    for w in range(4):
        ws[W_SMOOTH, w] = math.tanh(x[W_FL + w] / OMEGA_SMOOTH_RAD_S)
        ws[W_KY_SCALE, w] = p.ky_scale_front if w < 2 else p.ky_scale_rear
    out[D_COMPLIANCE_STEER] = steer


@inlined_kernel
def body_derivatives(x, brake_nm, drive_total_nm, p, t, dx, jac, out, ws):
    """The last stage of :func:`rhs`: from the tire forces in ``ws`` (``W_FX``, ``W_FY``) and the
    first stage's rows, the state derivative ``dx``, the wheels' self-coupling bounds ``jac`` and
    the derived outputs ``out`` (arguments as :func:`rhs`'s)."""
    vx, vy, r = x[VX], x[VY], x[R]
    phi, phid = x[PHI], x[PHI_DOT]
    radius = p.wheel_radius_m
    sum_fx = 0.0
    sum_fy = 0.0
    sum_mz = 0.0
    for w in range(4):
        cos_d, sin_d = ws[W_COS, w], ws[W_SIN, w]
        fz, fx_w, fy_w = ws[W_FZ, w], ws[W_FX, w], ws[W_FY, w]
        # Tire forces in body axes and their resultants.
        fx_b = fx_w * cos_d - fy_w * sin_d
        fy_b = fx_w * sin_d + fy_w * cos_d
        sum_fx += fx_b
        sum_fy += fy_b
        sum_mz += (p.lf_m if w < 2 else -p.lr_m) * fy_b - (p.half_track_m if w % 2 == 0 else -p.half_track_m) * fx_b
        # Eq. 3.8: wheel spin. Rolling resistance and brake torque oppose the spin and fade out
        # smoothly through zero wheel speed (no chatter at standstill).
        share = p.front_wheel_share if w < 2 else p.rear_wheel_share
        smooth = ws[W_SMOOTH, w]
        t_resist = brake_nm[w] + p.rolling_resistance_coeff * fz * radius
        dx[W_FL + w] = (share * drive_total_nm - radius * fx_w - t_resist * smooth) / p.wheel_inertia_kgm2
        # Upper bound of the wheel's self-coupling: tire slip stiffness plus the smoothed torques.
        d_smooth = (1.0 - smooth * smooth) / OMEGA_SMOOTH_RAD_S
        jac[w] = -(radius * radius * longitudinal_slip_stiffness(fz, t) * ws[W_INV_VDEN, w]
                   + t_resist * d_smooth) / p.wheel_inertia_kgm2
        out[D_ALPHA + w] = ws[W_ALPHA, w]
        out[D_FZ + w] = fz
        out[D_FY + w] = fy_w
        out[D_FX + w] = fx_w

    m = p.mass_kg
    # Eqs. 3.4, 3.5, 3.7 solved together for (v_y_dot, r_dot, phi_ddot); on a banked road gravity
    # has the lateral component -g sin(bank) and tilts the sprung mass by bank + roll.
    b_lat = sum_fy - m * vx * r - m * p.bank_gravity_mps2
    b_yaw = sum_mz
    b_roll = (p.sprung_moment_kg_m * (vx * r + G * math.sin(phi + p.road_bank_rad))
              - p.roll_stiffness_nm_per_rad * phi - p.roll_damping_nms_per_rad * phid)
    vy_dot = p.minv_00 * b_lat + p.minv_01 * b_yaw + p.minv_02 * b_roll
    r_dot = p.minv_10 * b_lat + p.minv_11 * b_yaw + p.minv_12 * b_roll
    phi_ddot = p.minv_20 * b_lat + p.minv_21 * b_yaw + p.minv_22 * b_roll
    # Eq. 3.6: longitudinal motion.
    vx_dot = sum_fx / m + vy * r - p.sprung_moment_per_mass_m * r * phid

    cos_psi, sin_psi = math.cos(x[PSI]), math.sin(x[PSI])
    dx[VX] = vx_dot
    dx[VY] = vy_dot
    dx[R] = r_dot
    dx[PHI] = phid
    dx[PHI_DOT] = phi_ddot
    dx[X] = vx * cos_psi - vy * sin_psi
    dx[Y] = vx * sin_psi + vy * cos_psi
    dx[PSI] = r

    out[D_AX] = sum_fx / m                                    # CG accelerations: total force / mass
    out[D_AY] = sum_fy / m
    out[D_BETA] = math.atan2(vy, vx)
    out[D_BETA_RATE] = (vx * vy_dot - vy * vx_dot) / max(vx * vx + vy * vy, 1e-6)
    # A lateral accelerometer fixed to the body at the sprung mass's CG: its acceleration
    # (v_y' + v_x r - h_s phi'') along the rolled body axis, plus the gravity the roll and the
    # road's bank tilt into it (it reads the specific force: g sin(bank) on a bank at rest).
    out[D_AY_SENSOR] = ((vy_dot + vx * r - p.sprung_height_m * phi_ddot) * math.cos(phi)
                        + G * math.sin(phi + p.road_bank_rad))
    out[D_FY_FRONT] = ws[W_FY, 0] + ws[W_FY, 1]


@kernel
def roll_gradient(sprung_mass_kg, sprung_height_m, roll_stiffness_nm_per_rad):
    """Steady-state roll angle per lateral acceleration [rad per m/s^2]: the roll equation (3.7)
    in a steady turn, ``K_phi phi = m_s h_s (a_y + g phi)`` (small roll), so
    ``phi / a_y = m_s h_s / (K_phi - m_s g h_s)``."""
    moment = sprung_mass_kg * sprung_height_m
    return moment / (roll_stiffness_nm_per_rad - moment * G)


@kernel
def linear_understeer_gradient(mass_kg, lf_m, lr_m, cf_n_per_rad, cr_n_per_rad, compliance_rad_per_n,
                               roll_steer_rad_per_rad, roll_gradient_rad_per_mps2):
    """The plant's understeer gradient in its linear range [rad per m/s^2], ``K = d delta / d a_y``
    beyond the Ackermann angle ``L / R`` (the circle test's quantity):

    ``K = m (l_r C_r - l_f C_f) / (2 L C_f C_r) + c m l_r / L + e R_phi``

    the bicycle of per-tire cornering stiffnesses ``C_f``, ``C_r`` (eq. 4.4), the front compliance
    steer ``c`` [rad/N] times the front axle's share of the lateral force ``m a_y l_r / L``, and the
    front roll steer ``e`` [rad/rad] times the roll gradient ``R_phi`` (:func:`roll_gradient`);
    both steers turn the wheels out of the turn (:mod:`ivdc_bench.plant.steering`)."""
    bicycle = understeer_coefficient(mass_kg, lf_m, lr_m, cf_n_per_rad, cr_n_per_rad)
    return (bicycle + compliance_rad_per_n * mass_kg * lr_m / (lf_m + lr_m)
            + roll_steer_rad_per_rad * roll_gradient_rad_per_mps2)


def plant_roll_gradient(p: VehicleParams) -> float:
    """:func:`roll_gradient` of a plant [rad per m/s^2] (floats: the nominal vehicle)."""
    return float(plain(roll_gradient)(float(p.sprung_mass_kg), float(p.cg_height_m) - float(p.roll_axis_height_m),
                                      float(p.roll_stiffness_nm_per_rad)))


def plant_cornering_stiffnesses(p: VehicleParams) -> tuple[float, float]:
    """``(C_f, C_r)``: a front and a rear tire's cornering stiffness at the static axle loads,
    scaled per axle as the plant scales them [N/rad] (floats: the nominal vehicle)."""
    from .load_transfer import static_axle_loads
    from .tire import cornering_stiffness
    from .tire import record as tire_record

    fz_f, fz_r = static_axle_loads(p)
    rec = tire_record(p.tire)[0]
    k_y = plain(cornering_stiffness)
    return (float(p.cornering_stiffness_scale_front) * float(k_y(float(fz_f), rec)),
            float(p.cornering_stiffness_scale_rear) * float(k_y(float(fz_r), rec)))


def plant_understeer_gradient(p: VehicleParams) -> float:
    """:func:`linear_understeer_gradient` of a plant [rad per m/s^2]: its tires' cornering
    stiffness at the static axle loads (:func:`plant_cornering_stiffnesses`), its compliance
    and roll steer, its roll gradient (floats: the nominal vehicle)."""
    cf, cr = plant_cornering_stiffnesses(p)
    return float(plain(linear_understeer_gradient)(
        float(p.mass_kg), float(p.lf_m), float(p.lr_m), cf, cr, float(p.compliance_steer_rad_per_n),
        float(p.roll_steer_front_rad_per_rad), plant_roll_gradient(p)))


def params_from_config(v, road=None) -> VehicleParams:
    """Build :class:`VehicleParams` (SI) from a validated vehicle config model and, when given,
    the road config (its bank; none: a level road)."""
    from .load_transfer import static_axle_loads
    from .tire import cornering_stiffness, make_tire_params
    from .tire import record as tire_record

    t = v.tire
    tire = make_tire_params(
        t.nominal_load_n, t.cornering_stiffness_per_load, t.cornering_stiffness_load_shape,
        t.lateral_shape_c, t.lateral_curvature_e, t.longitudinal_slip_stiffness_per_load,
        t.longitudinal_shape_c, t.longitudinal_curvature_e, t.load_sensitivity, t.peak_friction_scale)
    scale_f = scale_r = 1.0
    if t.axle_cornering_stiffness_n_per_rad is not None:   # calibrated at each axle's static load
        fz_f, fz_r = static_axle_loads(v)
        rec = tire_record(tire)[0]
        k_y = plain(cornering_stiffness)   # two values: no compiled call (a compile on a cold cache)
        scale_f = float(t.axle_cornering_stiffness_n_per_rad[0] / k_y(fz_f, rec))
        scale_r = float(t.axle_cornering_stiffness_n_per_rad[1] / k_y(fz_r, rec))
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
        tire=tire,
        cornering_stiffness_scale_front=scale_f,
        cornering_stiffness_scale_rear=scale_r,
        compliance_steer_rad_per_n=v.front_compliance_steer_deg_per_kn * DEG / 1000.0,
        roll_steer_front_rad_per_rad=v.front_roll_steer_deg_per_deg,
        brake_time_constant_s=v.brake.time_constant_s,
        brake_max_torque_nm=v.brake.max_torque_nm,
        max_power_w=v.powertrain.max_power_w,
        max_wheel_torque_nm=v.powertrain.max_wheel_torque_nm,
        front_torque_fraction=v.powertrain.front_torque_fraction,
        speed_gain_n_per_mps=v.powertrain.speed_gain_n_per_mps,
        road_bank_rad=0.0 if road is None else road.bank_deg * DEG,
    )
