"""ISO 7401 (lateral transient response, open loop): its numbers and its characteristic values.

ISO 7401 (third edition 2011; clauses 10 step input, 12 random input, 13 pulse input, its
frequency-domain analysis assuming a linear vehicle, 5.1) characterizes a car's transient
response to the handwheel in the time domain (step) and the frequency domain (random or pulse
input). What the search tool's stored public material confirmed is the standard's structure (the
clauses above, the linear-response caveat); the numbers below are each marked as the standard's
where that material states them and as ours otherwise (docs/iso7401.md says which and why).

Time domain, step (:func:`step_metrics`): the time origin is the instant the handwheel passes 50 %
of its step; the **response time** is from it to the first instant the response reaches 90 % of
its steady-state value, the **peak response time** to its first peak, the **overshoot** the peak
over the steady state less one; the steady state is the mean over the end of the hold.

Frequency domain (:func:`pulse_response`, :func:`random_response`): the transfer functions of yaw
rate and lateral acceleration over the handwheel angle; for a pulse the ratio of the records'
Fourier transforms (the response has decayed by the record's end), for a random input the H1
estimate ``G_xy / G_xx`` of Welch-averaged spectra with the coherence ``|G_xy|^2 / (G_xx G_yy)``.
:func:`frequency_metrics`: the gain at 0 Hz (steady state), gain and phase at 1 Hz, the
resonance (the largest gain and where), and the bandwidth (the first frequency at which the gain
falls below :data:`BANDWIDTH_GAIN_FRACTION` of the 0 Hz gain, -3 dB).

SI inside (rad, rad/s, m/s^2, s, Hz); functions on numpy arrays.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional

import numpy as np

from ..units import KPH

# --- the test (ISO 7401; "ours" where the stored material did not give the standard's number) ---
#: Test speed [m/s] (ISO 7401: 80 km/h, the standard's test speed; 100 km/h and more optional).
TEST_SPEED_MPS = 80.0 * KPH
#: Steady-state lateral acceleration the step and the pulse are sized for [m/s^2] (ISO 7401: 4 m/s^2).
LATERAL_ACCELERATION_MPS2 = 4.0
#: Handwheel ramp of the step, 0 to 100 % [s] (our choice: the 0.2 s of a typical steering robot's step).
STEP_RAMP_S = 0.2
#: Share of the handwheel step that sets the time origin (ISO 7401: 50 %).
TIME_ORIGIN_FRACTION = 0.5
#: Share of the steady state that ends the response time (ISO 7401: 90 %).
RESPONSE_FRACTION = 0.9
#: Duration of the triangular handwheel pulse [s] (ISO 7401, pulse input: 0.3 s to 0.5 s; ours 0.4 s).
PULSE_S = 0.4
#: The frequency of the gain and phase the standard reports [Hz] (ISO 7401: 1 Hz).
CHARACTERISTIC_FREQUENCY_HZ = 1.0
#: The gain that bounds the bandwidth, as a share of the 0 Hz gain (-3 dB; our choice of definition).
BANDWIDTH_GAIN_FRACTION = 1.0 / math.sqrt(2.0)
#: Highest frequency of the transfer functions [Hz] (ISO 7401, random input: content up to at least 2 Hz;
#: ours 3 Hz).
MAX_FREQUENCY_HZ = 3.0


class StepMetrics(NamedTuple):
    """The step's characteristic values of one response (SI; times from the time origin)."""

    steady: float                    #: steady-state value (the mean over the end of the hold)
    response_time_s: float           #: to 90 % of ``steady`` (nan: never reached)
    peak_response_time_s: float      #: to the first peak (nan: no peak before the steady state)
    peak: float                      #: the response at that peak
    overshoot: float                 #: ``peak / steady - 1`` (0: no overshoot)


def time_origin(t_s, handwheel_rad, fraction: float = TIME_ORIGIN_FRACTION) -> float:
    """The instant the handwheel first reaches ``fraction`` of its final value [s] (linear between samples)."""
    hw = np.asarray(handwheel_rad, dtype=float)
    final = float(np.mean(hw[-max(1, len(hw) // 20):]))
    return first_crossing(np.asarray(t_s, float), hw * math.copysign(1.0, final), fraction * abs(final))


def first_crossing(t, y, level: float) -> float:
    """The first instant ``y`` reaches ``level`` from below [s], linear between samples (nan: never)."""
    above = np.flatnonzero(y >= level)
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - y[k - 1]) / (y[k] - y[k - 1]) * (t[k] - t[k - 1]))


def _peak(t, y, k: int) -> tuple[float, float]:
    """The peak at sample ``k`` refined by the parabola through it and its neighbours."""
    if k <= 0 or k >= len(y) - 1:
        return float(t[k]), float(y[k])
    y0, y1, y2 = y[k - 1], y[k], y[k + 1]
    den = y0 - 2.0 * y1 + y2
    if den >= 0.0:
        return float(t[k]), float(y1)
    d = 0.5 * (y0 - y2) / den
    h = float(t[k + 1] - t[k])
    return float(t[k] + d * h), float(y1 - 0.25 * (y0 - y2) * d)


def step_metrics(t_s, response, t0_s: float, steady_from_s: float) -> StepMetrics:
    """:class:`StepMetrics` of ``response`` to a handwheel step whose time origin is ``t0_s``
    (:func:`time_origin`); its steady state is the mean from ``steady_from_s`` on. A response to a
    clockwise step is judged in its own sense (its sign is taken off)."""
    t, y = np.asarray(t_s, float), np.asarray(response, float)
    steady = float(np.mean(y[t >= steady_from_s]))
    sign = math.copysign(1.0, steady) if steady != 0.0 else 1.0
    y, steady = y * sign, abs(steady)
    after = t >= t0_s
    t_r = first_crossing(t[after], y[after], RESPONSE_FRACTION * steady) - t0_s
    window = np.flatnonzero(after & (t < steady_from_s))
    k = _first_peak(y, window, RESPONSE_FRACTION * steady)
    if k is None:
        return StepMetrics(sign * steady, t_r, math.nan, math.nan, 0.0)
    t_p, peak = _peak(t, y, k)
    return StepMetrics(sign * steady, t_r, t_p - t0_s, sign * peak, max(peak / steady - 1.0, 0.0))


def _first_peak(y, window, floor: float) -> Optional[int]:
    """The first local maximum of ``y`` in ``window`` (indices) at or above ``floor`` (None: none,
    the response rises to its steady state without a peak)."""
    if window.size < 3:
        return None
    w = y[window]
    peaks = np.flatnonzero((w[1:-1] >= w[:-2]) & (w[1:-1] > w[2:]) & (w[1:-1] >= floor))
    return int(window[peaks[0] + 1]) if peaks.size else None


class FrequencyResponse(NamedTuple):
    """Transfer functions of yaw rate and lateral acceleration over the handwheel angle on a grid
    of frequencies [Hz]: complex, [1/s] and [m/s^2 per rad]; their coherences (1 for a pulse)."""

    frequency_hz: np.ndarray
    yaw_rate: np.ndarray
    lateral_acceleration: np.ndarray
    yaw_rate_coherence: np.ndarray
    lateral_acceleration_coherence: np.ndarray


def fourier(t_s, x, frequency_hz) -> np.ndarray:
    """``X(f) = sum_k x_k exp(-2 pi j f t_k) dt`` of a uniformly sampled record at the frequencies."""
    t, x = np.asarray(t_s, float), np.asarray(x, float)
    dt = float(t[1] - t[0])
    return np.exp(-2j * np.pi * np.outer(frequency_hz, t)) @ x * dt


def pulse_response(t_s, handwheel_rad, yaw_rate_rad_s, ay_mps2, frequency_hz, before_s: float) -> FrequencyResponse:
    """The transfer functions from a pulse: each record less its mean before the pulse (``t <
    before_s``, the car going straight), the ratio of their Fourier transforms."""
    t = np.asarray(t_s, float)
    pre = t < before_s

    def zeroed(x):
        x = np.asarray(x, float)
        return x - (float(np.mean(x[pre])) if pre.any() else 0.0)

    f = np.asarray(frequency_hz, float)
    x = fourier(t, zeroed(handwheel_rad), f)
    ones = np.ones(f.shape)
    return FrequencyResponse(f, fourier(t, zeroed(yaw_rate_rad_s), f) / x, fourier(t, zeroed(ay_mps2), f) / x,
                             ones, ones.copy())


def random_response(t_s, handwheel_rad, yaw_rate_rad_s, ay_mps2, segment_s: float,
                    max_frequency_hz: float) -> FrequencyResponse:
    """The H1 transfer functions ``G_xy / G_xx`` and the coherences from Welch-averaged spectra
    (Hann segments of ``segment_s``, half overlapping, each less its mean), up to ``max_frequency_hz``."""
    from scipy import signal

    t = np.asarray(t_s, float)
    fs = 1.0 / float(t[1] - t[0])
    n = int(round(segment_s * fs))
    x = np.asarray(handwheel_rad, float)

    def spectra(y):
        f, gxy = signal.csd(x, y, fs=fs, nperseg=n, detrend="constant")
        _, gxx = signal.welch(x, fs=fs, nperseg=n, detrend="constant")
        _, gyy = signal.welch(y, fs=fs, nperseg=n, detrend="constant")
        return f, gxy / gxx, np.abs(gxy) ** 2 / (gxx * gyy)

    f, h_r, c_r = spectra(np.asarray(yaw_rate_rad_s, float))
    _, h_a, c_a = spectra(np.asarray(ay_mps2, float))
    keep = (f > 0.0) & (f <= max_frequency_hz + 1e-9)
    return FrequencyResponse(f[keep], h_r[keep], h_a[keep], c_r[keep], c_a[keep])


class FrequencyMetrics(NamedTuple):
    """The characteristic values of one transfer function (gains in its unit, phases in rad)."""

    gain_0hz: float                  #: steady-state gain (the grid's lowest frequency's)
    gain_1hz: float                  #: gain at :data:`CHARACTERISTIC_FREQUENCY_HZ`
    phase_1hz_rad: float             #: phase there (negative: the response lags)
    resonance_hz: float              #: frequency of the largest gain
    peak_ratio: float                #: the largest gain over the 0 Hz gain
    bandwidth_hz: float              #: first frequency the gain falls below 1/sqrt(2) of the 0 Hz gain (nan: none)


def frequency_metrics(frequency_hz, h) -> FrequencyMetrics:
    """:class:`FrequencyMetrics` of the transfer function ``h`` on the grid ``frequency_hz``
    (increasing; the 1 Hz values interpolated, the gain in magnitude and the phase unwrapped)."""
    f, h = np.asarray(frequency_hz, float), np.asarray(h, complex)
    gain, phase = np.abs(h), np.unwrap(np.angle(h))
    g0 = float(gain[0])
    k = int(np.argmax(gain))
    below = np.flatnonzero(gain < BANDWIDTH_GAIN_FRACTION * g0)
    if below.size and below[0] > 0:
        j = int(below[0])
        level = BANDWIDTH_GAIN_FRACTION * g0
        bandwidth = float(f[j - 1] + (gain[j - 1] - level) / (gain[j - 1] - gain[j]) * (f[j] - f[j - 1]))
    else:
        bandwidth = math.nan
    at = CHARACTERISTIC_FREQUENCY_HZ
    inside = f[0] <= at <= f[-1]
    return FrequencyMetrics(g0, float(np.interp(at, f, gain)) if inside else math.nan,
                            float(np.interp(at, f, phase)) if inside else math.nan,
                            float(f[k]), float(gain[k] / g0) if g0 > 0.0 else math.nan, bandwidth)
