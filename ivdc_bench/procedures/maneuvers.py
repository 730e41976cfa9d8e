"""Handwheel-angle profiles of the test maneuvers, as pure functions of time.

Angles in rad, times in s, rates in rad/s. Sign convention (ISO 8855, see ``ivdc_bench``):
positive handwheel angle = counter-clockwise = left turn.

Broadcasting (every profile here): all arguments that may be arrays -- the time ``t_s``, the
amplitude or angle, ``direction`` and the timing parameters -- are combined by ordinary numpy
broadcasting, and the result has the broadcast shape. So:

- a scalar ``t_s`` with an amplitude of shape ``(n_runs,)`` gives shape ``(n_runs,)``: one time
  step of a batch of runs (the way the simulation loop calls a profile, once per step, with no
  python loop over the runs);
- ``t_s`` of shape ``(n_steps,)`` with scalar amplitude gives the ``(n_steps,)`` history of one run;
- a batch history needs an explicit axis: ``t_s[:, None]`` (``(n_steps, 1)``) with an amplitude of
  shape ``(n_runs,)`` gives ``(n_steps, n_runs)``. A ``t_s`` of shape ``(n_steps,)`` with an
  amplitude of shape ``(n_runs,)`` is an error unless ``n_steps == n_runs`` (then it is read
  element by element, run i at time i).

All-scalar arguments give a numpy float.
"""

import math

import numpy as np

from ..regulation.rules import SWD_DWELL_S, SWD_FREQUENCY_HZ

#: Default start of the sine-with-dwell steer [s] (our choice; leaves more than the 1.0 s
#: zeroing range of 49 CFR 571.126 S7.11.5.2 of straight driving before the steer).
SWD_DEFAULT_T_START_S = 1.5
#: Default start of the slowly-increasing-steer ramp [s] (our choice, as for the SwD).
SIS_DEFAULT_T_START_S = 1.5
#: Sine-with-dwell steering frequency [Hz] (S7.9.1: :data:`ivdc_bench.regulation.rules.SWD_FREQUENCY_HZ`).
SWD_DEFAULT_FREQUENCY_HZ = SWD_FREQUENCY_HZ
#: Sine-with-dwell dwell at the second peak [s] (S7.9.1: :data:`ivdc_bench.regulation.rules.SWD_DWELL_S`).
SWD_DEFAULT_DWELL_S = SWD_DWELL_S

#: Open-loop double lane change of the thesis (Fig. 5.7 / 5.23), our reconstruction: start [s].
DLC_DEFAULT_T_START_S = 1.0
#: Duration of each lane change (one full sine period) [s] (our reconstruction).
DLC_DEFAULT_LANE_CHANGE_S = 2.5
#: Straight hold between the two lane changes [s] (our reconstruction: steering done at 7.22 s).
DLC_DEFAULT_HOLD_S = 1.22


_SCALAR_TYPES = (int, float, np.integer, np.floating)


def _scalars(*args):
    """True if every argument is a plain real scalar (enables the per-time-step fast path)."""
    for a in args:
        if not isinstance(a, _SCALAR_TYPES):
            return False
    return True


def _times(shape, *factors):
    """``shape * factor * ...`` for a python float ``shape`` and scalar or array factors, fast."""
    out = shape
    for x in factors:
        if not isinstance(x, (np.ndarray,) + _SCALAR_TYPES):
            x = np.asarray(x, dtype=float)
        out = out * x
    return out if isinstance(out, np.ndarray) else np.float64(out)


def _swd_shape(tau, f, dwell):
    """Unit sine-with-dwell shape at one time ``tau`` after the start (python floats)."""
    t_rev = 0.75 / f
    if tau < 0.0 or tau >= 1.0 / f + dwell:
        return 0.0
    if tau < t_rev:
        return math.sin(2.0 * math.pi * f * tau)
    if tau < t_rev + dwell:
        return -1.0
    return math.sin(2.0 * math.pi * f * (tau - dwell))


def swd_handwheel(
    t_s,
    amplitude_rad,
    direction=+1,
    frequency_hz=SWD_DEFAULT_FREQUENCY_HZ,
    dwell_s=SWD_DEFAULT_DWELL_S,
    t_start_s=SWD_DEFAULT_T_START_S,
):
    """Sine-with-dwell handwheel angle (49 CFR 571.126 S7.9.1) [rad].

    With ``tau = t - t_start``, ``f = frequency_hz`` and ``d = direction * amplitude``::

        0                               tau < 0
        d * sin(2 pi f tau)             0 <= tau < 0.75/f        (first lobe, then the second
                                                                  lobe down to its peak -d)
        -d                              0.75/f <= tau < 0.75/f + dwell   (the dwell)
        d * sin(2 pi f (tau - dwell))   0.75/f + dwell <= tau < 1/f + dwell  (back to zero)
        0                               tau >= 1/f + dwell       (completion of steer, COS)

    The profile is continuous; at 0.7 Hz and 0.5 s dwell the steer lasts 1.9286 s.

    Parameters
    ----------
    t_s : float or array_like
        Time [s].
    amplitude_rad : float or array_like
        Steering amplitude [rad], >= 0.
    direction : {+1, -1} or array_like
        +1: first steer counter-clockwise (left); -1: clockwise (right).
    frequency_hz : float or array_like
        Sine frequency [Hz] (0.7 in the regulation).
    dwell_s : float or array_like
        Dwell at the second peak [s] (0.5 in the regulation).
    t_start_s : float or array_like
        Start of the steer [s].

    Returns
    -------
    numpy.ndarray or numpy.float64
        Handwheel angle [rad], shape by the broadcasting rule of the module docstring (e.g.
        ``(n_runs,)`` for a scalar ``t_s`` and ``(n_runs,)`` amplitudes).
    """
    if _scalars(t_s, t_start_s, frequency_hz, dwell_s):
        # one time step (of possibly many runs): scalar shape times the amplitude array
        shape = _swd_shape(float(t_s) - float(t_start_s), float(frequency_hz), float(dwell_s))
        return _times(shape, direction, amplitude_rad)
    d = np.multiply(direction, amplitude_rad, dtype=float)
    tau = np.subtract(t_s, t_start_s, dtype=float)
    omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
    t_rev = 0.75 / np.asarray(frequency_hz, dtype=float)
    t_resume = t_rev + dwell_s
    t_end = t_rev / 0.75 + dwell_s
    phase = np.where(tau >= t_resume, tau - dwell_s, tau)
    out = d * np.sin(omega * phase)
    out = np.where((tau >= t_rev) & (tau < t_resume), -d, out)
    out = np.where((tau >= 0.0) & (tau < t_end), out, 0.0)
    return out[()]


def swd_cos_time(t_start_s=SWD_DEFAULT_T_START_S, frequency_hz=SWD_DEFAULT_FREQUENCY_HZ,
                 dwell_s=SWD_DEFAULT_DWELL_S):
    """Completion of steer (COS) of the commanded sine with dwell [s]: ``t_start + 1/f + dwell``.

    For 0.7 Hz and 0.5 s: ``t_start + 1.92857 s``. Broadcasts like its arguments.
    """
    return (np.asarray(t_start_s, dtype=float) + 1.0 / np.asarray(frequency_hz, dtype=float)
            + np.asarray(dwell_s, dtype=float))[()]


def swd_reversal_time(t_start_s=SWD_DEFAULT_T_START_S, frequency_hz=SWD_DEFAULT_FREQUENCY_HZ):
    """Steering reversal of the commanded sine with dwell [s]: ``t_start + 0.5/f``.

    The instant the handwheel angle changes sign between the first and the second lobe (the
    yaw-rate peak of S5.2.1 is the first one after it). Broadcasts like its arguments.
    """
    return (np.asarray(t_start_s, dtype=float) + 0.5 / np.asarray(frequency_hz, dtype=float))[()]


def swd_dwell_start_time(t_start_s=SWD_DEFAULT_T_START_S, frequency_hz=SWD_DEFAULT_FREQUENCY_HZ):
    """Start of the dwell (the second, opposite peak) [s]: ``t_start + 0.75/f``."""
    return (np.asarray(t_start_s, dtype=float) + 0.75 / np.asarray(frequency_hz, dtype=float))[()]


def sis_handwheel(t_s, rate_rad_s, direction=+1, t_start_s=SIS_DEFAULT_T_START_S, max_angle_rad=None):
    """Slowly increasing steer ramp (49 CFR 571.126 S7.6) [rad].

    ``direction * min(rate * (t - t_start), max_angle)`` for ``t >= t_start``, zero before. The
    regulation's rate is 13.5 deg/s (``ivdc_bench.regulation.rules.SIS_STEER_RATE_RAD_S``),
    continued until about 0.5 g.

    Parameters
    ----------
    t_s : float or array_like
        Time [s].
    rate_rad_s : float or array_like
        Ramp rate [rad/s], >= 0.
    direction : {+1, -1} or array_like
        +1 counter-clockwise (left), -1 clockwise (right).
    t_start_s : float or array_like
        Start of the ramp [s].
    max_angle_rad : float, array_like or None
        Magnitude at which the ramp stops and holds [rad]; None for no cap.

    Returns
    -------
    numpy.ndarray or numpy.float64
        Handwheel angle [rad], shape by the module's broadcasting rule.
    """
    if _scalars(t_s, t_start_s) and max_angle_rad is None:
        return _times(max(float(t_s) - float(t_start_s), 0.0), rate_rad_s, direction)
    mag = np.multiply(rate_rad_s, np.maximum(np.subtract(t_s, t_start_s, dtype=float), 0.0))
    if max_angle_rad is not None:
        mag = np.minimum(mag, max_angle_rad)
    return np.multiply(direction, mag, dtype=float)[()]


def dlc_handwheel(t_s, amplitude_rad, t_start_s=DLC_DEFAULT_T_START_S,
                  lane_change_s=DLC_DEFAULT_LANE_CHANGE_S, hold_s=DLC_DEFAULT_HOLD_S):
    """Open-loop double lane change of the thesis (Fig. 5.7 / 5.23) [rad] -- our reconstruction.

    The thesis gives only the captions: amplitude 200 or 600 deg, steering completed at 7.22 s,
    run ends at 10 s. Our choice of shape, with ``tau = t - t_start`` and ``L = lane_change_s``,
    ``H = hold_s``::

        0                                  tau < 0
        A * sin(2 pi tau / L)              0 <= tau < L          (first lane change: left lobe,
                                                                  then right lobe)
        0                                  L <= tau < L + H      (straight hold)
        -A * sin(2 pi (tau - L - H) / L)   L + H <= tau < 2L + H (second lane change, inverted)
        0                                  tau >= 2L + H

    With the defaults the steering is done at 1.0 + 2.5 + 1.22 + 2.5 = 7.22 s, as in the thesis.
    A negative ``amplitude_rad`` mirrors the maneuver (first lane change to the right).

    Parameters
    ----------
    t_s : float or array_like
        Time [s].
    amplitude_rad : float or array_like
        Peak handwheel angle A [rad].
    t_start_s, lane_change_s, hold_s : float or array_like
        Start [s], duration of each lane change [s], straight hold between them [s].

    Returns
    -------
    numpy.ndarray or numpy.float64
        Handwheel angle [rad], shape by the module's broadcasting rule.
    """
    if _scalars(t_s, t_start_s, lane_change_s, hold_s):
        tau, lc, hold = float(t_s) - float(t_start_s), float(lane_change_s), float(hold_s)
        if 0.0 <= tau < lc:
            shape = math.sin(2.0 * math.pi * tau / lc)
        elif lc + hold <= tau < 2.0 * lc + hold:
            shape = -math.sin(2.0 * math.pi * (tau - lc - hold) / lc)
        else:
            shape = 0.0
        return _times(shape, amplitude_rad)
    tau = np.subtract(t_s, t_start_s, dtype=float)
    a = np.asarray(amplitude_rad, dtype=float)
    second = tau >= np.add(lane_change_s, hold_s)
    phase = np.where(second, tau - lane_change_s - hold_s, tau)
    sign = np.where(second, -1.0, 1.0)
    active = (tau >= 0.0) & (phase < lane_change_s) & ((tau < lane_change_s) | second)
    # Same operation order as the scalar path (2 pi tau / L), so both agree to the last bit.
    return np.where(active, sign * a * np.sin(2.0 * np.pi * phase / np.asarray(lane_change_s, dtype=float)), 0.0)[()]


def dlc_end_of_steer(t_start_s=DLC_DEFAULT_T_START_S, lane_change_s=DLC_DEFAULT_LANE_CHANGE_S,
                     hold_s=DLC_DEFAULT_HOLD_S):
    """End of steering of ``dlc_handwheel`` [s]: ``t_start + 2 * lane_change + hold`` (7.22 s)."""
    return (np.asarray(t_start_s, dtype=float) + 2.0 * np.asarray(lane_change_s, dtype=float)
            + np.asarray(hold_s, dtype=float))[()]


def constant_handwheel(t_s, angle_rad, t_start_s=0.5, ramp_s=0.5):
    """Smooth ramp to a constant handwheel angle (steady-state and steering-ratio studies) [rad].

    Zero before ``t_start``; a raised-cosine ramp ``angle * (1 - cos(pi tau / ramp)) / 2`` over
    ``0 <= tau = t - t_start < ramp`` (zero slope at both ends); ``angle`` afterwards.
    ``ramp_s <= 0`` gives a step at ``t_start``.

    Parameters
    ----------
    t_s : float or array_like
        Time [s].
    angle_rad : float or array_like
        Final handwheel angle [rad].
    t_start_s, ramp_s : float or array_like
        Start of the ramp [s] and its duration [s].

    Returns
    -------
    numpy.ndarray or numpy.float64
        Handwheel angle [rad], shape by the module's broadcasting rule.
    """
    tau = np.subtract(t_s, t_start_s, dtype=float)
    ramp = np.asarray(ramp_s, dtype=float)
    safe = np.where(ramp > 0.0, ramp, 1.0)
    frac = np.where(tau >= ramp, 1.0, 0.5 * (1.0 - np.cos(np.pi * np.clip(tau, 0.0, None) / safe)))
    frac = np.where(tau >= 0.0, frac, 0.0)
    return np.multiply(angle_rad, frac, dtype=float)[()]


class Profile:
    """A handwheel profile bound to its arguments: picklable and sliceable by run.

    ``Profile(swd_handwheel, per_run={"amplitude_rad": amp, "direction": d}, frequency_hz=0.7)``
    is called like the simulation calls any handwheel callable, ``profile(t)``; ``per_run``
    arguments are ``(n_runs,)`` arrays and :meth:`take` keeps a subset of the runs, so a batch
    can be split over processes or a cluster (a lambda could not be pickled).
    """

    def __init__(self, fn, per_run=None, **fixed):
        self.fn = fn
        self.per_run = {k: np.asarray(v, dtype=float) for k, v in (per_run or {}).items()}
        self.fixed = fixed

    def __call__(self, t_s):
        return self.fn(t_s, **self.per_run, **self.fixed)

    def take(self, index):
        """The profile of the runs ``index`` (an index array into the per-run arguments)."""
        return Profile(self.fn, {k: v[index] for k, v in self.per_run.items()}, **self.fixed)

    def __repr__(self):
        return f"Profile({self.fn.__name__}, runs={ {k: v.shape for k, v in self.per_run.items()} }, {self.fixed})"


def replay_handwheel(t_s, angle_rad, dt_s, t_start_s=0.0):
    """A recorded handwheel angle replayed (the measured-input replay manoeuvre) [rad].

    ``angle_rad`` is the record sampled every ``dt_s`` from ``t_start_s`` (one run: shape (m,);
    a batch: (n_runs, m), each run's record padded to the common length with its last value);
    between samples the angle is interpolated linearly, before the record it is the first
    sample, after it the last.

    Broadcasting follows the module docstring with the run axis of ``angle_rad`` first: a scalar
    ``t_s`` gives ``(n_runs,)``, a column ``t_s[:, None]`` gives ``(n_steps, n_runs)``, and for one
    run any ``t_s`` gives its own shape.
    """
    a = np.asarray(angle_rad, dtype=float)
    m = a.shape[-1]
    t = np.asarray(t_s, dtype=float)
    column = a.ndim > 1 and t.ndim >= 1 and t.shape[-1] == 1
    x = np.clip(((t[..., 0] if column else t) - t_start_s) / dt_s, 0.0, m - 1.0)
    i0 = np.minimum(np.floor(x).astype(np.intp), max(m - 2, 0))
    i1 = np.minimum(i0 + 1, m - 1)
    f = x - i0
    if a.ndim == 1:
        return (a[i0] * (1.0 - f) + a[i1] * f)[()]
    if t.ndim == 0:
        return a[:, i0] * (1.0 - f) + a[:, i1] * f
    if column:                                    # (n_steps, n_runs): every run at every step
        return (a[:, i0] * (1.0 - f) + a[:, i1] * f).T
    rows = np.arange(a.shape[0])                  # (n,) times with n runs: run i at time i
    return a[rows, i0] * (1.0 - f) + a[rows, i1] * f
