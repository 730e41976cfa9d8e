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

from .. import tire
from .. import vehicle as veh
from .._jit import NO_JIT
from ..controller import ivdc
from ..records import record_array
from . import loop
from .response import OUTCOMES, Response
from .signals import N_RECORDED, NAMES

#: Work (runs x steps) per loop call when a progress callback is given: a few calls a second,
#: and the call overhead stays far below 1 %. Never fewer than :data:`MIN_CHUNK_STEPS` steps.
CHUNK_WORK = 200_000
MIN_CHUNK_STEPS = 500


class Batch(NamedTuple):
    """The runs of one simulation; per-run fields are ``(n,)`` arrays, SI.

    handwheel : callable ``t [s] -> (n,) handwheel angle [rad]``; called with a column of
        times ``(n_steps, 1)`` when it broadcasts (every :class:`ivdc_bench.maneuvers.Profile`
        does), else once per step with a float
    initial_speed_mps : (n,)
    target_speed_mps : (n,) speed held by the driver; nan = coast (throttle released)
    mu : (n,) road friction
    actuate_afs, actuate_dyc : (n,) bool, whether the controller's commands act
    t_end_s : length of every run [s]
    labels : one string per run (kept with the results)
    """

    handwheel: Callable[[float], np.ndarray]
    initial_speed_mps: np.ndarray
    target_speed_mps: np.ndarray
    mu: np.ndarray
    actuate_afs: np.ndarray
    actuate_dyc: np.ndarray
    t_end_s: float
    labels: tuple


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


def _handwheel_table(fn, k0: int, k1: int, dt: float, n: int) -> np.ndarray:
    """Handwheel angles of steps ``k0 .. k1-1`` of every run, ``(k1 - k0, n)`` [rad]."""
    t = np.arange(k0, k1) * dt
    try:
        table = np.asarray(fn(t[:, None]), dtype=float)
        return np.ascontiguousarray(np.broadcast_to(table, (len(t), n)))
    except (TypeError, ValueError):   # a profile written for a scalar time: call it per step
        return np.ascontiguousarray(np.stack([np.broadcast_to(np.asarray(fn(tk), float), (n,)) for tk in t]))


def simulate(vehicle: veh.VehicleParams, controller: ivdc.ControllerParams, batch: Batch,
             settings: Settings = Settings(), progress: Optional[Callable[[float], None]] = None) -> Response:
    """Simulate a batch of closed-loop runs (the step: :mod:`ivdc_bench.sim.loop`).

    ``progress(fraction)`` is called between chunks of steps when given.
    """
    dt = settings.dt_s
    n = len(batch.labels)
    n_steps = int(round(batch.t_end_s / dt))
    every = max(1, int(round(1.0 / (settings.output_rate_hz * dt))))
    ctrl_every = 1 if settings.controller_period_s is None else max(1, int(round(settings.controller_period_s / dt)))
    n_out = n_steps // every + 1

    plant = veh.record(vehicle, n, dt)
    tires = tire.record(vehicle.tire, n)
    ctrl = ivdc.record(controller, n)
    runs = record_array({"mu": batch.mu, "target_speed_mps": batch.target_speed_mps,
                         "actuate_afs": np.asarray(batch.actuate_afs, float),
                         "actuate_dyc": np.asarray(batch.actuate_dyc, float)}, n)
    limits = record_array({
        "dt_s": dt, "afs_max_step_rad": settings.afs_max_rate_rad_s * dt,
        "afs_max_angle_rad": settings.afs_max_angle_rad, "spin_side_slip_rad": settings.spin_side_slip_rad,
        "spin_heading_rad": np.nan if settings.spin_heading_rad is None else settings.spin_heading_rad,
        "abort_side_slip_rad": settings.abort_side_slip_rad}, 1)
    if not NO_JIT:   # the compiled loop reads plain structured arrays (numba types them fastest)
        plant, tires, ctrl, runs = (a.view(np.ndarray) for a in (plant, tires, ctrl, runs))
        limits = limits.view(np.ndarray)
    rho_chi = np.ascontiguousarray(controller.rho_chi, dtype=float)
    rho_values = np.ascontiguousarray(controller.rho_values, dtype=float)

    kst = np.zeros((n, loop.N_KSTATE))
    kst[:, :veh.N_STATES] = veh.initial_state(n, batch.initial_speed_mps, vehicle)
    kst[:, loop.K_EVENT_T] = np.nan
    kst[:, loop.K_HEADING0] = kst[:, veh.PSI]
    ist = np.zeros((n, loop.N_ISTATE), np.int64)
    ist[:, loop.I_ALIVE] = 1
    ist[:, loop.I_N_VALID] = n_out
    rec = np.full((N_RECORDED, n, n_out), np.nan)

    work = loop.scratch()
    total = n_steps + 1
    chunk = total if progress is None else max(MIN_CHUNK_STEPS, CHUNK_WORK // max(n, 1))
    k0 = 0
    while k0 < total:
        k1 = min(total, k0 + chunk)
        loop.advance(k0, k1, n_steps, every, ctrl_every, _handwheel_table(batch.handwheel, k0, k1, dt, n),
                     runs, plant, tires, ctrl, rho_chi, rho_values, limits, kst, ist, rec, work)
        k0 = k1
        if progress is not None:
            progress(min(k0, n_steps) / n_steps if n_steps else 1.0)
        if not ist[:, loop.I_ALIVE].any():
            break

    signals = {"time_s": np.arange(n_out) * every * dt}
    for s, name in enumerate(NAMES[1:]):
        signals[name] = rec[s]
    outcome = tuple(OUTCOMES[code] for code in ist[:, loop.I_OUTCOME])
    return Response(signals, ist[:, loop.I_N_VALID].copy(), outcome, kst[:, loop.K_EVENT_T].copy(),
                    tuple(batch.labels))
