"""S7.11 data processing of FMVSS 126 / UN R13-H, shared by the SIS and SwD evaluators.

Validation and resampling of the channels, the 12-pole phaseless filters (S7.11.1-S7.11.3),
roll correction (S7.11.3), the handwheel rate (S7.11.4), the zeroing range (S7.11.5, with the
static pre-steer fallback of the package docstring), BOS (S7.11.6), the steering reversal and
COS (S7.11.7). Pure functions on arrays; time in s, angles in rad, accelerations in m/s^2.
"""

from dataclasses import dataclass

import numpy as np

from ivdc_bench.errors import DataError
from ivdc_bench.regulation.signal_processing import (
    butterworth_zero_phase,
    first_crossing,
    is_uniform,
    resample_uniform,
    running_average,
    sample_rate,
)
from ivdc_bench.units import DEG, G

from .rules import (
    BOS_HANDWHEEL_RAD,
    FILTER_POLES,
    HANDWHEEL_CUTOFF_HZ,
    HANDWHEEL_RATE_AVERAGE_S,
    LATERAL_ACCEL_CUTOFF_HZ,
    MIN_SAMPLE_RATE_HZ,
    MIN_ZEROING_DATA_S,
    PRE_STEER_BAND_RAD,
    PRE_STEER_REFERENCE_S,
    YAW_RATE_CUTOFF_HZ,
    ZEROING_GUARD_S,
    ZEROING_RANGE_S,
    ZEROING_RATE_MIN_DURATION_S,
    ZEROING_RATE_THRESHOLD_RAD_S,
)


def validate_channels(t_s, channels):
    """Validate 1-D channels on a common, strictly increasing time base.

    ``channels`` is a list of (name, array or None); returns (t, list of arrays or None).
    """
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1:
        raise DataError(f"time must be a 1-D array, got shape {t.shape}")
    if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise DataError("time must be finite and strictly increasing, with at least 2 samples")
    arrays = []
    for name, x in channels:
        if x is None:
            arrays.append(None)
            continue
        x = np.asarray(x, dtype=float)
        if x.shape != t.shape:
            raise DataError(f"channel {name!r} has shape {x.shape}, time has {t.shape}")
        if not np.all(np.isfinite(x)):
            raise DataError(f"channel {name!r} contains non-finite values")
        arrays.append(x)
    return t, arrays


def prepare_channels(t_s, channels, fs_hz, notes):
    """Validate the channels and resample them to a uniform time base if needed.

    Returns (t, list of arrays or None, sample rate [Hz]).
    """
    t, arrays = validate_channels(t_s, channels)
    if is_uniform(t):
        fs = sample_rate(t)
        check_sample_rate(fs)
        return t, arrays, fs
    fs = float(fs_hz) if fs_hz is not None else sample_rate(t)
    check_sample_rate(fs)
    present = [x for x in arrays if x is not None]
    t_u, stacked = resample_uniform(t, np.stack(present), fs)
    it = iter(stacked)
    arrays = [None if x is None else next(it) for x in arrays]
    notes.append(f"irregular time stamps: resampled to a uniform {fs:g} Hz by linear interpolation")
    return t_u, arrays, fs


def check_sample_rate(fs_hz):
    """Raise DataError if ``fs_hz`` is below ``MIN_SAMPLE_RATE_HZ`` (package docstring)."""
    if not np.isfinite(fs_hz) or fs_hz < MIN_SAMPLE_RATE_HZ * (1.0 - 1e-6):
        raise DataError(
            f"sampling rate {fs_hz:.4g} Hz is too low for the S7.11 filters: at least "
            f"{MIN_SAMPLE_RATE_HZ:g} Hz is needed (12-pole {HANDWHEEL_CUTOFF_HZ:g} Hz handwheel filter, "
            f"Nyquist frequency {0.5 * fs_hz:.4g} Hz)"
        )


def filter_channels(fs_hz, handwheel_rad=None, yaw_rate_rad_s=None, ay_mps2=None):
    """The S7.11.1-S7.11.3 filters: 12-pole phaseless Butterworth, 10 Hz handwheel, 6 Hz yaw
    rate and lateral acceleration, on uniformly sampled channels. None stays None."""
    cut = ((handwheel_rad, HANDWHEEL_CUTOFF_HZ), (yaw_rate_rad_s, YAW_RATE_CUTOFF_HZ),
           (ay_mps2, LATERAL_ACCEL_CUTOFF_HZ))
    return tuple(None if x is None else butterworth_zero_phase(x, fs_hz, fc, FILTER_POLES) for x, fc in cut)


def roll_corrected(ay, roll, notes):
    """``ay`` roll corrected (``roll_correct_ay``) when a roll channel is given, noted; else ``ay``."""
    if roll is None:
        return ay
    notes.append("lateral acceleration corrected for body roll with the roll channel (S7.11.3)")
    return roll_correct_ay(ay, roll)


def processed_signals(t_s, handwheel_rad, yaw_rate_rad_s=None, ay_mps2=None, *, zeroing_s, roll_rad=None,
                      fs_hz=None):
    """The channels as the evaluator judged them: uniform time, roll corrected, filtered, zeroed.

    The same steps as ``swd.evaluate_swd`` / ``sis.sis_amplitude_regression`` (resampling if irregular,
    roll correction when ``roll_rad`` is given, the S7.11 filters), each channel then zeroed on
    its mean over ``zeroing_s = (start, end)`` [s] (the run's zeroing range). For plots and
    exported time series.

    Returns
    -------
    dict
        ``time_s``, ``handwheel_rad`` and, when given, ``yaw_rate_rad_s`` and ``ay_mps2``.
    """
    notes = []
    t, (hw, r, ay, roll), fs = prepare_channels(
        t_s, [("handwheel_rad", handwheel_rad), ("yaw_rate_rad_s", yaw_rate_rad_s), ("ay_mps2", ay_mps2),
              ("roll_rad", roll_rad)], fs_hz, notes)
    if ay is not None:
        ay = roll_corrected(ay, roll, notes)
    hw_f, r_f, ay_f = filter_channels(fs, hw, r, ay)
    z0, z1 = (float(v) for v in zeroing_s)
    out = {"time_s": t}
    for name, x in (("handwheel_rad", hw_f), ("yaw_rate_rad_s", r_f), ("ay_mps2", ay_f)):
        if x is not None:
            out[name] = x - window_mean(t, x, z0, z1)
    return out


def pre_steer(t, hw_f):
    """Initial handwheel value, index where steering starts, index of the first large excursion
    (beyond half the largest), initial steer direction (the sign of that excursion)."""
    n_ref = max(int(np.searchsorted(t, t[0] + PRE_STEER_REFERENCE_S)), 1)
    ref = float(np.median(hw_f[:n_ref]))
    dev = hw_f - ref
    outside = np.abs(dev) > PRE_STEER_BAND_RAD
    if not outside.any():
        raise DataError(
            f"the handwheel never leaves a {PRE_STEER_BAND_RAD / DEG:g} deg band around its initial "
            "value: no steer in the record"
        )
    i_dep = int(np.argmax(outside))
    if i_dep < n_ref:
        raise DataError(
            f"steering starts at {t[i_dep]:.3f} s, within the first {PRE_STEER_REFERENCE_S:g} s of "
            "the record: no static pre-steer data to zero on"
        )
    i_big = int(np.argmax(np.abs(dev) >= 0.5 * np.max(np.abs(dev))))
    direction = 1 if dev[i_big] > 0.0 else -1
    return ref, i_dep, i_big, direction


def static_window(t, i_dep, notes, what):
    """Static pre-steer window (our fallback / SIS zeroing): (start, end) [s]."""
    end = t[i_dep] - ZEROING_GUARD_S
    start = max(t[0], end - ZEROING_RANGE_S)
    if end - start < MIN_ZEROING_DATA_S:
        raise DataError(
            f"{what}: only {max(end - start, 0.0):.3f} s of static data before the steer starts at "
            f"{t[i_dep]:.3f} s; at least {MIN_ZEROING_DATA_S:g} s are needed for zeroing"
        )
    if end - start < ZEROING_RANGE_S - 1e-9:
        notes.append(
            f"{what}: static pre-steer window shortened to {end - start:.3f} s by the start of the record"
        )
    return start, end


def window_mean(t, x, start, end):
    """Mean of ``x`` over the time window [start, end] [s] (a zeroing range, S7.11.5.2)."""
    m = (t >= start - 1e-12) & (t <= end + 1e-12)
    if m.sum() < 2:
        raise DataError(f"zeroing range [{start:.3f}, {end:.3f}] s holds fewer than 2 samples")
    return float(np.mean(x[m]))


def _crossing_time(t, y, i):
    """Interpolated time where y (already level-subtracted) changes sign between i-1 and i."""
    if i <= 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    return float(t[i - 1] + (0.0 - y0) / (y1 - y0) * (t[i] - t[i - 1]))


def _literal_zeroing_instant(t, rate_avg):
    """First instant |rate| > 75 deg/s that stays above for >= 200 ms (S7.11.5.1), or nan."""
    y = np.abs(rate_avg) - ZEROING_RATE_THRESHOLD_RAD_S
    above = y > 0.0
    if not above.any():
        return float("nan")
    edges = np.diff(above.astype(np.int8))
    starts = np.flatnonzero(edges == 1) + 1
    ends = np.flatnonzero(edges == -1) + 1
    if above[0]:
        starts = np.insert(starts, 0, 0)
    if above[-1]:
        ends = np.append(ends, above.size)
    for s, e in zip(starts, ends):
        t_in = _crossing_time(t, y, s)
        t_out = float(t[-1]) if e >= above.size else _crossing_time(t, y, e)
        if t_out - t_in >= ZEROING_RATE_MIN_DURATION_S - 1e-12:
            return t_in
    return float("nan")


def roll_correct_ay(ay_mps2, roll_rad, g=G):
    """Lateral acceleration corrected for body roll (49 CFR 571.126 S7.11.3) [m/s^2].

    A body-fixed accelerometer on a body rolled by ``roll`` (ISO 8855: right-hand about the
    forward x axis, so positive = left side up, as in a left turn) reads
    ``ay * cos(roll) + g * sin(roll)``: gravity leaks into the lateral channel. With no vertical
    acceleration the horizontal lateral acceleration is therefore
    ``(ay_measured - g * sin(roll)) / cos(roll)``; for small roll angles this is
    ``ay_measured - g * sin(roll)`` (within 0.5 % below 5.7 deg). The regulation only says to
    remove "the effects caused by vehicle body roll"; this is that correction. Sensor-placement
    correction (coordinate transformation to the CG) needs the vehicle's geometry and is left to
    the data source.

    Parameters
    ----------
    ay_mps2 : array_like
        Measured lateral acceleration, body axes [m/s^2].
    roll_rad : array_like
        Roll angle [rad], ISO 8855 sign.
    g : float
        Gravity [m/s^2].
    """
    roll = np.asarray(roll_rad, dtype=float)
    return (np.asarray(ay_mps2, dtype=float) - g * np.sin(roll)) / np.cos(roll)




# --- SwD steer: first peak, zeroing range, BOS, reversal, COS --------------------------------
def first_peak_time(t, hw_f, ref, i_dep, i_big, direction):
    """Time of the first handwheel peak [s]: the top of the first lobe in the initial direction.

    Searched from the first large excursion (``i_big`` of ``pre_steer``), so the filter's
    ringing just before the steer cannot end the lobe; ``ref`` is the initial handwheel value.
    """
    lobe = direction * (hw_f - ref)
    i_lobe = i_big if lobe[i_big] > 0.0 else i_dep + int(np.argmax(lobe[i_dep:] > PRE_STEER_BAND_RAD))
    back = np.flatnonzero(lobe[i_lobe:] < 0.0)
    i_back = i_lobe + int(back[0]) if back.size else t.size
    return float(t[i_lobe + int(np.argmax(lobe[i_lobe:i_back]))])


def swd_zeroing_range(t, hw_f, fs, i_dep, t_first_peak, notes):
    """The zeroing range (S7.11.4, S7.11.5) of a SwD run: ``(start, end, fallback)`` [s].

    The handwheel rate is the derivative of the filtered angle, 0.1 s centred running average;
    the first instant its magnitude exceeds 75 deg/s and stays above for 200 ms is accepted if it
    precedes the first handwheel peak, and the range is the 1.0 s before it (shortened by the
    start of the record to no less than ``MIN_ZEROING_DATA_S``, noted). Otherwise the static
    pre-steer window is used (``fallback`` True, noted; package docstring).
    """
    rate = running_average(np.gradient(hw_f, t), fs, HANDWHEEL_RATE_AVERAGE_S, centered=True)
    t_inst = _literal_zeroing_instant(t, rate)
    if np.isfinite(t_inst) and t_inst <= t_first_peak:
        return (*_literal_zeroing_range(t, t_inst, notes), False)
    z0, z1 = static_window(t, i_dep, notes, "SwD zeroing")
    rule = "the 0.1 s-averaged handwheel rate exceeds 75 deg/s for 200 ms (S7.11.5.1)"
    if np.isfinite(t_inst):
        why = (
            f"the first instant {rule} is {t_inst:.3f} s, after the first handwheel peak at "
            f"{t_first_peak:.3f} s, so the literal zeroing range would hold steering"
        )
    else:
        why = f"no instant where {rule}"
    notes.append(
        f"zeroing fallback: {why} (expected below about 28 deg amplitude); zeroed on the static "
        f"pre-steer data [{z0:.3f}, {z1:.3f}] s instead"
    )
    return z0, z1, True


def _literal_zeroing_range(t, z1, notes):
    """The 1.0 s before the S7.11.5.1 instant ``z1`` (S7.11.5.2), cut by the record's start."""
    z0 = z1 - ZEROING_RANGE_S
    if z0 < t[0] - 1e-9:
        if z1 - t[0] < MIN_ZEROING_DATA_S:
            raise DataError(
                f"zeroing range (S7.11.5.2) needs the {ZEROING_RANGE_S:g} s before {z1:.3f} s; the "
                f"record starts at {t[0]:.3f} s, leaving {max(z1 - t[0], 0.0):.3f} s "
                f"(< {MIN_ZEROING_DATA_S:g} s): zeroing data missing"
            )
        z0 = float(t[0])
        notes.append(f"zeroing range shortened to {z1 - z0:.3f} s by the start of the record")
    return z0, z1


@dataclass(frozen=True)
class SteerEvents:
    """BOS (S7.11.6), the handwheel reversal between the lobes and COS (S7.11.7) [s], and the
    sample indices of BOS and of the reversal."""

    bos_s: float
    t_reversal_s: float
    cos_s: float
    i_bos: int
    i_reversal: int


def steer_events(t, s_hw, z1):
    """BOS, reversal and COS of a zeroed handwheel ``s_hw`` in the initial steer direction [rad].

    BOS: first time after the zeroing range (ending ``z1`` [s]) the handwheel reaches 5 deg
    (interpolated). Reversal: its sign change after the first lobe. COS: the first return to
    zero after the handwheel has been beyond half the opposite lobe's amplitude (interpolated).

    Raises
    ------
    DataError
        If any of the three is missing (not a sine with dwell).
    """
    bos = first_crossing(t, s_hw, BOS_HANDWHEEL_RAD, start_index=int(np.searchsorted(t, z1)), direction=+1)
    if not np.isfinite(bos):
        raise DataError(
            f"the zeroed handwheel never reaches {BOS_HANDWHEEL_RAD / DEG:g} deg in the initial steer "
            "direction after the zeroing range: no BOS"
        )
    i_bos = int(np.searchsorted(t, bos))
    amp1 = float(np.max(s_hw[i_bos:]))
    i_lobe1 = i_bos + int(np.argmax(s_hw[i_bos:] >= 0.5 * amp1))
    t_rev = first_crossing(t, s_hw, 0.0, start_index=i_lobe1, direction=-1)
    if not np.isfinite(t_rev):
        raise DataError("the handwheel never reverses after its first lobe: not a sine with dwell")
    i_rev = int(np.searchsorted(t, t_rev))
    amp2 = float(np.max(-s_hw[i_rev:]))
    if amp2 <= BOS_HANDWHEEL_RAD:
        raise DataError("the handwheel has no opposite (second) lobe: not a sine with dwell")
    i_lobe2 = i_rev + int(np.argmax(-s_hw[i_rev:] >= 0.5 * amp2))
    cos = first_crossing(t, s_hw, 0.0, start_index=i_lobe2, direction=+1)
    if not np.isfinite(cos):
        raise DataError("the handwheel never returns to zero after its second lobe: no COS (S7.11.7)")
    return SteerEvents(bos_s=float(bos), t_reversal_s=float(t_rev), cos_s=float(cos), i_bos=i_bos, i_reversal=i_rev)
