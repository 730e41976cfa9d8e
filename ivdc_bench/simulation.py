"""The closed loop: plant + IVDC + maneuver, integrated at a fixed step over a batch of runs.

One call simulates ``n`` runs side by side; every array has the run as its leading axis, so a
whole amplitude sweep (both vehicles, both directions) is one simulation and a single run is
a batch of one. Each step, in this order:

1. the maneuver gives the handwheel angle of every run;
2. the ECU (every ``controller_period_s``, zero-order hold between) reads the sensors and
   computes its commands (:func:`ivdc_bench.controller.ivdc.controller_step`);
3. the actuators: AFS correction through angle and rate limits (the configured authority),
   brake torques through a first-order lag (exact discretisation); runs that do not actuate
   ("observe only", or the AFS/DYC switched off in a case) get zero;
4. the longitudinal driver: coast, or hold a target speed with drive torque limited by the
   engine's power and the wheel-torque limit;
5. the plant's right-hand side, and a linearly implicit Euler step: explicit for the body,
   implicit (diagonal) for the stiff wheel spins, so the step is stable at any speed;
6. outcome bookkeeping: a run whose state turns non-finite is ``diverged``; one whose body
   side slip exceeds the spin bound, or (when asked, for SwD) whose heading changes by more
   than the heading bound, is ``spin-out``; past the abort bound a run stops integrating (its
   record ends there). Nothing raises: an outcome is a result.
"""

from __future__ import annotations

import warnings
from typing import Callable, NamedTuple, Optional

import numpy as np
import pandas as pd

from . import vehicle as veh
from .controller.ivdc import ControllerParams, ControllerState, Measurements, controller_step


class Batch(NamedTuple):
    """The runs of one simulation; per-run fields are ``(n,)`` arrays, SI.

    handwheel : callable ``t [s] -> (n,) handwheel angle [rad]``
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
    engine: str = "auto"   # "auto" (numba if installed, else numpy) | "numba" | "numpy" (the reference)


#: Recorded signals, SI, in column order (time first).
SIGNALS = (
    "time_s", "handwheel_rad", "road_wheel_rad", "afs_correction_rad", "afs_command_rad",
    "yaw_rate_rad_s", "yaw_rate_des_rad_s", "ay_mps2", "ax_mps2", "vx_mps", "vy_mps",
    "side_slip_rad", "side_slip_rate_rad_s", "side_slip_des_rad", "side_slip_est_rad",
    "side_slip_rate_est_rad_s", "chi", "rho", "s_yaw", "s_side_slip_afs", "s_side_slip_dyc",
    "m_afs_nm", "m_dyc_nm", "delta_yaw_rad", "delta_side_slip_rad", "dyc_active",
    "brake_lf_nm", "brake_rf_nm", "brake_lr_nm", "brake_rr_nm",
    "drive_torque_nm", "x_m", "y_m", "heading_rad", "roll_rad",
    "fz_lf_n", "fz_rf_n", "fz_lr_n", "fz_rr_n",
    "slip_angle_lf_rad", "slip_angle_rf_rad", "slip_angle_lr_rad", "slip_angle_rr_rad",
    "fy_lf_n", "fy_rf_n", "fy_lr_n", "fy_rr_n",
)

OUTCOME_OK, OUTCOME_SPIN, OUTCOME_DIVERGED = "ok", "spin-out", "diverged"


class Response(NamedTuple):
    """Result of :func:`simulate`: named signals of ``n`` runs side by side.

    signals : dict name -> (n, n_samples) array (``time_s`` is (n_samples,))
    n_valid : (n,) number of valid samples of each run (a run that aborted ends early)
    outcome : tuple of ``"ok" | "spin-out" | "diverged"``
    event_time_s : (n,) time of the first spin/divergence event (nan if none)
    labels : the batch's labels
    """

    signals: dict
    n_valid: np.ndarray
    outcome: tuple
    event_time_s: np.ndarray
    labels: tuple

    @property
    def n_runs(self):
        return len(self.labels)

    def run(self, i) -> dict:
        """The valid part of run ``i`` as a dict of 1-D arrays."""
        k = int(self.n_valid[i])
        return {name: (v[:k] if v.ndim == 1 else v[i, :k]) for name, v in self.signals.items()}

    def to_pandas(self, i) -> pd.DataFrame:
        """Run ``i`` as a DataFrame, time first, SI column names."""
        return pd.DataFrame(self.run(i), columns=list(SIGNALS))


def _drive_torque(x, target_speed, p: veh.VehicleParams):
    """Drive torque of each wheel [N*m], (n, 4): speed hold (P on speed) or coast (nan target)."""
    radius = p.wheel_radius_m
    omega_mean = np.maximum(x[:, veh.WHEELS].mean(axis=1), 1.0)
    demand = p.speed_gain_n_per_mps * (target_speed - x[:, veh.VX]) * radius
    limit = np.minimum(p.max_wheel_torque_nm, p.max_power_w / omega_mean)
    total = np.where(np.isnan(target_speed), 0.0, np.clip(demand, 0.0, limit))
    ff = p.front_torque_fraction
    return np.stack([0.5 * ff * total, 0.5 * ff * total,
                     0.5 * (1 - ff) * total, 0.5 * (1 - ff) * total], axis=-1), total


ENGINES = ("auto", "numba", "numpy")


_NUMBA_PROBLEM: list = []   # [] = not checked yet; [None] = available; [message] = not usable


def numba_available() -> bool:
    """True if the compiled loop :mod:`ivdc_bench.fast_loop` (needs numba) can be imported."""
    if not _NUMBA_PROBLEM:
        import importlib.util

        if importlib.util.find_spec("numba") is None:
            _NUMBA_PROBLEM.append("numba is not installed (pip install numba)")
        else:
            try:
                from . import fast_loop  # noqa: F401
            except ImportError as exc:   # installed but unusable: say so, run the reference
                _NUMBA_PROBLEM.append(f"ivdc_bench.fast_loop cannot be imported: {exc}")
                warnings.warn(f"{_NUMBA_PROBLEM[0]}; simulating with the numpy reference", RuntimeWarning)
            else:
                _NUMBA_PROBLEM.append(None)
    return _NUMBA_PROBLEM[0] is None


def resolve_engine(engine: str) -> str:
    """The engine that runs for ``Settings.engine``: ``"numba"`` or ``"numpy"``."""
    if engine not in ENGINES:
        raise ValueError(f"unknown simulation engine {engine!r} (expected one of {', '.join(ENGINES)})")
    if engine == "auto":
        return "numba" if numba_available() else "numpy"
    if engine == "numba" and not numba_available():
        raise ImportError(f"simulation engine 'numba' requested but {_NUMBA_PROBLEM[0]}")
    return engine


def simulate(vehicle: veh.VehicleParams, controller: ControllerParams, batch: Batch,
             settings: Settings = Settings(), progress: Optional[Callable[[float], None]] = None) -> Response:
    """Simulate a batch of closed-loop runs; see the module docstring for the step.

    ``settings.engine`` picks the implementation: ``"numpy"`` is the reference below,
    ``"numba"`` its compiled twin :func:`ivdc_bench.fast_loop.simulate_numba` (same step, same
    Response to floating-point tolerance), ``"auto"`` numba when it is installed.
    """
    if resolve_engine(settings.engine) == "numba":
        from . import fast_loop

        return fast_loop.simulate_numba(vehicle, controller, batch, settings, progress)
    dt = settings.dt_s
    n = len(batch.labels)
    n_steps = int(round(batch.t_end_s / dt))
    every = max(1, int(round(1.0 / (settings.output_rate_hz * dt))))
    ctrl_every = 1 if settings.controller_period_s is None else max(1, int(round(settings.controller_period_s / dt)))
    n_out = n_steps // every + 1

    geom = veh.geometry(vehicle)
    x = veh.initial_state(n, batch.initial_speed_mps, vehicle)
    heading0 = x[:, veh.PSI].copy()
    cstate = ControllerState.zeros(n)
    correction = np.zeros(n)
    brake = np.zeros((n, 4))
    ax = np.zeros(n)
    ay = np.zeros(n)
    alive = np.ones(n, bool)
    outcome = np.array([OUTCOME_OK] * n, dtype=object)
    event_t = np.full(n, np.nan)
    n_valid = np.full(n, n_out)
    brake_alpha = 1.0 - np.exp(-dt / vehicle.brake_time_constant_s)
    rate_step = settings.afs_max_rate_rad_s * dt
    act_afs = batch.actuate_afs.astype(float)
    act_dyc = batch.actuate_dyc.astype(float)[:, None]

    rec = {name: np.full((n, n_out), np.nan) for name in SIGNALS if name != "time_s"}
    rec_time = np.arange(n_out) * every * dt
    out = None
    report_every = max(1, n_steps // 50)

    for k in range(n_steps + 1):
        t = k * dt
        hw = np.broadcast_to(batch.handwheel(t), (n,))
        if out is None or k % ctrl_every == 0:
            meas = Measurements(hw, x[:, veh.R], ay, x[:, veh.VX])
            cstate, out = controller_step(cstate, meas, controller, dt * ctrl_every)
        # Actuators: AFS authority (rate, then angle), brake lag.
        correction = np.clip(correction + np.clip(out.afs_correction_rad * act_afs - correction,
                                                  -rate_step, rate_step),
                             -settings.afs_max_angle_rad, settings.afs_max_angle_rad)
        brake = brake + (out.brake_torque_nm * act_dyc - brake) * brake_alpha
        cstate = cstate._replace(correction_prev_rad=correction)
        drive, drive_total = _drive_torque(x, batch.target_speed_mps, vehicle)
        delta = hw / vehicle.steering_ratio + correction
        u = veh.Inputs(delta, brake, drive, batch.mu, ax, ay)
        dx, jac, d = veh.rhs(t, x, u, vehicle, geom)

        if k % every == 0:
            j = k // every
            row = {
                "handwheel_rad": hw, "road_wheel_rad": delta, "afs_correction_rad": correction,
                "afs_command_rad": out.afs_correction_rad, "yaw_rate_rad_s": x[:, veh.R],
                "yaw_rate_des_rad_s": out.yaw_rate_des_rad_s, "ay_mps2": d.ay_mps2,
                "ax_mps2": d.ax_mps2, "vx_mps": x[:, veh.VX], "vy_mps": x[:, veh.VY],
                "side_slip_rad": d.side_slip_rad, "side_slip_rate_rad_s": d.side_slip_rate_rad_s,
                "side_slip_des_rad": out.side_slip_des_rad, "side_slip_est_rad": out.side_slip_est_rad,
                "side_slip_rate_est_rad_s": out.side_slip_rate_est_rad_s, "chi": out.chi,
                "rho": out.rho, "s_yaw": out.s_yaw, "s_side_slip_afs": out.s_side_slip_afs,
                "s_side_slip_dyc": out.s_side_slip_dyc, "m_afs_nm": out.m_afs_nm,
                "m_dyc_nm": out.m_dyc_nm, "delta_yaw_rad": out.delta_yaw_rad,
                "delta_side_slip_rad": out.delta_side_slip_rad,
                "dyc_active": out.dyc_active.astype(float),
                "brake_lf_nm": brake[:, 0], "brake_rf_nm": brake[:, 1],
                "brake_lr_nm": brake[:, 2], "brake_rr_nm": brake[:, 3],
                "drive_torque_nm": drive_total, "x_m": x[:, veh.X], "y_m": x[:, veh.Y],
                "heading_rad": x[:, veh.PSI], "roll_rad": x[:, veh.PHI],
                "fz_lf_n": d.fz_n[:, 0], "fz_rf_n": d.fz_n[:, 1], "fz_lr_n": d.fz_n[:, 2],
                "fz_rr_n": d.fz_n[:, 3],
                "slip_angle_lf_rad": d.slip_angle_rad[:, 0], "slip_angle_rf_rad": d.slip_angle_rad[:, 1],
                "slip_angle_lr_rad": d.slip_angle_rad[:, 2], "slip_angle_rr_rad": d.slip_angle_rad[:, 3],
                "fy_lf_n": d.fy_n[:, 0], "fy_rf_n": d.fy_n[:, 1], "fy_lr_n": d.fy_n[:, 2], "fy_rr_n": d.fy_n[:, 3],
            }
            for name, value in row.items():
                col = rec[name]
                col[alive, j] = value[alive]
        if k == n_steps:
            break

        # Linearly implicit Euler: explicit body, implicit diagonal for the wheel spins.
        x_new = x + dt * dx
        x_new[:, veh.WHEELS] = x[:, veh.WHEELS] + dt * dx[:, veh.WHEELS] / (1.0 - dt * jac)
        ax, ay = np.where(alive, d.ax_mps2, ax), np.where(alive, d.ay_mps2, ay)

        finite = np.isfinite(x_new).all(axis=1)
        new_div = alive & ~finite
        if new_div.any():
            outcome[new_div] = OUTCOME_DIVERGED
            event_t[new_div] = np.where(np.isnan(event_t[new_div]), t, event_t[new_div])
        beta = np.abs(d.side_slip_rad)
        spun = beta > settings.spin_side_slip_rad
        if settings.spin_heading_rad is not None:
            spun |= np.abs(x[:, veh.PSI] - heading0) > settings.spin_heading_rad
        new_spin = alive & finite & spun & (outcome == OUTCOME_OK)
        if new_spin.any():
            outcome[new_spin] = OUTCOME_SPIN
            event_t[new_spin] = t
        stop = alive & (~finite | (beta > settings.abort_side_slip_rad))
        if stop.any():
            n_valid[stop] = k // every + 1
            alive &= ~stop
        x = np.where(alive[:, None], x_new, x)
        if progress is not None and k % report_every == 0:
            progress(k / n_steps)
        if not alive.any():
            break

    signals = {"time_s": rec_time, **rec}
    return Response(signals, n_valid, tuple(outcome), event_t, tuple(batch.labels))
