"""What a measured run is, from its handwheel signal: SIS or SwD, initial direction, amplitude.

A one-sided ramp is a SIS, two opposite lobes of similar size a SwD; the amplitude is the
largest handwheel excursion, the direction the first large one; a mapping's ``runs`` entry
overrides them (:func:`classify_run`). A SwD run belongs to the series of A when its amplitude
is on it (:func:`match_series`), else it is :class:`NotInSeries`.

Decisions where the regulation is silent (documented, noted per run):

- Amplitude on the series: within ``max(AMPLITUDE_MATCH_ATOL_DEG, AMPLITUDE_MATCH_RTOL x
  amplitude)`` of a series amplitude and no farther than ``AMPLITUDE_MATCH_MAX_STEP_FRACTION``
  of the 0.5A step; the run is then judged at the series (commanded) amplitude, which decides
  whether the responsiveness criterion (>= 5A) applies.
- Sign convention: the handwheel angle and the yaw rate and lateral acceleration must correlate
  positively while steering (ISO 8855, left turn positive); a negative correlation is an error
  pointing to ``invert`` in the mapping, rather than a silently wrong verdict
  (:func:`check_signs`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DataError
from ..regulation import rules
from ..regulation.processing import check_sample_rate, filter_channels
from ..regulation.rules import swd_amplitude_series
from ..regulation.signal_processing import is_uniform, resample_uniform, sample_rate
from ..results.tables import direction_name
from ..units import DEG
from .log_run import LogDataError

#: Absolute tolerance of a run's amplitude against the series [deg] (our choice).
AMPLITUDE_MATCH_ATOL_DEG = 1.0
#: Relative tolerance of a run's amplitude against the series [-] (our choice).
AMPLITUDE_MATCH_RTOL = 0.02
#: Largest distance to a series amplitude, as a fraction of the 0.5A step [-] (our choice).
AMPLITUDE_MATCH_MAX_STEP_FRACTION = 0.25
#: A second lobe at least this fraction of the first makes a record a SwD (our choice).
SWD_MIN_LOBE_RATIO = 0.5
#: Correlation below which a channel is taken as inverted against the handwheel [-].
SIGN_CORRELATION_LIMIT = -0.3


@dataclass(frozen=True)
class Classification:
    """What a run is: ``kind`` "sis" | "swd", ``direction`` +1 (ccw) / -1 (cw) (``direction_given``
    when the mapping says it), the measured amplitude (largest handwheel excursion from the
    initial value) [rad], the commanded one when the mapping gives it, where the kind came
    from, the steer start [s], notes."""

    kind: str
    direction: int
    amplitude_measured_rad: float
    amplitude_given_rad: float | None
    source: str
    t_steer_start_s: float
    notes: tuple = ()
    direction_given: int | None = None


class NotInSeries(DataError):
    """A SwD run's amplitude is not one of the series of A."""




def _uniform(t, *xs):
    """``(t, xs)`` on a uniform time base (resampled at 1 / median interval if irregular)."""
    if is_uniform(t):
        return t, xs
    t_u, stacked = resample_uniform(t, np.stack(xs), sample_rate(t))
    return t_u, tuple(stacked)


def classify_run(run, spec=None):
    """Classify a :class:`ivdc_bench.measured.log_run.LoggedRun` from its handwheel signal.

    The handwheel is filtered as S7.11.1 asks (10 Hz) and referred to its initial value (the
    median of the first ``PRE_STEER_REFERENCE_S``). Two opposite lobes, the smaller at least
    ``SWD_MIN_LOBE_RATIO`` of the larger: a SwD, else a SIS ramp. Direction: the sign of the
    first excursion beyond half the largest (SwD) or of the larger lobe (SIS). ``spec`` (a
    mapping ``runs`` entry) overrides kind, direction and the SwD amplitude; a disagreement with
    the signal is noted.
    """
    t, (hw,) = _uniform(run.t_s, run.handwheel_rad)
    fs = sample_rate(t)
    check_sample_rate(fs)
    hw_f = filter_channels(fs, hw)[0]
    n_ref = max(int(np.searchsorted(t, t[0] + rules.PRE_STEER_REFERENCE_S)), 1)
    dev = hw_f - float(np.median(hw_f[:n_ref]))
    pos, neg = float(np.max(dev)), float(-np.min(dev))
    big = max(pos, neg)
    if big < rules.BOS_HANDWHEEL_RAD:
        raise DataError(f"no steer in the record: the handwheel stays within {big / DEG:.2f} deg of its initial "
                        f"value (a SIS or SwD steers well beyond {rules.BOS_HANDWHEEL_RAD / DEG:g} deg)")
    kind = "swd" if min(pos, neg) >= SWD_MIN_LOBE_RATIO * big else "sis"
    if kind == "swd":
        i_big = int(np.argmax(np.abs(dev) >= 0.5 * big))
        direction = 1 if dev[i_big] > 0 else -1
    else:
        direction = 1 if pos >= neg else -1
    out = np.abs(dev) > rules.PRE_STEER_BAND_RAD
    t_start = float(t[int(np.argmax(out))])
    notes, source, given, d_given = [], "inferred from the handwheel signal", None, None
    if spec is not None:
        if spec.kind is not None:
            if spec.kind != kind:
                notes.append(f"the mapping says {spec.kind.upper()}, the handwheel signal looks like a "
                             f"{kind.upper()}: the mapping's kind is used")
            kind, source = spec.kind, f"mapping ({spec.file})"
        if spec.direction is not None:
            d = 1 if spec.direction == "ccw" else -1
            if d != direction:
                notes.append(f"the mapping says {spec.direction}, the handwheel's first steer is "
                             f"{direction_name(direction)}: the mapping's direction is used")
            direction = d_given = d
        if spec.amplitude_deg is not None:
            given = spec.amplitude_deg * DEG
            if abs(given - big) > _tolerance(given, None):
                notes.append(f"commanded amplitude {spec.amplitude_deg:g} deg (mapping); the record's largest "
                             f"handwheel excursion is {big / DEG:.1f} deg")
    return Classification(kind=kind, direction=direction, amplitude_measured_rad=big, amplitude_given_rad=given,
                          source=source, t_steer_start_s=t_start, notes=tuple(notes), direction_given=d_given)


def _tolerance(amplitude_rad, a_rad):
    tol = max(AMPLITUDE_MATCH_ATOL_DEG * DEG, AMPLITUDE_MATCH_RTOL * abs(amplitude_rad))
    if a_rad is not None:
        tol = min(tol, AMPLITUDE_MATCH_MAX_STEP_FRACTION * rules.SWD_AMPLITUDE_STEP_FACTOR * a_rad)
    return tol


def match_series(amplitude_rad, a_rad):
    """The series amplitude [rad] and its 1-based index a SwD run belongs to (S7.9.3, S7.9.4).

    Raises
    ------
    NotInSeries
        If the amplitude is not within tolerance of one of ``swd_amplitude_series(a_rad)``
        (module docstring), e.g. above the 300 deg cap.
    """
    series = swd_amplitude_series(a_rad)
    amp = abs(float(amplitude_rad))
    i = int(np.argmin(np.abs(series - amp)))
    nearest = float(series[i])
    tol = _tolerance(nearest, a_rad)
    if abs(amp - nearest) <= tol:
        return nearest, i + 1
    a_deg = a_rad / DEG
    if amp > rules.SWD_AMPLITUDE_CAP_RAD + tol:
        raise NotInSeries(f"amplitude {amp / DEG:.1f} deg exceeds the {rules.SWD_AMPLITUDE_CAP_RAD / DEG:g} deg cap "
                          "of the series (S7.9.4): not in the series, not judged")
    raise NotInSeries(
        f"amplitude {amp / DEG:.1f} deg is not in the series of A = {a_deg:.1f} deg (1.5A = {series[0] / DEG:.1f}, "
        f"2.0A, ... {series[-1] / DEG:.1f} deg; S7.9.3, S7.9.4): the nearest is {nearest / DEG:.1f} deg "
        f"({nearest / a_rad:.3g}A), {abs(amp - nearest) / DEG:.1f} deg away (tolerance {tol / DEG:.2g} deg); "
        "not judged")


def _correlation(h, y):
    den = float(np.sqrt(np.sum(h * h) * np.sum(y * y)))
    return None if den <= 0.0 else float(np.sum(h * y) / den)


def check_signs(run, kind, direction, t_start):
    """LogDataError if the yaw rate or the lateral acceleration is inverted against the handwheel.

    The three channels must correlate positively over the first steer (ISO 8855). When both
    responses are opposite to the handwheel and agree with each other, the handwheel is the
    likelier inverted channel (a ccw run would otherwise be judged in the cw series), and the
    message names both fixes; when one response disagrees with the other two, that one is named.
    """
    t = run.t_s
    n_ref = max(int(np.searchsorted(t, t[0] + rules.PRE_STEER_REFERENCE_S)), 1)
    hw = run.handwheel_rad - np.median(run.handwheel_rad[:n_ref])
    i0 = int(np.searchsorted(t, t_start))
    end = t.size
    if kind == "swd":
        back = np.flatnonzero(direction * hw[i0:] < -rules.BOS_HANDWHEEL_RAD)
        end = i0 + int(back[0]) if back.size else t.size
    if end - i0 < 10:
        return
    h = hw[i0:end]
    y = {key: x[i0:end] - np.median(x[:n_ref]) for key, x in (("yaw_rate", run.yaw_rate_rad_s),
                                                                ("lateral_acceleration", run.ay_mps2))}
    c = {key: _correlation(h, v) for key, v in y.items()}
    inverted = [key for key, v in c.items() if v is not None and v < SIGN_CORRELATION_LIMIT]
    if not inverted:
        return
    words = {"yaw_rate": "yaw rate", "lateral_acceleration": "lateral acceleration"}
    axes = "the bench uses ISO 8855 axes (left turn positive)"
    if len(inverted) == 2:
        raise LogDataError(run.source, (
            f"the yaw rate and the lateral acceleration are both opposite in sign to the handwheel angle while "
            f"steering (correlations {c['yaw_rate']:.2f}, {c['lateral_acceleration']:.2f}); {axes}: most likely the "
            "handwheel channel is inverted (set channels.handwheel.invert: true); if the handwheel's sign is right, "
            "both responses are (set channels.yaw_rate.invert: true and channels.lateral_acceleration.invert: true)"))
    key = inverted[0]
    other = next(k for k in y if k != key)
    agree = _correlation(y[key], y[other])
    with_other = (f" and to the {words[other]} (correlation {agree:.2f})"
                  if agree is not None and agree < SIGN_CORRELATION_LIMIT else "")
    raise LogDataError(run.source, (
        f"the {words[key]} is opposite in sign to the handwheel angle while steering (correlation {c[key]:.2f})"
        f"{with_other}; {axes}: set channels.{key}.invert: true if the logger uses SAE axes for it (if instead the "
        f"handwheel is the inverted channel, set channels.handwheel.invert: true and channels.{other}.invert: true)"))
