"""The one step loop: handwheel -> ECU -> driver -> plant -> record -> actuators -> integrator -> outcome.

:func:`advance` runs steps ``k0 .. k1-1`` of every run of a batch, run after run (runs are
independent), compiled as one numba function that calls the physics kernels of
:mod:`ivdc_bench.plant.tire`, :mod:`ivdc_bench.plant.vehicle`, :mod:`ivdc_bench.plant.driver`,
:mod:`ivdc_bench.plant.actuators` and :mod:`ivdc_bench.controller.ivdc`. Two of its stages may be
outside it (``limits.external_ecu``; ``plant_inputs`` given): another controller
(:mod:`ivdc_bench.controller.interface`), stepped at the ECU period, and a plant FMU
(:mod:`ivdc_bench.sim.fmu_plant`), stepped at the communication step; the driver of
:mod:`ivdc_bench.sim.cosimulation` runs chunks of this loop between them. Each step, in this order:

1. the handwheel angle of the step: tabulated by the caller from the maneuver (open loop), or,
   for a run with ``closed_loop`` set, the preview path follower's
   (:func:`ivdc_bench.plant.driver.preview_handwheel` through the human limits of
   :func:`ivdc_bench.plant.driver.human_handwheel`) from the car's position and heading on ``path``;
2. the ECU, every ``ctrl_every`` steps (zero-order hold between), reads the sensors
   (handwheel, yaw rate, lateral acceleration as sampled at its last period, speed) and computes
   its commands (an external ECU wrote them into the held output before the period: the loop holds
   them the same way);
3. the longitudinal driver: coast or speed hold (released, i.e. coasting, once the CG is past
   the run's ``release_x_m``);
4. the plant's right-hand side, its derived outputs, with the actuators' outputs at the step's
   start; an external plant's are its outputs after its last exchange (its state at this step's
   start), which its stage wrote into the run's state;
5. the step is recorded every ``every`` steps (:func:`record_step`: the actuators' outputs at
   the step's start, what the plant acted with);
6. the actuators to the step's end, the step's command held over it: AFS correction through its
   rate and angle limits, brake torques through their limit and exact first-order lag (or the
   hardware chain's motor and hydraulics); the commands of a subsystem that does not act are
   zero. (Moved before the right-hand side, an actuator led its command by one step: a
   first-order error in dt.)
7. the integrator, second order throughout with one right-hand side a step: Adams-Bashforth
   for the body, the linearly implicit (semi-implicit) BDF2 for the stiff wheel spins, stable at
   any speed; the plant's algebraic loops take their inputs extrapolated from the last two
   steps (:func:`ivdc_bench.plant.vehicle.extrapolate_lagged`). An external plant instead gets the
   step's inputs (``plant_inputs``, columns ``P_*``): the loop returns after this one step and its
   stage exchanges it (``doStep``);
8. the outcome (the rules of :mod:`ivdc_bench.sim.outcomes`): a run whose speeds,
   rates, spins or accelerations leave every physical bound or turn non-finite is ``diverged``
   (numerical divergence: it could not be completed; the quantity and its value are kept); one
   whose body side slip exceeds the spin bound, or (when asked, for SwD) whose heading changes
   by more than the heading bound, is ``spin-out``; a diverged run, and one past the abort
   bound, stops integrating (its record ends there). An external plant's stage applies the same
   kernel after its exchange (:func:`end_step`). Nothing raises: an outcome is a result.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._kernels.jit import kernel
from ..controller import ivdc
from ..plant import vehicle as veh
from ..plant.actuators import afs_actuator, brake_actuator
from ..plant.driver import drive_torque, human_handwheel, path_arc_position, path_nearest, preview_handwheel
from ..plant.steering import road_wheel_angle
from . import chain as ch
from . import outcomes as oc
from .signals import INDEX

# Float state of each run between calls (a row of ``kst``): plant state, ECU memory, brake
# torques, applied AFS correction, event time, initial heading, the closed-loop driver's
# handwheel and path index, the held ECU output
# (zero-order hold), the plant's derived outputs and state derivative of the last step (the
# lagged inputs of the next, and the second-order integrator's memory), the derived outputs
# of the step before that and the wheel spins of the last step (the BDF2's memory), and the
# evidence of a divergence (which quantity of outcomes.STATE_BOUNDS, its value). With an external
# plant, K_PREV holds its derived outputs after its last exchange (its stage writes them, the state
# and K_AY_HELD).
K_MEM = veh.N_STATES
K_BRAKE = K_MEM + ivdc.N_MEMORY
K_CORR = K_BRAKE + 4
K_EVENT_T, K_HEADING0 = K_CORR + 1, K_CORR + 2
K_DRIVER_HW, K_PATH_I = K_HEADING0 + 1, K_HEADING0 + 2
K_OUT = K_PATH_I + 1
K_PREV = K_OUT + ivdc.N_OUTPUTS
K_DX_PREV = K_PREV + veh.N_DERIVED
K_PREV2 = K_DX_PREV + veh.N_STATES
K_W_PREV = K_PREV2 + veh.N_DERIVED
K_AY_HELD = K_W_PREV + 4     # the accelerometer reading the ECU took at its last period
K_EVENT_WHAT, K_EVENT_VALUE = K_AY_HELD + 1, K_AY_HELD + 2
N_KSTATE = K_EVENT_VALUE + 1
#: Where a realistic hardware chain's state starts (ivdc_bench.sim.chain, columns C_*): its runs' ``kst``
#: has ch.N_CHAIN_STATE more columns.
K_CHAIN = N_KSTATE
# The columns of ``plant_inputs``, what an external plant gets for a step: the plant interface's
# inputs in its order (ivdc_bench.sim.fmu_plant.PLANT_INPUTS): the road-wheel angle, the handwheel,
# the AFS correction, the brake torques LF, RF, LR, RR, the drive torque.
P_ROAD_WHEEL, P_HANDWHEEL, P_CORRECTION, P_BRAKE, P_DRIVE, N_PLANT_INPUTS = 0, 1, 2, 3, 7, 8
# Integer state of each run (a row of ``ist``).
I_ALIVE, I_OUTCOME, I_N_VALID, N_ISTATE = 0, 1, 2, 3
#: Outcome codes of ``ist[:, I_OUTCOME]`` (ivdc_bench.sim.outcomes, in the order of its OUTCOMES).
CODE_OK, CODE_SPIN, CODE_DIVERGED = oc.CODE_OK, oc.CODE_SPIN, oc.CODE_DIVERGED
CODE_CONTROLLER_ERROR, CODE_PLANT_ERROR = oc.CODE_CONTROLLER_ERROR, oc.CODE_PLANT_ERROR

# Rows of the record (ivdc_bench.sim.signals), resolved once: numba reads them as constants.
_HW, _DELTA, _CORR, _CMD = (INDEX[k] for k in ("handwheel_rad", "road_wheel_rad", "afs_correction_rad",
                                               "afs_command_rad"))
_R, _R_DES, _AY, _AX = (INDEX[k] for k in ("yaw_rate_rad_s", "yaw_rate_des_rad_s", "ay_mps2", "ax_mps2"))
_AY_SENSOR, _COMPLIANCE = INDEX["ay_sensor_mps2"], INDEX["compliance_steer_rad"]
_VX, _VY, _BETA, _BETA_RATE = (INDEX[k] for k in ("vx_mps", "vy_mps", "side_slip_rad", "side_slip_rate_rad_s"))
_ECU = tuple(INDEX[k] for k in (
    "side_slip_des_rad", "side_slip_est_rad", "side_slip_rate_est_rad_s", "chi", "rho", "s_yaw",
    "s_side_slip_afs", "s_side_slip_dyc", "m_afs_nm", "m_dyc_nm", "delta_yaw_rad", "delta_side_slip_rad",
    "dyc_active", "brake_reallocated"))
_ECU_OUT = (ivdc.O_BETA_DES, ivdc.O_BETA_EST, ivdc.O_BETA_RATE_EST, ivdc.O_CHI, ivdc.O_RHO, ivdc.O_S_YAW,
            ivdc.O_S_B1, ivdc.O_S_B2, ivdc.O_M_AFS, ivdc.O_M_DYC, ivdc.O_DELTA_YAW, ivdc.O_DELTA_B,
            ivdc.O_DYC_ACTIVE, ivdc.O_BRAKE_REALLOCATED)
_BRAKE = INDEX["brake_lf_nm"]          # then RF, LR, RR
_DRIVE, _X, _Y, _PSI, _PHI = (INDEX[k] for k in ("drive_torque_nm", "x_m", "y_m", "heading_rad", "roll_rad"))
_FZ, _ALPHA, _FY, _FX = (INDEX[k] for k in ("fz_lf_n", "slip_angle_lf_rad", "fy_lf_n", "fx_lf_n"))  # then RF, LR, RR
_BRAKE_CMD, _SLIP = INDEX["brake_cmd_lf_nm"], INDEX["wheel_slip_lf"]      # then RF, LR, RR
_MEAS = tuple(INDEX[k] for k in ("handwheel_meas_rad", "yaw_rate_meas_rad_s", "ay_meas_mps2", "ax_meas_mps2",
                                 "vx_est_mps"))
_MEAS_COL = (ch.C_M_HW, ch.C_M_R, ch.C_M_AY, ch.C_M_AX, ch.C_M_VX)
_ABS_MODE = INDEX["abs_mode_lf"]      # then RF, LR, RR


@kernel
def record_step(rec, i, j, hw, delta, correction, x, out, der, brake, drive_total):
    """Write sample ``j`` of run ``i`` into the record (rows of ivdc_bench.sim.signals.INDEX)."""
    rec[_HW, i, j] = hw
    rec[_DELTA, i, j] = delta
    rec[_CORR, i, j] = correction
    rec[_CMD, i, j] = out[ivdc.O_AFS]
    rec[_R, i, j] = x[veh.R]
    rec[_R_DES, i, j] = out[ivdc.O_R_DES]
    rec[_AY, i, j] = der[veh.D_AY]
    rec[_AY_SENSOR, i, j] = der[veh.D_AY_SENSOR]
    rec[_COMPLIANCE, i, j] = der[veh.D_COMPLIANCE_STEER]
    rec[_AX, i, j] = der[veh.D_AX]
    rec[_VX, i, j] = x[veh.VX]
    rec[_VY, i, j] = x[veh.VY]
    rec[_BETA, i, j] = der[veh.D_BETA]
    rec[_BETA_RATE, i, j] = der[veh.D_BETA_RATE]
    for k in range(len(_ECU)):
        rec[_ECU[k], i, j] = out[_ECU_OUT[k]]
    rec[_DRIVE, i, j] = drive_total
    rec[_X, i, j] = x[veh.X]
    rec[_Y, i, j] = x[veh.Y]
    rec[_PSI, i, j] = x[veh.PSI]
    rec[_PHI, i, j] = x[veh.PHI]
    for w in range(4):
        rec[_BRAKE + w, i, j] = brake[w]
        rec[_FZ + w, i, j] = der[veh.D_FZ + w]
        rec[_ALPHA + w, i, j] = der[veh.D_ALPHA + w]
        rec[_FY + w, i, j] = der[veh.D_FY + w]
        rec[_FX + w, i, j] = der[veh.D_FX + w]


@kernel
def record_wheels(rec, i, j, out, dyc, ws, slips_known):
    """Write the commanded brake torques and the wheel slips (the plant's, when ``slips_known``)
    of sample ``j`` of run ``i``."""
    for w in range(4):
        rec[_BRAKE_CMD + w, i, j] = out[ivdc.O_BRAKE + w] * dyc
        rec[_SLIP + w, i, j] = ws[veh.W_KAPPA, w] if slips_known else math.nan


@kernel
def record_chain(rec, i, j, kst):
    """Write the ECU's inputs of a realistic chain (:mod:`ivdc_bench.sim.chain`) into sample ``j``."""
    for s in range(len(_MEAS)):
        rec[_MEAS[s], i, j] = kst[i, K_CHAIN + _MEAS_COL[s]]
    for w in range(4):
        rec[_ABS_MODE + w, i, j] = kst[i, K_CHAIN + ch.C_ABS + w]


@kernel
def _copy(src, dst):
    """``dst[:] = src`` element by element (no temporary, no reference counting)."""
    for k in range(src.shape[0]):
        dst[k] = src[k]


@kernel
def integrate(x, dx, dx_prev, w_prev, first, jac, dt, x_new):
    """One step into ``x_new``, second order, one right-hand side a step.

    The body: the Adams-Bashforth formula ``x + dt (3/2 f_n - 1/2 f_n-1)``. The stiff wheel
    spins: the semi-implicit BDF2 with the wheel's self-coupling bound ``J = jac`` taken
    implicitly and the rest ``N = f - J omega`` extrapolated,
    ``(3 w_n+1 - 4 w_n + w_n-1) / (2 dt) = J w_n+1 + 2 N_n - N_n-1``: second order for any
    ``J`` and stable at any step size (a wheel far stiffer than the step follows its
    equilibrium). ``w_prev`` the wheel spins of the step before [rad/s]. The ``first`` step is
    explicit Euler for the body and the linearly implicit Euler step for the wheels. (Whether
    the new state is a car's is :func:`ivdc_bench.sim.outcomes.state_escape`'s to say.)"""
    for c in range(veh.N_STATES):      # the body (the wheels' entries are overwritten below)
        x_new[c] = x[c] + dt * dx[c] if first else x[c] + dt * (1.5 * dx[c] - 0.5 * dx_prev[c])
    for w in range(4):
        c, j = veh.W_FL + w, jac[w]
        if first:
            x_new[c] = x[c] + dt * dx[c] / (1.0 - dt * j)
        else:
            w_old = w_prev[w]
            x_new[c] = (4.0 * x[c] - w_old + 2.0 * dt * (2.0 * dx[c] - dx_prev[c] - j * (2.0 * x[c] - w_old))) \
                / (3.0 - 2.0 * dt * j)


class Scratch(NamedTuple):
    """The loop's working arrays (allocated once per simulation by :func:`scratch`, so the
    compiled loop allocates nothing and runs without reference counting)."""

    x: np.ndarray          # (N_STATES,) state
    x_new: np.ndarray      # (N_STATES,) state after the step
    dx: np.ndarray         # (N_STATES,) its derivative
    dx_prev: np.ndarray    # (N_STATES,) the derivative of the step before
    jac: np.ndarray        # (4,) wheel-spin self-coupling bounds
    der: np.ndarray        # (N_DERIVED,) derived outputs of the plant
    prev: np.ndarray       # (N_DERIVED,) those of the step before (the entries the algebraic loops
    prev2: np.ndarray      # (N_DERIVED,) read, vehicle.shift_lagged), and of the step before that
    lagged: np.ndarray     # (N_DERIVED,) the algebraic loops' inputs of this step
    w_prev: np.ndarray     # (4,) wheel spins of the step before
    wheels: np.ndarray     # (N_WHEEL_ROWS, 4) per-wheel scratch of the plant
    brake: np.ndarray      # (4,) brake torques
    mem: np.ndarray        # (N_MEMORY,) ECU memory
    out: np.ndarray        # (N_OUTPUTS,) held ECU output


def run_states(kst, ist) -> oc.RunStates:
    """The runs' outcome state as :class:`ivdc_bench.sim.outcomes.RunStates` (views of ``kst``, ``ist``)."""
    return oc.RunStates(ist[:, I_ALIVE], ist[:, I_OUTCOME], kst[:, K_EVENT_T], ist[:, I_N_VALID])


def scratch() -> Scratch:
    """Fresh working arrays for :func:`advance`."""
    return Scratch(np.empty(veh.N_STATES), np.empty(veh.N_STATES), np.empty(veh.N_STATES), np.empty(veh.N_STATES),
                   np.empty(4), np.empty(veh.N_DERIVED), np.empty(veh.N_DERIVED), np.empty(veh.N_DERIVED),
                   np.empty(veh.N_DERIVED), np.empty(4), np.empty((veh.N_WHEEL_ROWS, 4)),
                   np.empty(4), np.empty(ivdc.N_MEMORY), np.empty(ivdc.N_OUTPUTS))


@kernel
def end_step(kst, ist, i, k, every, dt, side_slip_abs_rad, heading_change_abs_rad, spin_side_slip_rad,
             spin_heading_rad, abort_side_slip_rad):
    """The outcome of run ``i`` after step ``k`` of a plant stage outside the loop (a plant FMU,
    whose every output is checked on reading: nothing escapes), kept in the run's state: the rules
    of :func:`ivdc_bench.sim.outcomes.motion_outcome` on its body side slip and heading change
    [rad], as :func:`advance` applies them after its own plant's step. An event keeps its time (the
    step's start); a run that stops keeps its valid samples
    (:func:`ivdc_bench.sim.outcomes.valid_samples`) and is stepped no more. True when it stops."""
    outcome, event, stop = oc.motion_outcome(ist[i, I_OUTCOME], -1, side_slip_abs_rad, heading_change_abs_rad,
                                             spin_side_slip_rad, spin_heading_rad, abort_side_slip_rad)
    if event:
        ist[i, I_OUTCOME] = outcome
        kst[i, K_EVENT_T] = k * dt
    if stop:
        ist[i, I_N_VALID] = oc.valid_samples(k, every, False)
        ist[i, I_ALIVE] = 0
    return stop


@kernel
def advance(k0, k1, n_steps, every, ctrl_every, hw, path, runs, plant, tires, ctrl, rho_chi, rho_values,
            limits, kst, ist, rec, work, plant_inputs=None, chain=None):
    """Steps ``k0 .. k1-1`` of every live run of a batch (see the module docstring).

    ``hw[k - k0, i]`` handwheel angle of run ``i`` at step ``k`` [rad] (open-loop runs);
    ``path`` (2, m) the closed-loop runs' path, x and y [m] at equal arc-length spacing
    ``path_ds_m``; ``runs`` the per-run record (mu, target_speed_mps, release_x_m, actuate_afs,
    actuate_dyc, closed_loop, path_ds_m and the preview driver's
    :func:`ivdc_bench.plant.driver.path_fields`); ``plant``, ``tires``, ``ctrl``
    the parameter records (:func:`ivdc_bench.plant.vehicle.record`, :func:`ivdc_bench.plant.tire.record`,
    :func:`ivdc_bench.controller.params.record`); ``limits`` the one-row settings record (dt_s,
    afs_max_step_rad, afs_max_angle_rad, spin_side_slip_rad, spin_heading_rad (nan: off),
    abort_side_slip_rad, and external_ecu: 1 when the controller is not the compiled IVDC, whose
    commands the caller writes into ``kst[:, K_OUT:]`` before each ECU period); ``kst`` / ``ist``
    the float / integer state of every run (rows ``K_*`` / ``I_*``, passed in and out between
    chunks); ``rec`` (signal, run, sample); ``work`` the :class:`Scratch` arrays.

    ``plant_inputs``: None, the compiled plant; else the plant is a stage outside the loop (a
    plant FMU), whose stage writes the run's state, ``K_PREV`` (its outputs) and ``K_AY_HELD``
    after each exchange and steps the plant: the loop writes each run's inputs of the step into
    ``plant_inputs[i]`` (columns ``P_*``) and advances one step a call (``k1 = k0 + 1``). Being an
    argument, numba compiles the compiled plant's loop without the other stage's code.

    ``chain``: None, the ideal hardware chain (the ECU reads the truth: no code); else the record of
    a realistic one (:func:`ivdc_bench.sim.chain.record`), whose state is ``kst[:, K_CHAIN:]``:
    sensed at each step's start and after the plant's right-hand side, sampled at each ECU period
    (by the stage of an external controller before the period).
    """
    n = kst.shape[0]
    limits = limits[0]
    dt = limits.dt_s
    ctrl_dt = dt * ctrl_every
    external = limits.external_ecu != 0.0
    x, x_new, dx, dx_prev, jac = work.x, work.x_new, work.dx, work.dx_prev, work.jac
    der, prev, ws = work.der, work.prev, work.wheels
    prev2, lagged, w_prev = work.prev2, work.lagged, work.w_prev
    brake, mem, out = work.brake, work.mem, work.out
    for i in range(n):
        if ist[i, I_ALIVE] == 0:
            continue
        p, t, c, run = plant[i], tires[i], ctrl[i], runs[i]
        _copy(kst[i, :K_MEM], x)
        _copy(kst[i, K_MEM:K_BRAKE], mem)
        _copy(kst[i, K_BRAKE:K_CORR], brake)
        _copy(kst[i, K_OUT:K_PREV], out)
        _copy(kst[i, K_PREV:K_DX_PREV], prev)
        _copy(kst[i, K_DX_PREV:K_PREV2], dx_prev)
        _copy(kst[i, K_PREV2:K_W_PREV], prev2)
        _copy(kst[i, K_W_PREV:K_AY_HELD], w_prev)
        correction = kst[i, K_CORR]
        closed_loop = run.closed_loop != 0.0
        driver_hw, path_i = kst[i, K_DRIVER_HW], int(kst[i, K_PATH_I])
        ay_held = kst[i, K_AY_HELD]
        ecu_tick = False
        first = k0 == 0
        event_t, heading0 = kst[i, K_EVENT_T], kst[i, K_HEADING0]
        outcome = ist[i, I_OUTCOME]
        alive = True
        afs_acts = run.actuate_afs != 0.0
        dyc_acts = run.actuate_dyc != 0.0
        # Next ECU step and next recorded step (counters instead of a modulo per step).
        next_ctrl = (k0 + ctrl_every - 1) // ctrl_every * ctrl_every
        next_rec = (k0 + every - 1) // every * every
        for k in range(k0, k1):
            if closed_loop:
                path_i = path_nearest(path, path_i, x[veh.X], x[veh.Y])
                s_m = path_arc_position(path, run.path_ds_m, path_i, x[veh.X], x[veh.Y])
                aim = preview_handwheel(path, run.path_ds_m, s_m, x[veh.X], x[veh.Y], x[veh.PSI], x[veh.VX], run)
                driver_hw = human_handwheel(driver_hw, aim, run.driver_lag_factor, run.driver_max_step_rad,
                                            run.driver_max_angle_rad)
                hwk = driver_hw
            else:
                hwk = hw[k - k0, i]
            if chain is not None:
                ch.sense_state(kst, i, K_CHAIN, k, x, dt, chain[i])
            if k == next_ctrl and external:
                next_ctrl += ctrl_every      # the caller wrote this period's commands into ``out``
                ecu_tick = True
            elif k == next_ctrl:
                next_ctrl += ctrl_every
                ecu_tick = True
                # An output is recorded before the next ECU period: evaluate what it shows.
                record_due = next_rec < next_ctrl and next_rec <= n_steps
                mem[ivdc.M_CORRECTION_PREV] = correction
                if chain is not None:
                    ch.ecu_sample(kst, i, K_CHAIN, k // ctrl_every, k * dt, x, hwk, chain[i])
                    ivdc.controller_step(mem, kst[i, K_CHAIN + ch.C_M_HW], kst[i, K_CHAIN + ch.C_M_R],
                                         kst[i, K_CHAIN + ch.C_M_AY], kst[i, K_CHAIN + ch.C_M_VX], ctrl_dt, c,
                                         rho_chi, rho_values, out, afs_acts, afs_acts or record_due, dyc_acts,
                                         record_due)
                else:
                    ivdc.controller_step(mem, hwk, x[veh.R], ay_held, x[veh.VX], ctrl_dt, c, rho_chi,
                                         rho_values, out, afs_acts, afs_acts or record_due, dyc_acts, record_due)
            omega_mean = 0.25 * (x[veh.W_FL] + x[veh.W_FR] + x[veh.W_RL] + x[veh.W_RR])
            target_speed = run.target_speed_mps if x[veh.X] < run.release_x_m else math.nan
            drive_total = drive_torque(x[veh.VX], target_speed, omega_mean, p.wheel_radius_m, p)
            delta = road_wheel_angle(hwk, p.steering_ratio, correction)
            if plant_inputs is not None:
                _copy(prev, der)        # its outputs after its last exchange: this step's start
            else:
                veh.extrapolate_lagged(prev, prev2, lagged)
                if chain is None:
                    veh.rhs(x, delta, brake, drive_total, run.mu, lagged, p, t, dx, jac, der, ws)
                else:                               # the tires' relaxation, a mu-split
                    ch.plant_rhs(x, delta, brake, drive_total, lagged, p, t, dx, jac, der, ws, kst, i, K_CHAIN, dt,
                                 chain[i], run, first)
            if chain is not None:
                ch.sense_derived(kst, i, K_CHAIN, k, x, dx, der, chain[i], plant_inputs is None, drive_total)
            if ecu_tick:
                # The accelerometer as the ECU samples it: this period's reading, used at the next
                # (one ECU period of latency, whatever the integration step). An external plant's
                # stage writes its reading after every exchange.
                ay_held = der[veh.D_AY_SENSOR]
                ecu_tick = False
            if k == next_rec:
                next_rec += every
                record_step(rec, i, k // every, hwk, delta, correction, x, out, der, brake, drive_total)
                record_wheels(rec, i, k // every, out, run.actuate_dyc, ws, plant_inputs is None)
                if chain is not None:
                    record_chain(rec, i, k // every, kst)
            if plant_inputs is not None:
                # The step's inputs for the plant stage, which exchanges the step and applies end_step.
                plant_inputs[i, P_ROAD_WHEEL], plant_inputs[i, P_HANDWHEEL] = delta, hwk
                plant_inputs[i, P_CORRECTION], plant_inputs[i, P_DRIVE] = correction, drive_total
                for w in range(4):
                    plant_inputs[i, P_BRAKE + w] = brake[w]
            # Actuators (ivdc_bench.plant.actuators) to the step's end, the step's command held over it:
            # the step's right-hand side took their values at its start (an actuator moved first would
            # lead its command by one step: a first-order error in dt). What acts is zero for a
            # subsystem that does not.
            if chain is not None:           # the hardware chain's AFS motor
                correction = ch.afs_step(kst, i, K_CHAIN, k, out[ivdc.O_AFS] * run.actuate_afs, correction,
                                         limits.afs_max_step_rad, limits.afs_max_angle_rad, dt, chain[i])
            else:
                correction = afs_actuator(correction, out[ivdc.O_AFS] * run.actuate_afs,
                                          limits.afs_max_step_rad, limits.afs_max_angle_rad)
            for w in range(4):
                if chain is not None:       # the hardware chain's brake system (hydraulics, ABS)
                    brake[w] = ch.brake_step(kst, i, K_CHAIN, w, k, out[ivdc.O_BRAKE + w] * run.actuate_dyc, brake[w],
                                             p.brake_lag_factor, p.brake_max_torque_nm, chain[i])
                else:
                    brake[w] = brake_actuator(brake[w], out[ivdc.O_BRAKE + w] * run.actuate_dyc,
                                              p.brake_lag_factor, p.brake_max_torque_nm)
            if plant_inputs is not None:
                break
            if k == n_steps:
                break
            integrate(x, dx, dx_prev, w_prev, first, jac, dt, x_new)
            first = False
            veh.shift_lagged(der, prev, prev2)
            for w in range(4):
                w_prev[w] = x[veh.W_FL + w]
            _copy(dx, dx_prev)
            escaped = oc.state_escape(x_new, der)       # every state column, and the accelerations
            # The outcome (its rules: ivdc_bench.sim.outcomes), kept in registers between the chunk's
            # ends; end_step applies the same to a plant stage outside the loop.
            outcome, event, stop = oc.motion_outcome(outcome, escaped, abs(der[veh.D_BETA]),
                                                     abs(x[veh.PSI] - heading0), limits.spin_side_slip_rad,
                                                     limits.spin_heading_rad, limits.abort_side_slip_rad)
            if event:
                event_t = k * dt
                if escaped >= 0:
                    kst[i, K_EVENT_WHAT] = escaped
                    kst[i, K_EVENT_VALUE] = oc.escape_value(x_new, der, escaped)
            if stop:
                ist[i, I_N_VALID] = oc.valid_samples(k, every, escaped >= 0)
                alive = False
                break
            _copy(x_new, x)
        _copy(x, kst[i, :K_MEM])
        _copy(mem, kst[i, K_MEM:K_BRAKE])
        _copy(brake, kst[i, K_BRAKE:K_CORR])
        _copy(out, kst[i, K_OUT:K_PREV])
        _copy(prev, kst[i, K_PREV:K_DX_PREV])
        _copy(dx_prev, kst[i, K_DX_PREV:K_PREV2])
        _copy(prev2, kst[i, K_PREV2:K_W_PREV])
        _copy(w_prev, kst[i, K_W_PREV:K_AY_HELD])
        kst[i, K_CORR] = correction
        kst[i, K_DRIVER_HW], kst[i, K_PATH_I] = driver_hw, path_i
        kst[i, K_AY_HELD] = ay_held
        kst[i, K_EVENT_T] = event_t
        ist[i, I_OUTCOME] = outcome
        ist[i, I_ALIVE] = 1 if alive else 0
