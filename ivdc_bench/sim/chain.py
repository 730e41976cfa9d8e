"""The ESC's hardware chain in the loop: sensors, bus latency, the ECU's estimates.

The ideal chain (``Settings.hardware`` None, the thesis's bench) is no code at all: the loop's
``chain`` argument is None and numba compiles the loop without these kernels. A realistic chain
(:class:`HardwareChain`, from ``controller.hardware``; :mod:`ivdc_bench.config.schema_hardware`)
is a per-run record (:func:`record`) and a block of the runs' float state after the loop's own
(columns ``C_*`` from :data:`K_CHAIN`), and these stages of the step:

1. at the start of every step, :func:`sense_state`: the gyro's filter takes the yaw rate of the
   step, each wheel's angle its turn since the step before (trapezoidal), for the tone wheels;
2. at an ECU period, :func:`ecu_sample`: every sensor's reading (:mod:`ivdc_bench.plant.sensors`:
   filter, scale error, bias, noise, quantisation; the steering-angle sensor; the wheel speeds from
   the teeth counted in the period), each through its bus latency (a ring buffer of whole ECU
   periods), and the reference speed from the delayed wheel speeds; the ECU reads these
   (``C_M_*``), a controller of the interface too (its stage calls :func:`sample_runs`);
3. after the plant's right-hand side, :func:`sense_derived`: the accelerometers' filters take the
   step's specific forces at their mounting position (lever arms); at an ECU period's step their
   readings, at the step's start, go onto the bus, and the ECU reads them a latency of whole
   periods later, exactly. (It used to read the filters as the step before had left them: one
   integration step old, an error of order dt.) Without a latency the ECU reads before this
   stage, and so still the filters as the step before left them.

The noise of run ``i``'s sample ``m`` is :func:`ivdc_bench._kernels.counter_rng.normal` of the
run's key (the config's seed and its label), its sensor's stream and ``m``: the same whatever the
batch, the thread or the integration step (at a fixed ECU period).
"""

from __future__ import annotations

import math
import zlib
from typing import NamedTuple, Optional

import numpy as np

from .._kernels.counter_rng import normal
from .._kernels.jit import kernel
from .._kernels.records import record_array
from ..plant import abs as ab
from ..plant import brake_hydraulics as bh
from ..plant import sensors as sn
from ..plant import steering_actuator as st
from ..plant import tire as tr
from ..plant import vehicle as veh
from ..plant.actuators import afs_actuator, brake_actuator

#: Longest bus latency of a signal [ECU periods]; the ring buffers hold one more.
MAX_LATENCY_PERIODS = 8
N_BUF = MAX_LATENCY_PERIODS + 1
#: Signals through the bus: handwheel, yaw rate, lateral and longitudinal acceleration, wheel speeds LF..RR.
B_HW, B_R, B_AY, B_AX, B_WS, N_BUS = 0, 1, 2, 3, 4, 8
#: Noise streams of the counter-based generator.
S_GYRO, S_AY, S_AX = 0, 1, 2

# Chain state, columns after the loop's own (``K_CHAIN + C_*``): the filters (gyro, lateral and
# longitudinal accelerometers), the wheels' angles, their spins of the step before, their last
# tooth edges (count, time) now and at the last ECU sample, the reference speed, the last drive
# torque, the step whose start was sensed, the ECU's inputs (handwheel, yaw rate, a_y, a_x, wheel
# speeds LF..RR, speed estimate), the ring buffers.
C_F_R, C_F_AY, C_F_AX = 0, 1, 2
C_THETA = 3
C_OMEGA_PREV = C_THETA + 4
C_EDGES, C_T_EDGE = C_OMEGA_PREV + 4, C_OMEGA_PREV + 8           # the last tooth edge: its count, its time
C_EDGES_TICK, C_T_EDGE_TICK = C_OMEGA_PREV + 12, C_OMEGA_PREV + 16   # that of the last ECU sample
C_VREF = C_OMEGA_PREV + 20
C_DRIVE = C_VREF + 1          # the drive torque of the step before (the engine's, on the bus) [N m]
C_SENSED_K = C_DRIVE + 1
C_M_HW, C_M_R, C_M_AY, C_M_AX, C_M_WS = (C_SENSED_K + 1 + j for j in range(5))
C_M_VX = C_M_WS + 4
C_BUF = C_M_VX + 1
# The brake system: each wheel's cylinder pressure [bar], ABS phase, pressure held, and the ring
# buffer of its pressure requests (the dead time: a request is held over an ECU period, so the
# buffer keeps one entry a period, and the request a dead time ago is the entry of its period).
N_DEAD = 64
C_P = C_BUF + N_BUS * N_BUF
C_ABS, C_HELD, C_WS_PREV = C_P + 4, C_P + 8, C_P + 12
C_DEAD = C_P + 16
# The AFS motor (ivdc_bench.plant.steering_actuator): its angle, its rate, the ring buffer of its commands.
C_AFS_ANGLE = C_DEAD + 4 * N_DEAD
C_AFS_RATE = C_AFS_ANGLE + 1
C_AFS_BUF = C_AFS_ANGLE + 2
# The tires' relaxation (ivdc_bench.plant.tire.relaxed_slip): the lagged slip ratios and slip angles of
# the four wheels, the steady-state ones of the last step (vehicle.rhs's ``relaxed``: its first 16),
# and those of the step before (their slope).
C_RELAX = C_AFS_BUF + N_DEAD
N_RELAX = 24
# The filters' inputs of the step before (gyro, accelerometers; whether the latter are set yet).
C_U_R = C_RELAX + N_RELAX
C_U_AY, C_U_AX, C_U_SET = C_U_R + 1, C_U_R + 2, C_U_R + 3
# The road friction under each wheel of a mu-split run (the runs record's mu_lf ... mu_rr).
C_MU = C_U_R + 4
N_CHAIN_STATE = C_MU + 4


class HardwareChain(NamedTuple):
    """A realistic hardware chain, SI (from ``controller.hardware``). ``gyro``, ``ay``, ``ax``:
    ``(noise_density, bias, scale_error, bandwidth_hz or None, resolution)`` in the quantity's unit
    (rad/s, m/s^2); ``accelerometer_position_m`` (x, y, z) from the CG; ``latency_periods``: whole
    ECU periods of the handwheel, yaw rate, a_y, a_x and wheel-speed signals."""

    ecu_period_s: float
    seed: int
    gyro: tuple
    ay: tuple
    ax: tuple
    accelerometer_position_m: tuple
    steering_offset_rad: float
    steering_resolution_rad: float
    wheel_speed_teeth: int            # 0: the wheels' true spin
    latency_periods: tuple
    speed_from_wheels: bool
    reference_max_decel_mps2: float
    reference_max_accel_mps2: float
    reference_decel_margin_mps2: float = 1.0
    #: None: the vehicle's brake actuator (first-order lag and limit); else the hydraulics
    #: ``(dead_time_s, build_rate_bar_s, release_rate_bar_s, time_constant_s, gain_front_nm_per_bar,
    #: gain_rear_nm_per_bar, max_pressure_bar)``, each a float or ``(n,)`` per-run array.
    hydraulics: Optional[tuple] = None
    #: None: no ABS; else ``(slip_hold, slip_release, decel_hold_mps2, min_speed_mps)`` (:mod:`ivdc_bench.plant.abs`).
    abs_slip: Optional[tuple] = None
    #: None: the AFS's rate and angle limits only; else the motor ``(bandwidth_hz, damping_ratio,
    #: dead_time_s)`` (:mod:`ivdc_bench.plant.steering_actuator`).
    afs_motor: Optional[tuple] = None
    #: None: the tires make force the instant slip changes; else their relaxation lengths
    #: ``(lateral_at_nominal_load_m, longitudinal_m)`` (:func:`ivdc_bench.plant.tire.relaxed_slip`;
    #: a plant property carried by the chain, from ``vehicle.tire``).
    relaxation_m: Optional[tuple] = None


def run_key(seed: int, label: str) -> int:
    """A run's noise key: the chain's seed and the run's label (never its place in a batch)."""
    return (zlib.crc32(label.encode()) ^ (int(seed) * 0x9E3779B1)) & 0x7FFFFFFF


def record(chain: HardwareChain, labels, n: int, dt_s: float, period_s: float, radius_m, half_track_m,
           front_driven: bool) -> np.ndarray:
    """The ``(n,)`` chain record of :func:`ecu_sample` and the sensing kernels (``radius_m``,
    ``half_track_m``, ``front_driven``: the ECU's knowledge of its car, for the reference speed)."""
    ctrl_every = max(1, int(round(period_s / dt_s)))
    fields = {"noise_key": np.array([float(run_key(chain.seed, lab)) for lab in labels]),
              "ecu_period_s": period_s}
    for name, spec in (("gyro", chain.gyro), ("ay", chain.ay), ("ax", chain.ax)):
        density, bias, scale, bandwidth, resolution = spec
        decay, w_new, w_old = sn.lowpass_factors(dt_s, bandwidth)
        fields.update({f"{name}_decay": decay, f"{name}_w_new": w_new, f"{name}_w_old": w_old, f"{name}_bias": bias,
                       f"{name}_scale": scale, f"{name}_sigma": sn.noise_rms(density, bandwidth, period_s),
                       f"{name}_res": resolution})
    px, py, pz = chain.accelerometer_position_m
    fields.update({"acc_x_m": px, "acc_y_m": py, "acc_z_m": pz, "sas_offset_rad": chain.steering_offset_rad,
                   "sas_res_rad": chain.steering_resolution_rad, "ws_teeth": float(chain.wheel_speed_teeth),
                   **{f"lat_{j}": float(v) for j, v in enumerate(chain.latency_periods)},
                   "speed_from_wheels": float(chain.speed_from_wheels),
                   "ref_decel_mps2": chain.reference_max_decel_mps2, "ref_accel_mps2": chain.reference_max_accel_mps2,
                   "ref_decel_margin_mps2": chain.reference_decel_margin_mps2,
                   "radius_m": radius_m, "half_track_m": half_track_m, "front_driven": float(front_driven),
                   "ctrl_every": float(ctrl_every), **_brake_fields(chain, dt_s, ctrl_every),
                   **_afs_fields(chain, dt_s, ctrl_every),
                   "relax_on": float(chain.relaxation_m is not None),
                   "sigma_lat0_m": (chain.relaxation_m or (0.0, 0.0))[0],
                   "sigma_long_m": (chain.relaxation_m or (0.0, 0.0))[1]})
    return record_array(fields, n).view(np.ndarray)


def _dead_steps(dead_time_s, dt_s: float, what: str, ctrl_every: int = 1) -> np.ndarray:
    """A dead time in whole steps of ``dt_s``: at most :data:`N_DEAD` - 2 ECU periods of ``ctrl_every``
    steps (the ring buffers' length; ``controller.hardware`` is validated to fit)."""
    steps = np.round(np.asarray(dead_time_s, float) / dt_s)
    if np.any(steps >= (N_DEAD - 2) * ctrl_every):
        raise ValueError(f"a {what} dead time of {np.max(dead_time_s):g} s is more than {N_DEAD - 2} ECU periods")
    return steps


def _afs_fields(chain: HardwareChain, dt_s: float, ctrl_every: int) -> dict:
    """The record's AFS-motor fields: its exact one-step transition, its delay in steps."""
    if chain.afs_motor is None:
        return {"afs_motor": 0.0, **{f: 0.0 for f in _AFS_FIELDS}, "afs_dead_steps": 0.0}
    bandwidth, damping, dead = chain.afs_motor
    return {"afs_motor": 1.0, **dict(zip(_AFS_FIELDS, st.discretisation(dt_s, bandwidth, damping))),
            "afs_dead_steps": _dead_steps(dead, dt_s, "steering actuator", ctrl_every)}


_AFS_FIELDS = ("afs_phi00", "afs_phi01", "afs_phi10", "afs_phi11", "afs_gamma0", "afs_gamma1")


def _brake_fields(chain: HardwareChain, dt_s: float, ctrl_every: int) -> dict:
    """The record's brake-system fields: the hydraulics per step of ``dt_s``, the ABS's band."""
    out = {"hydraulics": float(chain.hydraulics is not None), "abs_on": float(chain.abs_slip is not None)}
    dead, build, release, tau, g_front, g_rear, p_max = chain.hydraulics or (0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0)
    out.update({"dead_steps": _dead_steps(dead, dt_s, "brake", ctrl_every),
                "build_step_bar": np.asarray(build, float) * dt_s,
                "release_step_bar": np.asarray(release, float) * dt_s,
                "p_lag": np.where(np.asarray(tau, float) > 0.0, 1.0 - np.exp(-dt_s / np.maximum(tau, 1e-12)), 1.0),
                "gain_front": g_front, "gain_rear": g_rear, "p_max_bar": p_max})
    slip_hold, slip_release, decel_hold, min_speed = chain.abs_slip or (0.0, 0.0, 0.0, 0.0)
    out.update({"abs_slip_hold": slip_hold, "abs_slip_release": slip_release, "abs_decel_hold_mps2": decel_hold,
                "abs_min_speed_mps": min_speed})
    return out


def initial_state(kst, k_chain: int, x0: np.ndarray, teeth: int) -> None:
    """The chain's state of runs at rest in their lane (``x0``: their states): every buffer holds
    the straight-ahead readings, the tone wheels (``teeth``) passed an edge at the start and one
    before it at their spin."""
    c = kst[:, k_chain:k_chain + N_CHAIN_STATE]
    c[:] = 0.0
    c[:, C_F_R] = x0[:, veh.R]
    c[:, C_SENSED_K] = -1.0
    pitch = 2.0 * np.pi / max(teeth, 1)
    for w in range(4):
        omega = x0[:, veh.W_FL + w]
        c[:, C_OMEGA_PREV + w] = omega
        c[:, C_EDGES_TICK + w] = -1.0       # one tooth passed before the start, at the initial spin
        c[:, C_T_EDGE_TICK + w] = -pitch / np.maximum(np.abs(omega), 1e-3)
        c[:, C_M_WS + w] = x0[:, veh.W_FL + w]
        c[:, C_WS_PREV + w] = x0[:, veh.W_FL + w]
        c[:, C_BUF + (B_WS + w) * N_BUF:C_BUF + (B_WS + w + 1) * N_BUF] = x0[:, veh.W_FL + w, None]
    c[:, C_VREF] = x0[:, veh.VX]
    c[:, C_M_VX] = x0[:, veh.VX]
    c[:, C_M_R] = x0[:, veh.R]
    c[:, C_BUF + B_R * N_BUF:C_BUF + (B_R + 1) * N_BUF] = x0[:, veh.R, None]


@kernel
def sense_state(kst, i, kc, k, x, dt, h):
    """The start of step ``k`` (once): the gyro's filter takes the yaw rate, the wheels their turn
    since the step before (trapezoidal) and the tone wheels their last edge (its count and time)."""
    if kst[i, kc + C_SENSED_K] == k:
        return
    kst[i, kc + C_SENSED_K] = k
    r_prev = x[veh.R] if k == 0 else kst[i, kc + C_U_R]
    kst[i, kc + C_F_R] = sn.lowpass(kst[i, kc + C_F_R], x[veh.R], r_prev, h.gyro_decay, h.gyro_w_new, h.gyro_w_old)
    kst[i, kc + C_U_R] = x[veh.R]
    if k > 0 and h.ws_teeth > 0.0:
        for w in range(4):
            omega = x[veh.W_FL + w]
            theta0 = kst[i, kc + C_THETA + w]
            theta = theta0 + 0.5 * dt * (kst[i, kc + C_OMEGA_PREV + w] + omega)
            kst[i, kc + C_THETA + w] = theta
            kst[i, kc + C_OMEGA_PREV + w] = omega
            edges = sn.tooth_count(theta, h.ws_teeth)
            if edges != kst[i, kc + C_EDGES + w]:
                edge = (edges if theta >= theta0 else edges + 1.0) * 2.0 * math.pi / h.ws_teeth
                kst[i, kc + C_T_EDGE + w] = sn.edge_time((k - 1) * dt, dt, theta0, theta, edge)
                kst[i, kc + C_EDGES + w] = edges


@kernel
def sense_derived(kst, i, kc, k, x, dx, der, h, rates_known, drive_nm):
    """After the plant's right-hand side: the accelerometers' filters take the step's specific
    forces at their position (:func:`ivdc_bench.plant.sensors.lateral_lever_arm`; a plant FMU
    gives no roll rate, no yaw and roll accelerations and maybe no longitudinal acceleration,
    ``rates_known`` False: their terms are zero); at an ECU period's step ``k`` their readings go
    onto the bus (the step's start: exact); the engine's torque ``drive_nm`` goes on the bus."""
    kst[i, kc + C_DRIVE] = drive_nm
    r = x[veh.R]
    p = x[veh.PHI_DOT] if rates_known else 0.0
    r_dot = dx[veh.R] if rates_known else 0.0
    p_dot = dx[veh.PHI_DOT] if rates_known else 0.0
    ax_cg = der[veh.D_AX] if rates_known or math.isfinite(der[veh.D_AX]) else 0.0
    ay = sn.lateral_lever_arm(der[veh.D_AY_SENSOR], r, r_dot, p, p_dot, h.acc_x_m, h.acc_y_m, h.acc_z_m)
    ax = sn.longitudinal_lever_arm(ax_cg, r, r_dot, p, h.acc_x_m, h.acc_y_m, h.acc_z_m)
    ay_prev = ay if kst[i, kc + C_U_SET] == 0.0 else kst[i, kc + C_U_AY]
    ax_prev = ax if kst[i, kc + C_U_SET] == 0.0 else kst[i, kc + C_U_AX]
    f_ay = sn.lowpass(kst[i, kc + C_F_AY], ay, ay_prev, h.ay_decay, h.ay_w_new, h.ay_w_old)
    f_ax = sn.lowpass(kst[i, kc + C_F_AX], ax, ax_prev, h.ax_decay, h.ax_w_new, h.ax_w_old)
    kst[i, kc + C_F_AY], kst[i, kc + C_F_AX] = f_ay, f_ax
    kst[i, kc + C_U_AY], kst[i, kc + C_U_AX], kst[i, kc + C_U_SET] = ay, ax, 1.0
    every = int(h.ctrl_every)
    if k % every == 0:          # an ECU sample's step: its accelerometer readings, at its start, onto the bus
        m = k // every
        ay_read, ax_read = _accelerometer_readings(kst, i, kc, m, f_ay, f_ax, h)
        kst[i, _slot(kc, B_AY, m)] = ay_read
        kst[i, _slot(kc, B_AX, m)] = ax_read


@kernel
def _accelerometer_readings(kst, i, kc, m, f_ay, f_ax, h):
    """The accelerometers' readings of ECU sample ``m`` from their filters' outputs ``f_ay``,
    ``f_ax`` at the sample's instant [m/s^2]: scale error, bias, noise (sample ``m``'s), quantisation."""
    key = int(h.noise_key)
    ay = sn.inertial_reading(f_ay, h.ay_scale, h.ay_bias, h.ay_sigma,
                             normal(key, S_AY, m) if h.ay_sigma > 0.0 else 0.0, h.ay_res)
    ax = sn.inertial_reading(f_ax, h.ax_scale, h.ax_bias, h.ax_sigma,
                             normal(key, S_AX, m) if h.ax_sigma > 0.0 else 0.0, h.ax_res)
    return ay, ax


@kernel
def _slot(kc, signal, m):
    """The column of signal ``signal``'s bus entry of ECU sample ``m`` (a ring of :data:`N_BUF`)."""
    return kc + C_BUF + signal * N_BUF + m % N_BUF


@kernel
def _bus(kst, i, kc, signal, m, latency, value):
    """``value`` onto signal ``signal``'s bus at ECU sample ``m``; what the ECU reads, ``latency``
    samples old."""
    kst[i, _slot(kc, signal, m)] = value
    return kst[i, _slot(kc, signal, m - int(latency))]


@kernel
def ecu_sample(kst, i, kc, m, t_s, x, handwheel_rad, h):
    """ECU sample ``m`` of run ``i`` at ``t_s`` [s] (its step's start sensed, :func:`sense_state`):
    every reading through its bus into the ECU's inputs ``C_M_*``, and the speed estimate."""
    key = int(h.noise_key)
    hw = sn.steering_angle_reading(handwheel_rad, h.sas_offset_rad, h.sas_res_rad)
    r = sn.inertial_reading(kst[i, kc + C_F_R], h.gyro_scale, h.gyro_bias, h.gyro_sigma,
                            normal(key, S_GYRO, m) if h.gyro_sigma > 0.0 else 0.0, h.gyro_res)
    kst[i, kc + C_M_HW] = _bus(kst, i, kc, B_HW, m, h.lat_0, hw)
    kst[i, kc + C_M_R] = _bus(kst, i, kc, B_R, m, h.lat_1, r)
    # The accelerometers: sense_derived puts a sample's readings on the bus after its step's right-hand
    # side (their filters then hold the step's specific forces); a latency of whole periods reads those,
    # exactly. Without latency the ECU reads before that stage: the filters as the last step left them.
    if h.lat_2 == 0.0 or h.lat_3 == 0.0:
        ay, ax = _accelerometer_readings(kst, i, kc, m, kst[i, kc + C_F_AY], kst[i, kc + C_F_AX], h)
    else:
        ay = ax = 0.0
    kst[i, kc + C_M_AY] = ay if h.lat_2 == 0.0 else kst[i, _slot(kc, B_AY, m - int(h.lat_2))]
    kst[i, kc + C_M_AX] = ax if h.lat_3 == 0.0 else kst[i, _slot(kc, B_AX, m - int(h.lat_3))]
    for w in range(4):
        if h.ws_teeth > 0.0:
            omega = sn.wheel_speed_reading(kst[i, kc + C_EDGES + w], kst[i, kc + C_T_EDGE + w],
                                           kst[i, kc + C_EDGES_TICK + w], kst[i, kc + C_T_EDGE_TICK + w],
                                           h.ws_teeth, t_s, kst[i, kc + C_M_WS + w])
            if kst[i, kc + C_EDGES + w] != kst[i, kc + C_EDGES_TICK + w]:
                kst[i, kc + C_EDGES_TICK + w] = kst[i, kc + C_EDGES + w]
                kst[i, kc + C_T_EDGE_TICK + w] = kst[i, kc + C_T_EDGE + w]
        else:
            omega = x[veh.W_FL + w]
        kst[i, kc + C_M_WS + w] = _bus(kst, i, kc, B_WS + w, m, h.lat_4, omega)
    if h.speed_from_wheels != 0.0:
        ws = kc + C_M_WS
        kst[i, kc + C_VREF] = sn.wheel_reference_speed(
            kst[i, kc + C_VREF], kst[i, ws], kst[i, ws + 1], kst[i, ws + 2], kst[i, ws + 3], kst[i, kc + C_M_R],
            kst[i, kc + C_M_AX], h.radius_m, h.half_track_m, h.ecu_period_s, h.ref_decel_mps2, h.ref_accel_mps2,
            h.ref_decel_margin_mps2,
            kst[i, kc + C_DRIVE] > 0.0, h.front_driven != 0.0)
        kst[i, kc + C_M_VX] = kst[i, kc + C_VREF]
    else:
        kst[i, kc + C_M_VX] = x[veh.VX]
    if h.abs_on != 0.0:
        abs_update(kst, i, kc, h)


@kernel
def abs_update(kst, i, kc, h):
    """The ABS's phase of each wheel at an ECU sample, from the ECU's wheel speeds and reference
    speed (:mod:`ivdc_bench.plant.abs`); entering a hold keeps the wheel's pressure."""
    v_ref = kst[i, kc + C_M_VX]
    shift = kst[i, kc + C_M_R] * h.half_track_m
    for w in range(4):
        omega = kst[i, kc + C_M_WS + w]
        slip = ab.wheel_slip(omega, h.radius_m, shift if w % 2 == 0 else -shift, v_ref)
        decel = (kst[i, kc + C_WS_PREV + w] - omega) * h.radius_m / h.ecu_period_s
        kst[i, kc + C_WS_PREV + w] = omega
        phase = ab.abs_phase(slip, decel, v_ref, h.abs_slip_hold, h.abs_slip_release, h.abs_decel_hold_mps2,
                             h.abs_min_speed_mps)
        if phase == ab.HOLD and kst[i, kc + C_ABS + w] != ab.HOLD:
            kst[i, kc + C_HELD + w] = kst[i, kc + C_P + w]
        kst[i, kc + C_ABS + w] = phase


@kernel
def brake_step(kst, i, kc, w, k, torque_cmd_nm, torque_nm, lag_factor, max_torque_nm, h):
    """Wheel ``w``'s brake torque after step ``k`` [N m] of its request ``torque_cmd_nm``: the
    hydraulics (:mod:`ivdc_bench.plant.brake_hydraulics`: the ABS's request through the dead time,
    the pressure's lag and rate limits, the gain), or without them the vehicle's brake actuator
    (:func:`ivdc_bench.plant.actuators.brake_actuator` of ``torque_nm``)."""
    if h.hydraulics == 0.0:
        return brake_actuator(torque_nm, torque_cmd_nm, lag_factor, max_torque_nm)
    gain = h.gain_front if w < 2 else h.gain_rear
    demand = bh.pressure_demand(torque_cmd_nm, gain, h.p_max_bar)
    if h.abs_on != 0.0:
        demand = ab.abs_request(kst[i, kc + C_ABS + w], demand, kst[i, kc + C_HELD + w])
    base, every = kc + C_DEAD + w * N_DEAD, int(h.ctrl_every)
    kst[i, base + (k // every) % N_DEAD] = demand       # held over the period: one entry a period
    delayed = kst[i, base + ((k - int(h.dead_steps)) // every) % N_DEAD]
    p = bh.pressure_step(kst[i, kc + C_P + w], delayed, h.p_lag, h.build_step_bar, h.release_step_bar)
    kst[i, kc + C_P + w] = p
    return gain * p


@kernel
def sample_runs(rows, k, ctrl_every, handwheel_rad, kst, ist, i_alive, kc, dt, chain, x):
    """The ECU sample of step ``k`` (an ECU period's start) of the live runs ``rows`` for a
    controller outside the loop (its stage calls this before it reads ``C_M_*``); ``x`` scratch."""
    for j in range(rows.shape[0]):
        i = rows[j]
        if ist[i, i_alive] == 0:
            continue
        for c in range(veh.N_STATES):
            x[c] = kst[i, c]
        sense_state(kst, i, kc, k, x, dt, chain[i])
        ecu_sample(kst, i, kc, k // ctrl_every, k * dt, x, handwheel_rad[j], chain[i])



@kernel
def afs_step(kst, i, kc, k, command_rad, correction_rad, max_step_rad, max_angle_rad, dt, h):
    """The AFS correction after step ``k`` [rad]: the motor (:mod:`ivdc_bench.plant.steering_actuator`:
    the command through its dead time, the second-order servo, the rate and angle limits), or
    without it the rate and angle limits of :func:`ivdc_bench.plant.actuators.afs_actuator`."""
    if h.afs_motor == 0.0:
        return afs_actuator(correction_rad, command_rad, max_step_rad, max_angle_rad)
    base, every = kc + C_AFS_BUF, int(h.ctrl_every)
    kst[i, base + (k // every) % N_DEAD] = command_rad   # held over the period: one entry a period
    delayed = kst[i, base + ((k - int(h.afs_dead_steps)) // every) % N_DEAD]
    angle, rate = st.servo_step(kst[i, kc + C_AFS_ANGLE], kst[i, kc + C_AFS_RATE], delayed, h.afs_phi00,
                                h.afs_phi01, h.afs_phi10, h.afs_phi11, h.afs_gamma0, h.afs_gamma1,
                                max_step_rad / dt, max_angle_rad, dt)
    kst[i, kc + C_AFS_ANGLE] = angle
    kst[i, kc + C_AFS_RATE] = rate
    return angle


@kernel
def relax_step(kst, i, kc, ws, dt, h, t, first):
    """The tires' lagged slips after a step (:func:`ivdc_bench.plant.tire.relaxed_slip`): each wheel's
    towards its steady-state slips of the step (``vehicle.rhs`` wrote them; their slope since the
    step before, none on the ``first``), time constant
    ``sigma / |v|`` at its contact point's speed, the lateral length at its load
    (:func:`ivdc_bench.plant.tire.lateral_relaxation_length`)."""
    base = kc + C_RELAX
    for w in range(4):
        speed = 1.0 / ws[veh.W_INV_VDEN, w]
        sigma_lat = tr.lateral_relaxation_length(h.sigma_lat0_m, ws[veh.W_FZ, w], t)
        for j, sigma in ((w, h.sigma_long_m), (4 + w, sigma_lat)):
            steady = kst[i, base + 8 + j]
            prev = steady if first else kst[i, base + 16 + j]
            kst[i, base + j] = tr.relaxed_slip(kst[i, base + j], steady, prev, speed, sigma, dt)
            kst[i, base + 16 + j] = steady


@kernel
def plant_rhs(x, delta, brake, drive_total, lagged, p, t, dx, jac, der, ws, kst, i, kc, dt, h, run, first):
    """The plant's right-hand side with the chain's tires: their lagged slips when they relax (then
    one step of :func:`relax_step`), each wheel's own road friction on a mu-split run (``run.mu_lf``
    ... finite)."""
    split = not math.isnan(run.mu_lf)
    if split:
        kst[i, kc + C_MU], kst[i, kc + C_MU + 1] = run.mu_lf, run.mu_rf
        kst[i, kc + C_MU + 2], kst[i, kc + C_MU + 3] = run.mu_lr, run.mu_rr
    mu_view = kst[i, kc + C_MU:kc + C_MU + 4]
    if h.relax_on != 0.0:
        relaxed = kst[i, kc + C_RELAX:kc + C_RELAX + N_RELAX]
        if split:
            veh.rhs(x, delta, brake, drive_total, run.mu, lagged, p, t, dx, jac, der, ws, relaxed, mu_view)
        else:
            veh.rhs(x, delta, brake, drive_total, run.mu, lagged, p, t, dx, jac, der, ws, relaxed)
        relax_step(kst, i, kc, ws, dt, h, t, first)
    elif split:
        veh.rhs(x, delta, brake, drive_total, run.mu, lagged, p, t, dx, jac, der, ws, None, mu_view)
    else:
        veh.rhs(x, delta, brake, drive_total, run.mu, lagged, p, t, dx, jac, der, ws)
