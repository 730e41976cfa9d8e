"""Signal processing for test data: filters, running averages, resampling, crossings, integration.

Pure functions on numpy arrays, used by the procedures to judge simulated and measured time
series alike (49 CFR 571.126 S7.11). Time in s, frequencies in Hz; the signals keep whatever SI
unit they came in. Multi-channel arrays are processed along the last axis (time last).
"""

import functools

import numpy as np

from ivdc_bench.errors import DataError

# scipy is imported where it is used (the filters, the integrals): a command that judges nothing
# never pays for it.

#: Relative spread of the sample intervals below which a time base counts as uniform [-].
UNIFORM_DT_RTOL = 1e-6


def _as_time(t):
    """Validate a 1-D, finite, strictly increasing time base [s]; return it as a float array."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1:
        raise DataError(f"time base must be 1-D, got shape {t.shape}")
    if t.size < 2:
        raise DataError(f"time base needs at least 2 samples, got {t.size}")
    if not np.all(np.isfinite(t)):
        raise DataError("time base contains non-finite values")
    if np.any(np.diff(t) <= 0.0):
        raise DataError("time base is not strictly increasing")
    return t


def is_uniform(t, rtol=UNIFORM_DT_RTOL):
    """True if the sample intervals of ``t`` [s] are all equal within ``rtol`` of their median."""
    t = _as_time(t)
    dt = np.diff(t)
    med = np.median(dt)
    return bool(np.max(np.abs(dt - med)) <= rtol * med)


def sample_rate(t):
    """Sample rate [Hz] of a time base: 1 / median sample interval."""
    t = _as_time(t)
    return float(1.0 / np.median(np.diff(t)))


@functools.lru_cache(maxsize=64)
def _butter_sos(order, cutoff_hz, fs_hz):
    """Second-order sections of a Butterworth low-pass (designed once per order/cutoff/rate)."""
    from scipy import signal

    sos = signal.butter(order, cutoff_hz, btype="low", fs=fs_hz, output="sos")
    return sos


def butterworth_zero_phase(x, fs_hz, cutoff_hz, poles=12):
    """Phaseless Butterworth low-pass filter (49 CFR 571.126 S7.11.1-S7.11.3).

    The regulation's "12-pole phaseless Butterworth filter" is a Butterworth low-pass of order
    ``poles / 2`` (6 for 12 poles) run forward and then backward over the record
    (``scipy.signal.sosfiltfilt``): the two passes cancel each other's phase, and the magnitude
    response is the square of the single pass, so the combined filter has ``poles`` poles and zero
    phase. Its gain at the cutoff is 0.5 (-6 dB). Edges are handled by sosfiltfilt's odd
    extension, which leaves a constant offset untouched.

    Parameters
    ----------
    x : array_like
        Signal, any unit; filtered along the last axis (time last).
    fs_hz : float
        Sample rate [Hz]; the samples must be uniformly spaced (see ``resample_uniform``).
    cutoff_hz : float
        Cutoff frequency of the single pass [Hz]; 0 < cutoff < fs/2.
    poles : int
        Total number of poles of the phaseless filter, a positive even integer.

    Returns
    -------
    numpy.ndarray
        Filtered signal, same shape as ``x``.

    Raises
    ------
    DataError
        If the cutoff is not below the Nyquist frequency, or the record is too short for the
        padding of the forward-backward pass.
    """
    x = np.asarray(x, dtype=float)
    fs_hz = float(fs_hz)
    cutoff_hz = float(cutoff_hz)
    if int(poles) != poles or poles < 2 or int(poles) % 2:
        raise DataError(f"poles must be a positive even integer (forward-backward pass), got {poles}")
    nyquist = 0.5 * fs_hz
    if not (0.0 < cutoff_hz < nyquist):
        raise DataError(
            f"filter cutoff {cutoff_hz:g} Hz must lie between 0 and the Nyquist frequency "
            f"{nyquist:g} Hz of a {fs_hz:g} Hz record"
        )
    sos = _butter_sos(int(poles) // 2, cutoff_hz, fs_hz).copy()
    padlen = 3 * (2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum())))
    n = x.shape[-1] if x.ndim else 0
    if n <= padlen:
        raise DataError(
            f"record too short for the phaseless filter: {n} samples, the forward-backward pass "
            f"pads {padlen} samples and needs more than that"
        )
    from scipy import signal

    return signal.sosfiltfilt(sos, x, axis=-1)


def running_average(x, fs_hz, window_s, centered=True):
    """Moving (running) average over a time window along the last axis (S7.11.4: 0.1 s).

    ``centered=True`` (the default, used for the FMVSS 126 handwheel rate): each output sample is
    the mean of the ``2*m + 1`` samples centred on it, with ``m = round(window_s * fs_hz / 2)``,
    so the window spans ``window_s`` to within one sample and adds no delay (phaseless, like the
    regulation's filters). ``centered=False``: the trailing mean of the last
    ``n = round(window_s * fs_hz)`` samples (a causal filter delaying by ``window_s / 2``). Near
    the ends of the record the window shrinks to the samples available.

    Parameters
    ----------
    x : array_like
        Signal, any unit, time along the last axis, uniformly sampled.
    fs_hz : float
        Sample rate [Hz].
    window_s : float
        Window length [s], > 0.
    centered : bool
        Centred (default) or trailing window.

    Returns
    -------
    numpy.ndarray
        Averaged signal, same shape and unit as ``x``.
    """
    x = np.asarray(x, dtype=float)
    if window_s <= 0.0:
        raise DataError(f"running-average window must be > 0 s, got {window_s}")
    n = x.shape[-1]
    c = np.concatenate([np.zeros(x.shape[:-1] + (1,)), np.cumsum(x, axis=-1)], axis=-1)
    idx = np.arange(n)
    if centered:
        m = max(int(round(window_s * fs_hz / 2.0)), 0)
        lo = np.clip(idx - m, 0, n)
        hi = np.clip(idx + m + 1, 0, n)
    else:
        w = max(int(round(window_s * fs_hz)), 1)
        lo = np.clip(idx - w + 1, 0, n)
        hi = idx + 1
    return (c[..., hi] - c[..., lo]) / (hi - lo)


def resample_uniform(t, x, fs_hz):
    """Linearly interpolate samples on an irregular time base onto a uniform one.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing sample times [s].
    x : array_like, shape (..., n)
        Signal(s), time along the last axis.
    fs_hz : float
        Sample rate of the new time base [Hz].

    Returns
    -------
    t_u : numpy.ndarray, shape (m,)
        ``t[0] + k / fs_hz`` for every k with ``t_u <= t[-1]``.
    x_u : numpy.ndarray, shape (..., m)
        ``x`` interpolated linearly at ``t_u``.
    """
    t = _as_time(t)
    x = np.asarray(x, dtype=float)
    if x.shape[-1] != t.size:
        raise DataError(f"signal has {x.shape[-1]} samples along its last axis, time base {t.size}")
    if fs_hz <= 0.0:
        raise DataError(f"sample rate must be > 0 Hz, got {fs_hz}")
    m = int(np.floor((t[-1] - t[0]) * fs_hz * (1.0 + 1e-12))) + 1
    t_u = t[0] + np.arange(m) / float(fs_hz)
    flat = x.reshape(-1, t.size)
    x_u = np.empty((flat.shape[0], m))
    for i, row in enumerate(flat):
        x_u[i] = np.interp(t_u, t, row)
    return t_u, x_u.reshape(x.shape[:-1] + (m,))


def interp_at(t, x, t_eval):
    """Linear interpolation of ``x(t)`` at ``t_eval`` [s]; nan outside ``[t[0], t[-1]]``.

    ``x`` may carry leading channel axes (time last); the result has shape
    ``x.shape[:-1] + np.shape(t_eval)`` (a float for a 1-D ``x`` and a scalar ``t_eval``).
    """
    t = _as_time(t)
    x = np.asarray(x, dtype=float)
    if x.shape[-1] != t.size:
        raise DataError(f"signal has {x.shape[-1]} samples along its last axis, time base {t.size}")
    te = np.asarray(t_eval, dtype=float)
    if x.ndim == 1:
        out = np.interp(te, t, x, left=np.nan, right=np.nan)
        return float(out) if out.ndim == 0 else out
    flat = x.reshape(-1, t.size)
    out = np.stack([np.interp(te, t, row, left=np.nan, right=np.nan) for row in flat])
    return out.reshape(x.shape[:-1] + te.shape)


def first_crossing(t, x, level, start_index=0, direction=+1):
    """Time [s] at which ``x`` first reaches ``level`` from index ``start_index`` on.

    ``direction=+1``: the first sample ``i >= start_index`` with ``x[i] >= level`` (an upward
    crossing); ``direction=-1``: the first with ``x[i] <= level`` (downward). The time is
    interpolated linearly between that sample and the one before it. If ``x[start_index]`` is
    already at or beyond the level, ``t[start_index]`` is returned. Returns nan when the level is
    never reached.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing time base [s].
    x : array_like, shape (n,)
        Signal.
    level : float
        Level, same unit as ``x``.
    start_index : int
        First index searched.
    direction : {+1, -1}
        Upward (+1) or downward (-1) crossing.
    """
    t = _as_time(t)
    x = np.asarray(x, dtype=float)
    if x.shape != t.shape:
        raise DataError(f"signal shape {x.shape} does not match time base {t.shape}")
    if direction not in (1, -1):
        raise DataError(f"direction must be +1 or -1, got {direction}")
    start_index = int(start_index)
    if start_index < 0:
        start_index += t.size
    if not 0 <= start_index < t.size:
        return float("nan")
    reached = direction * (x[start_index:] - level) >= 0.0
    if not reached.any():
        return float("nan")
    i = start_index + int(np.argmax(reached))
    if i == start_index:
        return float(t[i])
    x0, x1 = x[i - 1], x[i]
    frac = (level - x0) / (x1 - x0)
    return float(t[i - 1] + frac * (t[i] - t[i - 1]))


def double_integrate(t, a, t0):
    """Displacement from ``t0`` by double trapezoidal integration of an acceleration.

    The velocity and the displacement are both zero at ``t0`` (S7.11.9: lateral velocity and
    displacement zeroed at BOS): ``y(t) = int_t0^t int_t0^s a(u) du ds``. ``t0`` need not be a
    sample time: it is inserted into the grid (``a`` interpolated linearly there) so the initial
    conditions hold exactly, then the result is returned on the original samples (values before
    ``t0`` integrate backwards).

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing time base [s].
    a : array_like, shape (n,)
        Acceleration [m/s^2].
    t0 : float
        Start of the integration [s], inside ``[t[0], t[-1]]``.

    Returns
    -------
    numpy.ndarray, shape (n,)
        Displacement [m].
    """
    from scipy.integrate import cumulative_trapezoid

    t = _as_time(t)
    a = np.asarray(a, dtype=float)
    if a.shape != t.shape:
        raise DataError(f"acceleration shape {a.shape} does not match time base {t.shape}")
    t0 = float(t0)
    if not t[0] <= t0 <= t[-1]:
        raise DataError(f"integration start {t0:g} s lies outside the record [{t[0]:g}, {t[-1]:g}] s")
    k = int(np.searchsorted(t, t0))
    inserted = not (k < t.size and t[k] == t0)
    if inserted:
        tt = np.insert(t, k, t0)
        aa = np.insert(a, k, np.interp(t0, t, a))
    else:
        tt, aa = t, a
    v = cumulative_trapezoid(aa, tt, initial=0.0)
    v -= v[k]
    y = cumulative_trapezoid(v, tt, initial=0.0)
    y -= y[k]
    return np.delete(y, k) if inserted else y
