"""Simulate a batch of closed-loop runs: the Python side of the one loop.

One call simulates ``n`` runs side by side; every array has the run as its leading axis, so a
whole amplitude sweep (both vehicles, both directions) is one simulation and a single run is
a batch of one. :func:`simulate` builds the parameter records once, tabulates the handwheel
chunk by chunk, calls the compiled loop (:func:`ivdc_bench.sim.loop.advance`) and returns a
:class:`ivdc_bench.sim.response.Response`.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Optional

import numpy as np

from .._kernels.jit import NO_JIT
from .._kernels.records import record_array
from ..controller import ivdc
from ..controller.interface import Measurements
from ..plant import driver, tire
from ..plant import vehicle as veh
from ..plant.driver import path_fields
from . import compile_ahead, loop
from . import outcomes as oc
from .handwheel import handwheel_table, step_counts
from .response import OUTCOMES, Response
from .signals import N_RECORDED, NAMES

#: The preview driver's fields of the loop's per-run record (zero for open-loop runs).
_DRIVER_FIELDS = ("preview_time_s", "min_preview_m", "driver_gain", "driver_understeer_rad_per_mps2",
                  "driver_wheelbase_m", "driver_steering_ratio", "driver_lag_factor", "driver_max_step_rad",
                  "driver_max_angle_rad")

#: Work (runs x steps) per loop call when a progress callback is given: a few calls a second,
#: and the call overhead stays far below 1 %. Never fewer than :data:`MIN_CHUNK_STEPS` steps.
CHUNK_WORK = 200_000
MIN_CHUNK_STEPS = 500


class PathFollowing(NamedTuple):
    """The closed-loop lateral driver of a batch (:mod:`ivdc_bench.plant.driver`, preview path follower).

    path : (2, m) x and y of the path [m] (ground axes), points at equal arc-length spacing
    ds_m : that spacing [m]
    driver : the driver's parameters (fields of :func:`ivdc_bench.plant.driver.path_fields`' ``driver``)
    release_x_m : (n,) ground x past which the driver releases the throttle (coasts) [m];
        inf = holds the target speed throughout
    initial_x_m, initial_y_m : start of the CG [m] (heading 0, along x)
    """

    path: np.ndarray
    ds_m: float
    driver: object
    release_x_m: np.ndarray
    initial_x_m: float = 0.0
    initial_y_m: float = 0.0


class Batch(NamedTuple):
    """The runs of one simulation; per-run fields are ``(n,)`` arrays, SI.

    handwheel : callable ``t [s] -> (n,) handwheel angle [rad]``; called with a column of
        times ``(n_steps, 1)`` when it broadcasts (every :class:`ivdc_bench.procedures.maneuvers.Profile`
        does), else once per step with a float
    initial_speed_mps : (n,)
    target_speed_mps : (n,) speed held by the driver; nan = coast (throttle released)
    mu : (n,) road friction
    actuate_afs, actuate_dyc : (n,) bool, whether the controller's commands act
    t_end_s : length of every run [s]
    labels : one string per run (kept with the results)
    path_following : the closed-loop lateral driver (then ``handwheel`` is not read); None =
        the handwheel of ``handwheel`` (open loop)
    """

    handwheel: Callable[[float], np.ndarray]
    initial_speed_mps: np.ndarray
    target_speed_mps: np.ndarray
    mu: np.ndarray
    actuate_afs: np.ndarray
    actuate_dyc: np.ndarray
    t_end_s: float
    labels: tuple
    path_following: Optional[PathFollowing] = None


class Settings(NamedTuple):
    """Integration and outcome settings, SI."""

    dt_s: float = 1e-3
    controller_period_s: Optional[float] = None  # None = every step
    output_rate_hz: float = 200.0
    afs_max_angle_rad: float = np.deg2rad(30.0)
    afs_max_rate_rad_s: float = np.deg2rad(300.0)
    spin_side_slip_rad: float = np.deg2rad(30.0)
    spin_heading_rad: Optional[float] = None     # None = heading criterion off (DLC)
    abort_side_slip_rad: float = np.deg2rad(120.0)
    #: None = the compiled IVDC; else a spec whose ``make()`` builds a controller of
    #: :mod:`ivdc_bench.controller.interface` (a Python class, an FMU), stepped every ECU period.
    external_controller: Optional[object] = None
    #: None = the built-in 8-DOF plant (compiled); else a plant FMU
    #: (:class:`ivdc_bench.sim.fmu_plant.FmuPlantSpec`).
    plant: Optional[object] = None
    #: Longest one call into a user's FMU may take [s]; past it the run ends as a timeout
    #: (``simulation.fmu_call_timeout_s``; :mod:`ivdc_bench.sim.contained`).
    fmu_call_timeout_s: float = 30.0


def _run_states(ist, kst) -> oc.RunStates:
    """The compiled loop's per-run outcome state as :class:`outcomes.RunStates` (views)."""
    return oc.RunStates(ist[:, loop.I_ALIVE], ist[:, loop.I_OUTCOME], kst[:, loop.K_EVENT_T], ist[:, loop.I_N_VALID])


def _advance_external(controller, spec, acting, k0, k1, dt, n_steps, every, ctrl_every, table, closed_loop, state,
                      failures):
    """Steps ``k0 .. k1-1`` with a controller of :mod:`ivdc_bench.controller.interface`: at each
    ECU period it reads the measurements of the runs it acts in (``acting``, the indices of the
    batch's runs it was reset for) from the runs' state, its commands go into the held output
    ``kst[:, K_OUT:]`` (:func:`outcomes.controller_period`, which ends a run whose controller
    fails), and the compiled loop advances the plant to the next period. (A closed-loop driver's
    handwheel is the one of the step before: the driver's own step runs inside the loop.)"""
    kst, ist = state[8], state[9]
    who = getattr(spec, "label", type(controller).__name__)
    runs = _run_states(ist, kst)
    rows = slice(None) if len(acting) == len(kst) else acting      # every run: views, not gathers
    ka = k0
    while ka < k1:
        kb = min(k1, (ka // ctrl_every + 1) * ctrl_every)
        if ka % ctrl_every == 0 and ist[rows, loop.I_ALIVE].any():
            hw = kst[rows, loop.K_DRIVER_HW] if closed_loop else table[ka - k0][rows]
            m = Measurements(ka * dt, hw.copy(), kst[rows, veh.R].copy(), kst[rows, loop.K_AY_HELD].copy(),
                             kst[rows, veh.VX].copy(), kst[rows, veh.W_FL:veh.W_RR + 1].copy(),
                             kst[rows, loop.K_CORR].copy())
            oc.controller_period(controller, who, acting, m, ka * dt, max(1, (ka + every - 1) // every), runs,
                                 failures, kst[:, loop.K_OUT:loop.K_PREV])
        loop.advance(ka, kb, n_steps, every, ctrl_every, table[ka - k0:kb - k0], *state)
        ka = kb


def acting_runs(batch: Batch) -> np.ndarray:
    """The runs in which the controller acts (``actuate_afs`` or ``actuate_dyc``): the only runs a
    controller of :mod:`ivdc_bench.controller.interface` is called in. In the others (the
    uncontrolled baseline, the controller-off characterization) the bench runs no controller."""
    return np.asarray(batch.actuate_afs, bool) | np.asarray(batch.actuate_dyc, bool)


def simulate(vehicle: veh.VehicleParams, controller: ivdc.ControllerParams, batch: Batch,
             settings: Settings = Settings(), progress: Optional[Callable[[float], None]] = None,
             record: Optional[np.ndarray] = None, skip: Optional[np.ndarray] = None) -> Response:
    """Simulate a batch of closed-loop runs (the step: :mod:`ivdc_bench.sim.loop`).

    ``progress(fraction)`` is called between chunks of steps when given. A user's FMU (a plant
    FMU, a controller FMU that acts in some run) runs in a worker process whose crash or hang ends
    only the run it was stepping (:mod:`ivdc_bench.sim.contained`). ``record``: the
    ``(N_RECORDED, n, n_samples)`` array to record into (default: a new one); ``skip``: (n,) bool,
    runs not to simulate (their outcome is the caller's).
    """
    from . import contained

    if contained.needed(batch, settings) and not contained.inside():
        return contained.simulate_contained(vehicle, controller, batch, settings, progress)
    if settings.plant is not None:
        from .fmu_plant import simulate_fmu_plant

        return simulate_fmu_plant(vehicle, controller, batch, settings, progress, record, skip)
    n = len(batch.labels)
    dt, n_steps, every, ctrl_every, n_out = step_counts(batch.t_end_s, settings)

    plant = veh.record(vehicle, n, dt)
    tires = tire.record(vehicle.tire, n)
    ctrl = ivdc.record(controller, n)
    follow = batch.path_following
    if follow is None:   # open loop: the driver's fields are never read
        path, lateral = np.zeros((2, 2)), {"closed_loop": 0.0, "release_x_m": np.inf, "path_ds_m": 1.0,
                                           **{k: 0.0 for k in _DRIVER_FIELDS}}
    else:
        path = np.ascontiguousarray(follow.path, dtype=float)
        lateral = {"closed_loop": 1.0, "release_x_m": np.asarray(follow.release_x_m, float),
                   "path_ds_m": float(follow.ds_m),
                   **path_fields(follow.driver, dt, vehicle.lf_m + vehicle.lr_m, vehicle.steering_ratio)}
    runs = record_array({"mu": batch.mu, "target_speed_mps": batch.target_speed_mps,
                         "actuate_afs": np.asarray(batch.actuate_afs, float),
                         "actuate_dyc": np.asarray(batch.actuate_dyc, float), **lateral}, n)
    limits = record_array({
        "dt_s": dt, "afs_max_step_rad": settings.afs_max_rate_rad_s * dt,
        "afs_max_angle_rad": settings.afs_max_angle_rad, "spin_side_slip_rad": settings.spin_side_slip_rad,
        "spin_heading_rad": np.nan if settings.spin_heading_rad is None else settings.spin_heading_rad,
        "abort_side_slip_rad": settings.abort_side_slip_rad,
        "external_ecu": float(settings.external_controller is not None)}, 1)
    if not NO_JIT:   # the compiled loop reads plain structured arrays (numba types them fastest)
        plant, tires, ctrl, runs = (a.view(np.ndarray) for a in (plant, tires, ctrl, runs))
        limits = limits.view(np.ndarray)
    rho_chi = np.ascontiguousarray(controller.rho_chi, dtype=float)
    rho_values = np.ascontiguousarray(controller.rho_values, dtype=float)

    kst = np.zeros((n, loop.N_KSTATE))
    kst[:, :veh.N_STATES] = veh.initial_state(n, batch.initial_speed_mps, vehicle)
    kst[:, loop.K_EVENT_T] = np.nan
    kst[:, loop.K_EVENT_WHAT] = -1.0
    if follow is not None:
        kst[:, veh.X], kst[:, veh.Y] = follow.initial_x_m, follow.initial_y_m
        kst[:, loop.K_PATH_I] = driver.path_nearest(path, 0, follow.initial_x_m, follow.initial_y_m)
    kst[:, loop.K_HEADING0] = kst[:, veh.PSI]
    ist = np.zeros((n, loop.N_ISTATE), np.int64)
    ist[:, loop.I_ALIVE] = 1
    ist[:, loop.I_N_VALID] = n_out
    skip = np.zeros(n, bool) if skip is None else np.asarray(skip, bool)
    ist[skip, loop.I_ALIVE] = 0
    if record is None:
        rec = np.full((N_RECORDED, n, n_out), np.nan)
    else:
        rec = record
        rec[...] = np.nan
    failures = [None] * n

    work = loop.scratch()
    total = n_steps + 1
    chunk = total if progress is None else max(MIN_CHUNK_STEPS, CHUNK_WORK // max(n, 1))
    state = (path, runs, plant, tires, ctrl, rho_chi, rho_values, limits, kst, ist, rec, work)
    external, acting = None, np.flatnonzero(acting_runs(batch) & ~skip)
    if settings.external_controller is not None:
        kst[np.setdiff1d(np.arange(n), acting), loop.K_OUT + ivdc.O_R_DES] = np.nan   # no controller: no target
        if acting.size:
            external = oc.start_controller(settings.external_controller, acting, dt * ctrl_every,
                                          _run_states(ist, kst), failures)
    compile_ahead.before_first_loop(state)   # a cold kernel cache: the loop compiles on two cores
    try:
        k0 = 0
        while k0 < total:
            k1 = min(total, k0 + chunk)
            table = (np.zeros((k1 - k0, n)) if follow is not None
                     else handwheel_table(batch.handwheel, k0, k1, dt, n))
            if external is None:
                loop.advance(k0, k1, n_steps, every, ctrl_every, table, *state)
            else:
                _advance_external(external, settings.external_controller, acting, k0, k1, dt, n_steps, every,
                                  ctrl_every, table, follow is not None, state, failures)
            k0 = k1
            if progress is not None:
                progress(min(k0, n_steps) / n_steps if n_steps else 1.0)
            if not ist[:, loop.I_ALIVE].any():
                break
    finally:
        if external is not None and callable(getattr(external, "close", None)):
            external.close()

    for i in np.flatnonzero(ist[:, loop.I_OUTCOME] == oc.CODE_DIVERGED):
        failures[i] = oc.Failure("built-in plant", oc.divergence_evidence(int(kst[i, loop.K_EVENT_WHAT]),
                                                                          float(kst[i, loop.K_EVENT_VALUE])))
    signals = {"time_s": np.arange(n_out) * every * dt}
    for s, name in enumerate(NAMES[1:]):
        signals[name] = rec[s]
    outcome = tuple(OUTCOMES[code] for code in ist[:, loop.I_OUTCOME])
    return Response(signals, ist[:, loop.I_N_VALID].copy(), outcome, kst[:, loop.K_EVENT_T].copy(),
                    tuple(batch.labels), tuple(failures))

