"""The lanes prototype's loop (issue 32; measured by ``python -m benchmarks.lanes_prototype --loop``):
a batch stepped step after step, the runs side by side, the tire forces of every live run in one call.

Not the package's path: measured against the scalar loop (:func:`ivdc_bench.sim.loop.advance`), it
gave no real gain once the scalar loop's four tires run in one vector (docs/speed.md, issue 32), so
the package steps every batch by the scalar loop, and this stays a benchmark that reproduces the
figure.

The scalar loop steps each run through a whole chunk before the next. Here the loop over the runs
is inside the loop over the steps, and the tire forces of all live runs of a step are one call of
:func:`ivdc_bench.plant.tire.tire_forces` over ``4 m`` tires (the runs' wheel scratch side by side,
``(N_WHEEL_ROWS, 4 n)``), which the compiler evaluates in full vectors. Everything else of the step
is the loop's own kernels called per run, in the loop's order (:func:`before_tires`: the handwheel,
the chain's sensing and its ECU sample, the ECU, the actuators, the driver, the first stage of the
right-hand side, :func:`ivdc_bench.plant.vehicle.wheel_slips`; :func:`after_tires`: its last stage,
:func:`ivdc_bench.plant.vehicle.body_derivatives`, the tires' relaxation, the chain's derived
sensing, the record, the integrator and the outcome): the same arithmetic in the same order on each
run, so the results are the scalar loop's to the bit (``tests/sim/test_lanes_prototype.py``). A
run's state stays in its row of ``kst`` (the scalar loop holds it in scratch arrays for a chunk); a
run that ends leaves the live list, so the next steps' calls and the tire call cover the live runs
alone.

For a batch whose stages are all compiled (the built-in plant, the compiled IVDC, either hardware
chain), whose runs share one tire record and one road friction and have no mu-split (the tire call
takes one of each: :func:`usable`). :func:`simulate` runs a batch through
:func:`ivdc_bench.sim.cosimulation.simulate_here` with this loop in place of the scalar one.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ivdc_bench._kernels.jit import kernel
from ivdc_bench.controller import ivdc
from ivdc_bench.plant import vehicle as veh
from ivdc_bench.plant.actuators import afs_actuator, brake_actuator
from ivdc_bench.plant.driver import drive_torque, human_handwheel, path_arc_position, path_nearest, preview_handwheel
from ivdc_bench.plant.steering import road_wheel_angle
from ivdc_bench.plant.tire import tire_forces
from ivdc_bench.sim import chain as ch
from ivdc_bench.sim import cosimulation
from ivdc_bench.sim import outcomes as oc
from ivdc_bench.sim.loop import (
    I_ALIVE,
    I_N_VALID,
    I_OUTCOME,
    K_AY_HELD,
    K_BRAKE,
    K_CHAIN,
    K_CORR,
    K_DRIVER_HW,
    K_DX_PREV,
    K_EVENT_T,
    K_EVENT_VALUE,
    K_EVENT_WHAT,
    K_HEADING0,
    K_MEM,
    K_OUT,
    K_PATH_I,
    K_PREV,
    K_PREV2,
    K_W_PREV,
    _copy,
    integrate,
    record_chain,
    record_step,
    record_wheels,
)


class Lanes(NamedTuple):
    """The lanes' working arrays for a batch of ``n`` runs (:func:`scratch`); slot ``j`` holds the
    ``j``-th live run of the step."""

    live: np.ndarray       # (n,) int64: the live runs, in order
    der: np.ndarray        # (n, N_DERIVED) derived outputs of each slot's run
    wheels: np.ndarray     # (N_WHEEL_ROWS, 4 n) wheel scratch, slot j's wheels in columns 4j .. 4j+3
    steps: np.ndarray      # (n, 3) each slot's handwheel, road-wheel angle and drive torque of the step
    x_new: np.ndarray      # (N_STATES,) a run's state after the step
    dx: np.ndarray         # (N_STATES,) its derivative
    jac: np.ndarray        # (4,) its wheel-spin self-coupling bounds
    lagged: np.ndarray     # (N_DERIVED,) its algebraic loops' inputs


def scratch(n: int) -> Lanes:
    """Fresh working arrays of :func:`advance` for ``n`` runs."""
    return Lanes(np.zeros(n, np.int64), np.empty((n, veh.N_DERIVED)), np.empty((veh.N_WHEEL_ROWS, 4 * n)),
                 np.empty((n, 3)), np.empty(veh.N_STATES), np.empty(veh.N_STATES), np.empty(4),
                 np.empty(veh.N_DERIVED))


def usable(runs, tires, settings) -> bool:
    """Whether a batch can step in lanes (see the module docstring): the loop's per-run and tire
    records, the simulation's settings."""
    if settings.plant is not None or settings.external_controller is not None:
        return False
    runs, tires = np.asarray(runs), np.asarray(tires)
    if not np.all(runs["mu"] == runs["mu"][0]):
        return False
    if any(np.any(np.isfinite(runs[f"mu_{w}"])) for w in ("lf", "rf", "lr", "rr")):
        return False
    return all(np.all(tires[f] == tires[f][0]) for f in tires.dtype.names)


@kernel
def before_tires(k, k0, i, j, ecu_step, record_due, ctrl_every, hw, path, run, p, c, rho_chi, rho_values, lim, kst,
                 lanes, chain):
    """Run ``i`` (slot ``j``) at step ``k`` up to its tires' inputs: :func:`ivdc_bench.sim.loop.advance`'s
    steps 1-5 to the first stage of the right-hand side, on the run's row of ``kst``."""
    dt = lim.dt_s
    ctrl_dt = dt * ctrl_every
    x, mem = kst[i, :K_MEM], kst[i, K_MEM:K_BRAKE]
    out, prev, prev2 = kst[i, K_OUT:K_PREV], kst[i, K_PREV:K_DX_PREV], kst[i, K_PREV2:K_W_PREV]
    correction = kst[i, K_CORR]
    afs_acts = run.actuate_afs != 0.0
    dyc_acts = run.actuate_dyc != 0.0
    if run.closed_loop != 0.0:
        path_i = path_nearest(path, int(kst[i, K_PATH_I]), x[veh.X], x[veh.Y])
        s_m = path_arc_position(path, run.path_ds_m, path_i, x[veh.X], x[veh.Y])
        aim = preview_handwheel(path, run.path_ds_m, s_m, x[veh.X], x[veh.Y], x[veh.PSI], x[veh.VX], run)
        hwk = human_handwheel(kst[i, K_DRIVER_HW], aim, run.driver_lag_factor, run.driver_max_step_rad,
                              run.driver_max_angle_rad)
        kst[i, K_DRIVER_HW], kst[i, K_PATH_I] = hwk, path_i
    else:
        hwk = hw[k - k0, i]
    if chain is not None:
        ch.sense_state(kst, i, K_CHAIN, k, x, dt, chain[i])
    if ecu_step:
        mem[ivdc.M_CORRECTION_PREV] = correction
        if chain is not None:
            ch.ecu_sample(kst, i, K_CHAIN, k // ctrl_every, k * dt, x, hwk, chain[i])
            ivdc.controller_step(mem, kst[i, K_CHAIN + ch.C_M_HW], kst[i, K_CHAIN + ch.C_M_R],
                                 kst[i, K_CHAIN + ch.C_M_AY], kst[i, K_CHAIN + ch.C_M_VX], ctrl_dt, c,
                                 rho_chi, rho_values, out, afs_acts, afs_acts or record_due, dyc_acts, record_due)
        else:
            ivdc.controller_step(mem, hwk, x[veh.R], kst[i, K_AY_HELD], x[veh.VX], ctrl_dt, c, rho_chi,
                                 rho_values, out, afs_acts, afs_acts or record_due, dyc_acts, record_due)
    omega_mean = 0.25 * (x[veh.W_FL] + x[veh.W_FR] + x[veh.W_RL] + x[veh.W_RR])
    target_speed = run.target_speed_mps if x[veh.X] < run.release_x_m else math.nan
    drive_total = drive_torque(x[veh.VX], target_speed, omega_mean, p.wheel_radius_m, p)
    delta = road_wheel_angle(hwk, p.steering_ratio, correction)
    lagged, der, ws = lanes.lagged, lanes.der[j], lanes.wheels[:, 4 * j:4 * j + 4]
    veh.extrapolate_lagged(prev, prev2, lagged)
    relaxed = False
    if chain is not None:
        relaxed = chain[i].relax_on != 0.0
    if relaxed:         # the tires' lagged slips (as chain.plant_rhs)
        veh.wheel_slips(x, delta, lagged, p, der, ws, kst[i, K_CHAIN + ch.C_RELAX:K_CHAIN + ch.C_RELAX + ch.N_RELAX])
    else:
        veh.wheel_slips(x, delta, lagged, p, der, ws, None)
    lanes.steps[j, 0], lanes.steps[j, 1], lanes.steps[j, 2] = hwk, delta, drive_total


@kernel
def after_tires(k, i, j, n_steps, every, ecu_step, first, run, p, t, lim, kst, ist, rec, lanes, chain):
    """Run ``i`` (slot ``j``) at step ``k`` from its tire forces on: :func:`ivdc_bench.sim.loop.advance`'s
    last stage of the right-hand side, the record, the integrator and the outcome. False when the run
    stops."""
    dt = lim.dt_s
    x, brake, out = kst[i, :K_MEM], kst[i, K_BRAKE:K_CORR], kst[i, K_OUT:K_PREV]
    prev, dx_prev = kst[i, K_PREV:K_DX_PREV], kst[i, K_DX_PREV:K_PREV2]
    prev2, w_prev = kst[i, K_PREV2:K_W_PREV], kst[i, K_W_PREV:K_AY_HELD]
    x_new, dx, jac = lanes.x_new, lanes.dx, lanes.jac
    der, ws = lanes.der[j], lanes.wheels[:, 4 * j:4 * j + 4]
    hwk, delta, drive_total = lanes.steps[j, 0], lanes.steps[j, 1], lanes.steps[j, 2]
    veh.body_derivatives(x, brake, drive_total, p, t, dx, jac, der, ws)
    if chain is not None:
        if chain[i].relax_on != 0.0:
            ch.relax_step(kst, i, K_CHAIN, ws, dt, chain[i], t, first)
        ch.sense_derived(kst, i, K_CHAIN, k, x, dx, der, chain[i], True, drive_total)
    if ecu_step:
        kst[i, K_AY_HELD] = der[veh.D_AY_SENSOR]
    if k % every == 0:
        record_step(rec, i, k // every, hwk, delta, kst[i, K_CORR], x, out, der, brake, drive_total)
        record_wheels(rec, i, k // every, out, run.actuate_dyc, ws, True)
        if chain is not None:
            record_chain(rec, i, k // every, kst)
    # The actuators to the step's end (as the scalar loop: its right-hand side took their values at its start).
    if chain is not None:
        correction = ch.afs_step(kst, i, K_CHAIN, k, out[ivdc.O_AFS] * run.actuate_afs, kst[i, K_CORR],
                                 lim.afs_max_step_rad, lim.afs_max_angle_rad, dt, chain[i])
    else:
        correction = afs_actuator(kst[i, K_CORR], out[ivdc.O_AFS] * run.actuate_afs, lim.afs_max_step_rad,
                                  lim.afs_max_angle_rad)
    for w in range(4):
        if chain is not None:
            brake[w] = ch.brake_step(kst, i, K_CHAIN, w, k, out[ivdc.O_BRAKE + w] * run.actuate_dyc, brake[w],
                                     p.brake_lag_factor, p.brake_max_torque_nm, chain[i])
        else:
            brake[w] = brake_actuator(brake[w], out[ivdc.O_BRAKE + w] * run.actuate_dyc, p.brake_lag_factor,
                                      p.brake_max_torque_nm)
    kst[i, K_CORR] = correction
    if k == n_steps:
        return True
    integrate(x, dx, dx_prev, w_prev, first, jac, dt, x_new)
    veh.shift_lagged(der, prev, prev2)
    for w in range(4):
        w_prev[w] = x[veh.W_FL + w]
    _copy(dx, dx_prev)
    escaped = oc.state_escape(x_new, der)
    outcome, event, stop = oc.motion_outcome(ist[i, I_OUTCOME], escaped, abs(der[veh.D_BETA]),
                                             abs(x[veh.PSI] - kst[i, K_HEADING0]), lim.spin_side_slip_rad,
                                             lim.spin_heading_rad, lim.abort_side_slip_rad)
    ist[i, I_OUTCOME] = outcome
    if event:
        kst[i, K_EVENT_T] = k * dt
        if escaped >= 0:
            kst[i, K_EVENT_WHAT] = escaped
            kst[i, K_EVENT_VALUE] = oc.escape_value(x_new, der, escaped)
    if stop:
        ist[i, I_N_VALID] = oc.valid_samples(k, every, escaped >= 0)
        ist[i, I_ALIVE] = 0
        return False
    _copy(x_new, x)
    return True


@kernel
def advance(k0, k1, n_steps, every, ctrl_every, hw, path, runs, plant, tires, ctrl, rho_chi, rho_values, limits,
            kst, ist, rec, lanes, chain=None):
    """Steps ``k0 .. k1-1`` of every live run of a batch, the runs side by side (the module
    docstring); the arguments are :func:`ivdc_bench.sim.loop.advance`'s, its ``work`` the
    :class:`Lanes` arrays, for the compiled plant and ECU only."""
    lim = limits[0]
    live = lanes.live
    m = 0
    for i in range(kst.shape[0]):
        if ist[i, I_ALIVE] != 0:
            live[m] = i
            m += 1
    if m == 0:
        return
    mu, t0 = runs[0].mu, tires[0]          # one of each for the batch (usable)
    ws = lanes.wheels
    for k in range(k0, k1):
        ecu_step = k % ctrl_every == 0
        next_rec = (k + every - 1) // every * every
        record_due = next_rec < k + ctrl_every and next_rec <= n_steps     # recorded before the next period
        first = k == 0
        for j in range(m):
            i = live[j]
            before_tires(k, k0, i, j, ecu_step, record_due, ctrl_every, hw, path, runs[i], plant[i], ctrl[i], rho_chi,
                         rho_values, lim, kst, lanes, chain)
        n_tires = 4 * m
        tire_forces(ws[veh.W_KAPPA, :n_tires], ws[veh.W_ALPHA, :n_tires], ws[veh.W_FZ, :n_tires], mu, t0,
                    ws[veh.W_KY_SCALE, :n_tires], ws[veh.W_FX, :n_tires], ws[veh.W_FY, :n_tires])
        kept = 0
        for j in range(m):
            i = live[j]
            if after_tires(k, i, j, n_steps, every, ecu_step, first, runs[i], plant[i], tires[i], lim, kst, ist, rec,
                           lanes, chain):
                live[kept] = i          # the live runs stay in order; an ended run leaves the lanes
                kept += 1
        m = kept
        if m == 0:
            return


def simulate(vehicle, controller, batch, settings, **kw):
    """:func:`ivdc_bench.sim.cosimulation.simulate_here` of a batch (``kw`` its options) with this
    loop in place of the scalar one; ValueError for a batch it cannot take (:func:`usable`)."""
    real_drive = cosimulation.drive

    def drive(state, n_steps, every, ctrl_every, handwheel, chunk, progress=None, controller=None, plant=None,
              chain=None):
        runs, tires = state[1], state[3]
        if controller is not None or plant is not None or not usable(runs, tires, settings):
            raise ValueError("the lanes take batches of compiled stages, one tire record, one mu, no mu-split")
        work = scratch(state[8].shape[0])
        total = n_steps + 1
        for k0 in range(0, total, chunk):
            k1 = min(total, k0 + chunk)
            advance(k0, k1, n_steps, every, ctrl_every, handwheel(k0, k1), *state[:-1], work, chain)
            if progress is not None:
                progress(min(k1, n_steps) / n_steps if n_steps else 1.0)

    cosimulation.drive = drive
    try:
        return cosimulation.simulate_here(vehicle, controller, batch, settings, **kw)
    finally:
        cosimulation.drive = real_drive
