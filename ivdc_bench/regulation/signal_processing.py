"""Signal processing for test data: filters, running averages, resampling, crossings, integration.

Pure functions on numpy arrays, used by the procedures to judge simulated and measured time
series alike (49 CFR 571.126 S7.11). Time in s, frequencies in Hz; the signals keep whatever SI
unit they came in. Multi-channel arrays are processed along the last axis (time last).
"""

import functools
import math

import numpy as np

from ivdc_bench._kernels.jit import kernel
from ivdc_bench.errors import DataError

# No scipy here: importing scipy.signal (and with it scipy.stats) costs more than a whole default
# run judges; the filter design, the forward-backward pass, the peak search and the cumulative
# integral are a few lines each, and the tests compare every one with scipy's.

#: Relative spread of the sample intervals below which a time base counts as uniform [-].
UNIFORM_DT_RTOL = 1e-6


def _as_time(t):
    """Validate a 1-D, finite, strictly increasing time base [s]; return it as a float array."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1:
        raise DataError(f"time base must be 1-D, got shape {t.shape}")
    if t.size < 2:
        raise DataError(f"time base needs at least 2 samples, got {t.size}")
    # One pass in the usual case: strictly increasing (a nan fails it) with finite ends means
    # every sample is finite; only a time base that fails is looked at again, for the message.
    if not (np.diff(t) > 0.0).all() or not (math.isfinite(t[0]) and math.isfinite(t[-1])):
        if not np.all(np.isfinite(t)):
            raise DataError("time base contains non-finite values")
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
def butterworth_lowpass_sos(order, cutoff_hz, fs_hz):
    """Second-order sections of a digital Butterworth low-pass of ``order`` [-], cutoff [Hz], rate [Hz].

    The analog prototype's poles ``s_k = w_a exp(j pi (2k + order + 1) / (2 order))``, on a circle
    of the prewarped cutoff ``w_a = 2 fs tan(pi fc / fs)`` [rad/s], map to the z-plane by the
    bilinear transform ``z = (2 fs + s) / (2 fs - s)``; every zero lands at z = -1. Conjugate
    pole pairs make second-order sections ``[b0, b1, b2, 1, a1, a2]`` (an odd order adds one
    first-order section with ``b2 = a2 = 0``), ordered from the pole farthest from the unit circle
    to the nearest, each scaled to unit gain at DC. The design ``scipy.signal.butter(order, fc,
    fs=fs, output="sos")`` makes, to rounding (tests/regulation/test_signal_processing.py compares them);
    written here because importing scipy.signal costs a second that a run does not need.
    Returns a read-only array of shape (ceil(order / 2), 6).
    """
    order = int(order)
    w_a = 2.0 * fs_hz * math.tan(math.pi * cutoff_hz / fs_hz)
    fs2 = 2.0 * fs_hz
    m = np.arange(-order + 1, order, 2)
    s_poles = -w_a * np.exp(1j * math.pi * m / (2.0 * order))
    z_poles = (fs2 + s_poles) / (fs2 - s_poles)
    upper = z_poles[z_poles.imag > 0.0]
    real = z_poles[np.abs(z_poles.imag) <= 1e-12 * np.abs(z_poles)].real
    sections = []
    for p in real:                                      # odd order: the one real pole, farthest out
        a = np.array([1.0, -p, 0.0])
        sections.append(np.concatenate([np.array([1.0, 1.0, 0.0]) * (a.sum() / 2.0), a]))
    for p in upper[np.argsort(-np.abs(1.0 - np.abs(upper)))]:
        a = np.array([1.0, -2.0 * p.real, p.real * p.real + p.imag * p.imag])
        sections.append(np.concatenate([np.array([1.0, 2.0, 1.0]) * (a.sum() / 4.0), a]))
    sos = np.array(sections)
    sos.setflags(write=False)
    return sos


def _sos_steady_state(sos):
    """Initial states of each section's transposed direct form II for a unit step held since
    forever (``scipy.signal.sosfilt_zi``): ``z0 = g - b0``, ``z1 = b2 - a2 g`` with ``g`` the
    section's DC gain, times the DC gain of the sections before it. Shape (sections, 2)."""
    zi = np.empty((sos.shape[0], 2))
    scale = 1.0
    for s, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        g = (b0 + b1 + b2) / (1.0 + a1 + a2)
        zi[s] = scale * (g - b0), scale * (b2 - a2 * g)
        scale *= g
    return zi


@kernel
def sos_filter_rows(sos, zi, x, y, z, backward):
    """Run the cascade ``sos`` over each row of ``x`` into ``y`` (shape (rows, n)), forward or
    (``backward`` true) from the last sample to the first, transposed direct form II per
    section; each row's states start at ``zi`` times its first sample in the pass's direction
    (the steady state of a step at that level). ``z`` (sections, 2) is working space."""
    n_rows, n = x.shape
    n_sec = sos.shape[0]
    for i in range(n_rows):
        x0 = x[i, n - 1] if backward else x[i, 0]
        for s in range(n_sec):
            z[s, 0] = zi[s, 0] * x0
            z[s, 1] = zi[s, 1] * x0
        for m in range(n):
            j = n - 1 - m if backward else m
            v = x[i, j]
            for s in range(n_sec):
                out = sos[s, 0] * v + z[s, 0]
                z[s, 0] = sos[s, 1] * v - sos[s, 4] * out + z[s, 1]
                z[s, 1] = sos[s, 2] * v - sos[s, 5] * out
                v = out
            y[i, j] = v


def forward_backward(sos, x, padlen):
    """The zero-phase forward-backward pass of ``sos`` over the last axis of ``x`` with an odd
    extension of ``padlen`` samples at each end (``scipy.signal.sosfiltfilt``'s default edge
    handling: a constant or a straight line passes unchanged)."""
    x = np.asarray(x, dtype=float)
    shape = x.shape
    flat = x.reshape(-1, shape[-1])
    ext = np.concatenate((2.0 * flat[:, :1] - flat[:, padlen:0:-1], flat,
                          2.0 * flat[:, -1:] - flat[:, -2:-(padlen + 2):-1]), axis=1)
    sos = np.ascontiguousarray(sos, dtype=float)
    zi = _sos_steady_state(sos)
    work = np.empty((sos.shape[0], 2))
    fwd = np.empty_like(ext)
    sos_filter_rows(sos, zi, ext, fwd, work, False)
    both = np.empty_like(ext)
    sos_filter_rows(sos, zi, fwd, both, work, True)
    return both[:, padlen:padlen + shape[-1]].reshape(shape)


def butterworth_zero_phase(x, fs_hz, cutoff_hz, poles=12):
    """Phaseless Butterworth low-pass filter (49 CFR 571.126 S7.11.1-S7.11.3).

    The regulation's "12-pole phaseless Butterworth filter" is a Butterworth low-pass of order
    ``poles / 2`` (6 for 12 poles) run forward and then backward over the record
    (:func:`forward_backward`, as ``scipy.signal.sosfiltfilt``): the two passes cancel each
    other's phase, and the magnitude response is the square of the single pass, so the combined
    filter has ``poles`` poles and zero phase. Its gain at the cutoff is 0.5 (-6 dB). Edges are
    handled by an odd extension, which leaves a constant offset untouched.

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
    sos = butterworth_lowpass_sos(int(poles) // 2, cutoff_hz, fs_hz)
    padlen = 3 * (2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum())))
    n = x.shape[-1] if x.ndim else 0
    if n <= padlen:
        raise DataError(
            f"record too short for the phaseless filter: {n} samples, the forward-backward pass "
            f"pads {padlen} samples and needs more than that"
        )
    return forward_backward(sos, x, padlen)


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
    v = cumulative_trapezoid(aa, tt)
    v -= v[k]
    y = cumulative_trapezoid(v, tt)
    y -= y[k]
    return np.delete(y, k) if inserted else y


def cumulative_trapezoid(y, t):
    """Running trapezoidal integral of ``y(t)`` from ``t[0]`` along the last axis, starting at 0
    (``scipy.integrate.cumulative_trapezoid(y, t, initial=0)``, the same arithmetic)."""
    y = np.asarray(y, dtype=float)
    d = np.diff(np.asarray(t, dtype=float))
    res = np.cumsum(d * (y[..., 1:] + y[..., :-1]) / 2.0, axis=-1)
    return np.concatenate((np.zeros(y.shape[:-1] + (1,)), res), axis=-1)


def first_prominent_peak(x, min_height, min_prominence):
    """Index of the first local maximum of ``x`` (1-D) at least ``min_height`` high and at least
    ``min_prominence`` prominent, or -1: the first peak ``scipy.signal.find_peaks(x,
    height=min_height, prominence=min_prominence)`` returns.

    A local maximum is a sample, or the middle (left of centre for an even count) of a run of
    equal samples, with lower neighbours on both sides; the end samples never are. Its
    prominence is its height above the higher of the two lowest points between it and the
    nearest higher sample (or the record's end) on either side.
    """
    x = np.asarray(x, dtype=float)
    # The local maxima, plateaus included: where the signal changes (a nan is a change that
    # neither rises nor falls), a rise followed by a fall; found at once, not sample by sample.
    after, before = x[1:], x[:-1]
    changes = np.flatnonzero(after != before)
    rises, falls = (after > before)[changes], (after < before)[changes]
    tops = np.flatnonzero(rises[:-1] & falls[1:])
    for j in tops:
        peak = (changes[j] + 1 + changes[j + 1]) // 2     # the plateau's middle, left of centre
        top = x[peak]
        if not top >= min_height:
            continue
        i = changes[j] + 1                                  # the plateau's first sample
        left = x[:i + 1][::-1]
        higher = np.flatnonzero(left > top)
        left_min = left[:higher[0] if higher.size else left.size].min()
        right = x[peak:]
        higher = np.flatnonzero(right > top)
        right_min = right[:higher[0] if higher.size else right.size].min()
        if top - max(left_min, right_min) >= min_prominence:
            return int(peak)
    return -1
