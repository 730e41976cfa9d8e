"""The measured-input replay manoeuvre: a logged handwheel angle and speed drive the plant.

Any track test can be reproduced in simulation: the handwheel angle a log recorded is the
plant's input (:func:`ivdc_bench.procedures.maneuvers.replay_handwheel`), from the log's first sample to its
last, and the logged speed sets the run's entry speed. What is replayed:

* the handwheel angle as S7.11.1 processes it (12-pole phaseless Butterworth at 10 Hz, the
  sensor noise gone) on a uniform time base, less its offset: the mean over the run's zeroing
  range when it is known (``zeroing_s``, a SIS or SwD run judged), else over the static pre-steer
  window (the 1 s before the handwheel first leaves a 1 deg band, as S7.11's "static pretest
  data"); a log that never steers keeps its offset, noted;
* the speed: the plant starts at the logged speed at the log's start (a straight line fitted over
  its first :data:`SPEED_START_S`, so the channel's noise averages out; the nominal 80 km/h,
  noted, without a speed channel); the longitudinal
  driver then coasts (throttle released, as S7.9 for a SwD) or holds that speed (S7.6, a SIS).
  ``longitudinal="auto"`` holds a SIS run's speed and lets every other run coast, except a log
  whose speed stays within :data:`HELD_SPEED_BAND_KPH` of its start throughout, which is held.
  The logged speed trace itself is not followed: the bench's speed driver holds a constant target
  or coasts (:mod:`ivdc_bench.sim.loop`), and the plant's own longitudinal dynamics (drag, rolling
  resistance, tire scrub) decide the rest;
* the controller acts or not as the run was driven (``controller``).

The runs of a replay are one batch (:func:`simulate_replay`); each run ends at its log's end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DataError
from ..procedures import maneuvers
from ..regulation.processing import filter_channels, pre_steer, static_window, window_mean
from ..regulation.rules import SWD_SPEED_MPS
from ..regulation.signal_processing import is_uniform, resample_uniform, sample_rate
from ..units import DEG, KPH, mps2kph

#: The step of the table the replayed handwheel is interpolated from [s] (the plant's default dt).
REPLAY_DT_S = 1e-3
#: The start of a log whose speed, a straight line fitted over it, gives the replay's entry speed [s].
SPEED_START_S = 0.25
#: A log whose speed stays this close to its start throughout was driven at a held speed [km/h].
HELD_SPEED_BAND_KPH = 0.5
#: How the longitudinal driver drives a replayed run.
LONGITUDINAL = ("auto", "coast", "hold")


@dataclass(frozen=True)
class ReplayInput:
    """One replayed run: its label, the handwheel angle to replay (``t_s`` uniform from 0,
    ``handwheel_rad`` processed and zeroed), the entry speed [m/s], whether the speed is held,
    whether the controller acts, notes saying how the input was made, and the window the
    handwheel was zeroed on (None: not zeroed)."""

    label: str
    t_s: np.ndarray
    handwheel_rad: np.ndarray
    speed_mps: float
    hold_speed: bool
    controller: bool = True
    notes: tuple = ()
    zeroing_s: tuple | None = None

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])


def _uniform(t, x):
    if is_uniform(t):
        return t, x
    t_u, (x_u,) = resample_uniform(t, x[None, :], sample_rate(t))
    return t_u, x_u


def replay_input(run, label, *, zeroing_s=None, longitudinal="auto", controller=True, kind=None) -> ReplayInput:
    """The :class:`ReplayInput` of a logged run (a :class:`~ivdc_bench.measured.log_run.LoggedRun`).

    ``zeroing_s`` ``(start, end)`` [s]: the handwheel's zeroing range (None: the static pre-steer
    window); ``longitudinal`` one of :data:`LONGITUDINAL`; ``kind`` "sis" / "swd" / None (for
    "auto"). Raises DataError for an unknown ``longitudinal``.
    """
    if longitudinal not in LONGITUDINAL:
        raise DataError(f"longitudinal must be one of {', '.join(LONGITUDINAL)}, got {longitudinal!r}")
    notes = []
    t, hw = _uniform(np.asarray(run.t_s, float), np.asarray(run.handwheel_rad, float))
    t = t - t[0]
    hw_f = filter_channels(sample_rate(t), hw)[0]
    if zeroing_s is None:
        try:
            _, i_dep, _, _ = pre_steer(t, hw_f)
            zeroing_s = static_window(t, i_dep, notes, "replay zeroing")
        except DataError as exc:
            notes.append(f"handwheel replayed with its offset (no static pre-steer data to zero it on: {exc})")
    if zeroing_s is not None:
        offset = window_mean(t, hw_f, *zeroing_s)
        hw_f = hw_f - offset
        notes.append(f"handwheel filtered at 10 Hz (S7.11.1) and zeroed on [{zeroing_s[0]:.3f}, {zeroing_s[1]:.3f}] s "
                     f"(offset {offset / DEG:+.2f} deg)")
    if run.speed_mps is not None:
        v = np.asarray(run.speed_mps, float)
        tv = np.asarray(run.t_s, float) - run.t_s[0]
        head = tv <= SPEED_START_S
        speed = float(np.polyfit(tv[head], v[head], 1)[1]) if np.count_nonzero(head) >= 3 else float(v[0])
        held = bool(np.max(np.abs(v - speed)) <= HELD_SPEED_BAND_KPH * KPH)
    else:
        speed, held = SWD_SPEED_MPS, False
        notes.append(f"no speed channel: the replay starts at the nominal {mps2kph(speed):g} km/h")
    hold = {"hold": True, "coast": False}.get(longitudinal, kind == "sis" or (kind is None and held))
    notes.append(f"entry speed {mps2kph(speed):.2f} km/h, " + ("held" if hold else "coasting"))
    return ReplayInput(label=label, t_s=t, handwheel_rad=hw_f, speed_mps=speed, hold_speed=hold,
                       controller=bool(controller), notes=tuple(notes),
                       zeroing_s=None if zeroing_s is None else (float(zeroing_s[0]), float(zeroing_s[1])))


def replay_profile(inputs, dt_s=REPLAY_DT_S) -> maneuvers.Profile:
    """The batch's handwheel: each input's angle tabulated every ``dt_s`` from 0, padded with its
    last value to the longest (:func:`~ivdc_bench.procedures.maneuvers.replay_handwheel`)."""
    t_end = max(i.duration_s for i in inputs)
    grid = np.arange(0.0, t_end + dt_s, dt_s)
    table = np.stack([np.interp(grid, i.t_s, i.handwheel_rad) for i in inputs])
    return maneuvers.Profile(maneuvers.replay_handwheel, {"angle_rad": table}, dt_s=dt_s)


def plan_replay(ctx, inputs, spin_heading_rad=None):
    """The :class:`~ivdc_bench.sim.executor.Task` of replaying ``inputs`` on the context's plant
    and controller (:func:`~ivdc_bench.procedures.context.make_batch`), one batch."""
    from ..procedures.context import make_batch
    from ..procedures.context import task as make_task

    if not inputs:
        raise DataError("nothing to replay")
    speed = np.array([i.speed_mps for i in inputs])
    hold = np.array([i.hold_speed for i in inputs])
    on = np.array([i.controller for i in inputs])
    batch, params = make_batch(ctx, replay_profile(inputs), [i.label for i in inputs], speed_mps=speed,
                               hold_speed=True, mu=ctx.road_mu, afs=on, dyc=on,
                               t_end_s=max(i.duration_s for i in inputs))
    batch = batch._replace(target_speed_mps=np.where(hold, speed, np.nan))
    return make_task(ctx, batch, params, spin_heading_rad=spin_heading_rad)


def simulate_replay(ctx, inputs, spin_heading_rad=None, progress=None):
    """Replay ``inputs``: ``(response, runs)``, the batch's
    :class:`~ivdc_bench.sim.response.Response` and per input its signals (a dict of arrays, the
    signal table's names) cut to its log's duration."""
    response = ctx.executor.simulate_many([plan_replay(ctx, inputs, spin_heading_rad)], progress)[0]
    runs = []
    for i, inp in enumerate(inputs):
        sig = response.run(i)
        keep = sig["time_s"] <= inp.duration_s + 1e-9
        runs.append({k: np.asarray(v)[keep] for k, v in sig.items()})
    return response, runs
