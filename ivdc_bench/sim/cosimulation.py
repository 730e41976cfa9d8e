"""The one loop's driver: a batch simulated in this process, its stages in or outside the compiled loop.

As FMPy's ``simulate_fmu`` runs one loop whatever the model behind it, the bench runs one: the
compiled loop (:func:`ivdc_bench.sim.loop.advance`) holds the step order, the ECU schedule, the
recorder and the outcome rules, and its plant and its ECU are stages, compiled into it by default
(the built-in 8-DOF plant, the IVDC) or outside it:

* a controller of :mod:`ivdc_bench.controller.interface` (a Python class, an FMU):
  :class:`ControllerStage`, called at the start of every ECU period; its commands go into the held
  output, which the loop holds as its own ECU's (``limits.external_ecu``);
* a plant FMU: :class:`ivdc_bench.sim.fmu_plant.FmuPlantStage`, at every integration step (its
  communication step); the loop computes the step's inputs and records it, the stage exchanges it
  (``doStep``) and applies the loop's outcome kernel (the loop's ``plant_inputs``).

:func:`drive` runs the compiled loop between the external stages: a whole chunk of steps when
every stage is compiled, an ECU period between a controller's calls, a step between a plant's
exchanges. :func:`simulate_here` builds the parameter records and the runs' state, starts the
stages, drives them and returns the :class:`ivdc_bench.sim.response.Response`.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from .._kernels.jit import NO_JIT
from .._kernels.records import record_array
from ..controller import ivdc
from ..controller import params as controller_params
from ..controller.interface import Measurements
from ..plant import driver, tire
from ..plant import vehicle as veh
from ..plant.driver import path_fields
from . import chain as ch
from . import compile_ahead, loop
from . import outcomes as oc
from .fmu_plant import FmuPlantStage
from .handwheel import handwheel_table, step_counts
from .outcome_names import OUTCOMES
from .response import Response
from .signals import INDEX, N_RECORDED, NAMES

#: The preview driver's fields of the loop's per-run record (zero for open-loop runs).
_DRIVER_FIELDS = ("preview_time_s", "min_preview_m", "driver_gain", "driver_understeer_rad_per_mps2",
                  "driver_wheelbase_m", "driver_steering_ratio", "driver_lag_factor", "driver_max_step_rad",
                  "driver_max_angle_rad")


def acting_runs(batch) -> np.ndarray:
    """The runs in which the controller acts (``actuate_afs`` or ``actuate_dyc``): the only runs a
    controller of :mod:`ivdc_bench.controller.interface` is called in. In the others (the
    uncontrolled baseline, the controller-off characterization) the bench runs no controller."""
    return np.asarray(batch.actuate_afs, bool) | np.asarray(batch.actuate_dyc, bool)


class ControllerStage:
    """A controller of :mod:`ivdc_bench.controller.interface` as the loop's ECU, for the runs where
    it acts (``acting``, indices into the batch): at each ECU period it reads their measurements
    from the runs' state (``kst``), and its commands go into the held output ``kst[:, K_OUT:]``
    (:func:`ivdc_bench.sim.outcomes.controller_period`, which ends a run whose controller fails).
    A closed-loop driver's handwheel is the one of the step before (the driver steps inside the loop)."""

    def __init__(self, controller, spec, acting, kst, ist, failures, dt: float, every: int, closed_loop: bool,
                 chain=None):
        self.controller, self.acting, self.kst, self.ist, self.failures = controller, acting, kst, ist, failures
        self.chain, self._x = chain, np.empty(veh.N_STATES)     # a realistic hardware chain's record, or None
        self.who = getattr(spec, "label", type(controller).__name__)
        self.dt, self.every, self.closed_loop = dt, every, closed_loop
        self.runs = loop.run_states(kst, ist)
        self.rows = slice(None) if len(acting) == len(kst) else acting      # every run: views, not gathers

    @classmethod
    def start(cls, spec, acting, period_s, kst, ist, failures, dt, every, closed_loop,
              chain=None) -> Optional[ControllerStage]:
        """The stage of the controller of ``spec`` made and reset for the runs ``acting``; None, with
        those runs ended (:func:`ivdc_bench.sim.outcomes.start_controller`), when it cannot start."""
        controller = oc.start_controller(spec, acting, period_s, loop.run_states(kst, ist), failures)
        return None if controller is None else cls(controller, spec, acting, kst, ist, failures, dt, every,
                                                   closed_loop, chain)

    def period(self, k: int, handwheel_rad) -> None:
        """The ECU period starting at step ``k`` (``handwheel_rad``: the step's, every run's)."""
        kst, rows = self.kst, self.rows
        if not self.ist[rows, loop.I_ALIVE].any():
            return
        hw = kst[rows, loop.K_DRIVER_HW] if self.closed_loop else handwheel_rad[rows]
        t = k * self.dt
        if self.chain is None:      # the ideal chain: the truth (the accelerometer one period old)
            m = Measurements(t, hw.copy(), kst[rows, veh.R].copy(), kst[rows, loop.K_AY_HELD].copy(),
                             kst[rows, veh.VX].copy(), kst[rows, veh.W_FL:veh.W_RR + 1].copy(),
                             kst[rows, loop.K_CORR].copy())
        else:                       # what the chain's sensors and estimator give (ivdc_bench.sim.chain)
            ch.sample_runs(np.asarray(self.acting, np.int64), k, self.every, np.ascontiguousarray(hw, float), kst,
                           self.ist, loop.I_ALIVE, loop.K_CHAIN, self.dt, self.chain, self._x)
            c = loop.K_CHAIN
            m = Measurements(t, kst[rows, c + ch.C_M_HW].copy(), kst[rows, c + ch.C_M_R].copy(),
                             kst[rows, c + ch.C_M_AY].copy(), kst[rows, c + ch.C_M_VX].copy(),
                             kst[rows, c + ch.C_M_WS:c + ch.C_M_WS + 4].copy(), kst[rows, loop.K_CORR].copy())
        oc.controller_period(self.controller, self.who, self.acting, m, t, max(1, (k + self.every - 1) // self.every),
                             self.runs, self.failures, kst[:, loop.K_OUT:loop.K_PREV])

    def close(self) -> None:
        if callable(getattr(self.controller, "close", None)):
            self.controller.close()


def drive(state, n_steps: int, every: int, ctrl_every: int, handwheel: Callable, chunk: int,
          progress: Optional[Callable[[float], None]] = None, controller: Optional[ControllerStage] = None,
          plant: Optional[FmuPlantStage] = None, chain=None) -> None:
    """Steps ``0 .. n_steps`` of every run: ``state`` are :func:`ivdc_bench.sim.loop.advance`'s
    arguments from ``path`` on, ``handwheel(k0, k1)`` the handwheel table of steps ``k0 .. k1-1``,
    tabulated ``chunk`` steps at a time (``progress(fraction)`` after each chunk). Between two calls
    of the compiled loop run the external stages: the ``controller`` at the start of each ECU
    period, the ``plant``'s exchange after each step; ``chain`` a realistic hardware chain's record
    (:mod:`ivdc_bench.sim.chain`), or None."""
    ist = state[9]
    inputs = None if plant is None else plant.inputs
    total = n_steps + 1
    k0 = 0
    while k0 < total:
        k1 = min(total, k0 + chunk)
        table = handwheel(k0, k1)
        k = k0
        if plant is not None and controller is None and plant.compiled is not None:
            plant.run(k0, k1, n_steps, every, ctrl_every, table, state, chain)   # the exchange compiled too
            k = k1
        while k < k1:
            k_next = k1
            if controller is not None:
                if k % ctrl_every == 0:
                    controller.period(k, table[k - k0])
                k_next = min(k1, (k // ctrl_every + 1) * ctrl_every)
            if plant is not None:
                k_next = k + 1
            loop.advance(k, k_next, n_steps, every, ctrl_every, table[k - k0:k_next - k0], *state, inputs, chain)
            if plant is not None and k < n_steps:
                plant.exchange(k)
            k = k_next
        k0 = k1
        if progress is not None:
            progress(min(k0, n_steps) / n_steps if n_steps else 1.0)
        if not ist[:, loop.I_ALIVE].any():
            break


def _records(vehicle, controller, batch, settings, n: int, dt: float) -> tuple:
    """The loop's inputs that do not change: ``(path, runs, plant, tires, ctrl, rho_chi, rho_values,
    limits)`` (:func:`ivdc_bench.sim.loop.advance`)."""
    plant = veh.record(vehicle, n, dt)
    tires = tire.record(vehicle.tire, n)
    ctrl = controller_params.record(controller, n)
    follow = batch.path_following
    if follow is None:   # open loop: the driver's fields are never read
        path, lateral = np.zeros((2, 2)), {"closed_loop": 0.0, "release_x_m": np.inf, "path_ds_m": 1.0,
                                           **{k: 0.0 for k in _DRIVER_FIELDS}}
    else:
        path = np.ascontiguousarray(follow.path, dtype=float)
        lateral = {"closed_loop": 1.0, "release_x_m": np.asarray(follow.release_x_m, float),
                   "path_ds_m": float(follow.ds_m),
                   **path_fields(follow.driver, dt, vehicle.lf_m + vehicle.lr_m, vehicle.steering_ratio)}
    split = np.full((n, 4), np.nan) if getattr(batch, "mu_wheels", None) is None else np.asarray(batch.mu_wheels, float)
    runs = record_array({"mu": batch.mu, **{f"mu_{w}": split[:, k] for k, w in enumerate(("lf", "rf", "lr", "rr"))},
                         "target_speed_mps": batch.target_speed_mps,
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
    return path, runs, plant, tires, ctrl, rho_chi, rho_values, limits


def _initial_state(vehicle, batch, path, n: int, n_out: int, skip, hardware=None) -> tuple:
    """``(kst, ist)``: every run at rest in its lane at its initial speed, alive unless ``skip``
    (``hardware``: a realistic hardware chain, whose state it starts)."""
    kst = np.zeros((n, loop.N_KSTATE + (0 if hardware is None else ch.N_CHAIN_STATE)))
    kst[:, :veh.N_STATES] = veh.initial_state(n, batch.initial_speed_mps, vehicle)
    if hardware is not None:
        ch.initial_state(kst, loop.K_CHAIN, kst[:, :veh.N_STATES], hardware.wheel_speed_teeth)
    kst[:, loop.K_EVENT_T] = np.nan
    kst[:, loop.K_EVENT_WHAT] = -1.0
    follow = batch.path_following
    if follow is not None:
        kst[:, veh.X], kst[:, veh.Y] = follow.initial_x_m, follow.initial_y_m
        kst[:, loop.K_PATH_I] = driver.path_nearest(path, 0, follow.initial_x_m, follow.initial_y_m)
    ist = np.zeros((n, loop.N_ISTATE), np.int64)
    ist[:, loop.I_ALIVE] = 1
    ist[:, loop.I_N_VALID] = n_out
    ist[skip, loop.I_ALIVE] = 0
    return kst, ist


def simulate_here(vehicle: veh.VehicleParams, controller: controller_params.ControllerParams, batch, settings,
                  progress: Optional[Callable[[float], None]] = None, record: Optional[np.ndarray] = None,
                  skip: Optional[np.ndarray] = None, chunk_steps: Optional[int] = None,
                  only: Optional[np.ndarray] = None) -> Response:
    """:func:`ivdc_bench.sim.simulate.simulate` in this process (``chunk_steps``: steps between two
    ``progress`` calls; None: the whole run at once).

    ``only`` (indices): simulate those runs of the batch alone, into their rows of ``record``
    (the others' rows are not touched, their outcome is the caller's): threads simulating parts
    of one batch write into one record (:mod:`ivdc_bench.sim.executor`), with no copy to merge."""
    n = len(batch.labels)
    dt, n_steps, every, ctrl_every, n_out = step_counts(batch.t_end_s, settings)
    records = _records(vehicle, controller, batch, settings, n, dt)
    skip = np.zeros(n, bool) if skip is None else np.asarray(skip, bool).copy()
    if only is not None:
        only = np.asarray(only)
        skip[np.setdiff1d(np.arange(n), only)] = True
    hardware = getattr(settings, "hardware", None)
    chain = None if hardware is None else ch.record(hardware, batch.labels, n, dt, dt * ctrl_every,
                                                    controller.model_wheel_radius_m,
                                                    0.5 * np.asarray(controller.model_track_m, float),
                                                    bool(np.all(np.asarray(vehicle.front_torque_fraction) > 0.5)))
    kst, ist = _initial_state(vehicle, batch, records[0], n, n_out, skip, hardware)
    if record is None:
        rec = np.full((N_RECORDED, n, n_out), np.nan)
    else:
        rec = record
        if only is None:
            rec[...] = np.nan
        else:
            rec[:, only, :] = np.nan
    failures = [None] * n
    state = (*records, kst, ist, rec, loop.scratch())
    follow = batch.path_following
    plant = None if settings.plant is None else FmuPlantStage(settings.plant, batch, vehicle, state, failures, dt,
                                                               every)
    ecu = None
    try:
        if settings.external_controller is not None:
            acting = np.flatnonzero(acting_runs(batch) & ~skip)
            kst[np.setdiff1d(np.arange(n), acting), loop.K_OUT + ivdc.O_R_DES] = np.nan   # no controller: no target
            if acting.size:
                ecu = ControllerStage.start(settings.external_controller, acting, dt * ctrl_every, kst, ist, failures,
                                            dt, every, follow is not None, chain)
        if plant is not None:
            plant.start()
        kst[:, loop.K_HEADING0] = kst[:, veh.PSI]
        compile_ahead.before_first_loop(state)   # a cold kernel cache: the loop compiles on two cores
        steps = chunk_steps or n_steps + 1
        if follow is not None:
            table = lambda k0, k1: np.zeros((k1 - k0, n))     # noqa: E731
        elif only is not None and callable(getattr(batch.handwheel, "take", None)):
            table = _columns_table(batch.handwheel.take(only), only, dt, n, steps)
        else:
            table = lambda k0, k1: handwheel_table(batch.handwheel, k0, k1, dt, n)     # noqa: E731
        drive(state, n_steps, every, ctrl_every, table, steps, progress, ecu, plant, chain)
    finally:
        if plant is not None:
            plant.close()
        if ecu is not None:
            ecu.close()
    if chain is None:
        _ideal_readings(rec)
    rec[INDEX["mu_est"]] = np.asarray(controller.mu_estimate, float)[:, None]
    return _response(kst, ist, rec, failures, batch, every, dt, n_out)


def _columns_table(handwheel, only, dt: float, n: int, steps: int):
    """``table(k0, k1)``: the handwheel table of the runs ``only`` (``handwheel`` their profile),
    in their columns of a ``(k1 - k0, n)`` table whose other columns are never read."""
    buf = np.zeros((steps, n))

    def table(k0, k1):
        buf[:k1 - k0, only] = handwheel_table(handwheel, k0, k1, dt, len(only))
        return buf[:k1 - k0]

    return table


def _ideal_readings(rec) -> None:
    """The ECU's inputs of the ideal chain, recorded beside the truth: the truth itself (its
    accelerometer one ECU period old, as the loop gives it, is recorded at its sample)."""
    for meas, true in (("handwheel_meas_rad", "handwheel_rad"), ("yaw_rate_meas_rad_s", "yaw_rate_rad_s"),
                       ("ay_meas_mps2", "ay_sensor_mps2"), ("ax_meas_mps2", "ax_mps2"), ("vx_est_mps", "vx_mps")):
        rec[INDEX[meas]] = rec[INDEX[true]]
    for w in ("lf", "rf", "lr", "rr"):
        rec[INDEX[f"abs_mode_{w}"]] = np.where(np.isnan(rec[INDEX["vx_mps"]]), np.nan, 0.0)


def _response(kst, ist, rec, failures, batch, every: int, dt: float, n_out: int) -> Response:
    """The Response of the runs' final state and record (a diverged run's evidence named)."""
    for i in np.flatnonzero(ist[:, loop.I_OUTCOME] == oc.CODE_DIVERGED):
        failures[i] = oc.Failure("built-in plant", oc.divergence_evidence(int(kst[i, loop.K_EVENT_WHAT]),
                                                                          float(kst[i, loop.K_EVENT_VALUE])))
    signals = {"time_s": np.arange(n_out) * every * dt}
    for s, name in enumerate(NAMES[1:]):
        signals[name] = rec[s]
    outcome = tuple(OUTCOMES[code] for code in ist[:, loop.I_OUTCOME])
    return Response(signals, ist[:, loop.I_N_VALID].copy(), outcome, kst[:, loop.K_EVENT_T].copy(),
                    tuple(batch.labels), tuple(failures))
