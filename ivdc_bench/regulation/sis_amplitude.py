"""A from the slowly increasing steer (49 CFR 571.126 S7.6, S7.6.1): regression, threshold, final A.

Each SIS run gives the handwheel angle at 0.3 g of lateral acceleration, by the regulation's
linear regression (``sis_amplitude_regression``) or by the thesis's first crossing
(``sis_amplitude_threshold``); the final A is the mean of the runs' magnitudes rounded to
0.1 deg (``final_sis_amplitude``). SI units: rad, m/s^2, s.
"""

from dataclasses import dataclass

import numpy as np

from ivdc_bench.errors import DataError
from ivdc_bench.regulation.signal_processing import first_crossing, interp_at
from ivdc_bench.units import DEG, G

from .processing import (
    filter_channels,
    pre_steer,
    prepare_channels,
    roll_corrected,
    static_window,
    validate_channels,
    window_mean,
)
from .rules import (
    SIS_AMPLITUDE_RESOLUTION_DEG,
    SIS_MIN_REGRESSION_POINTS,
    SIS_REGRESSION_WINDOW_G,
    SIS_TARGET_G,
    plain_dict,
)


def _round_deg(x_rad, resolution_deg=SIS_AMPLITUDE_RESOLUTION_DEG):
    """Round an angle to the nearest ``resolution_deg`` degrees, halves away from zero [rad]."""
    d = float(x_rad) / DEG / resolution_deg
    return float(np.sign(d) * np.floor(abs(d) + 0.5 + 1e-9) * resolution_deg * DEG)



@dataclass(frozen=True)
class SisResult:
    """A from one SIS run (S7.6.1). SI units: rad, m/s^2, s.

    ``a_rad`` is signed by the steer direction (positive counter-clockwise) and, for the
    regression method, rounded to 0.1 deg; ``a_abs_rad`` is its magnitude; ``a_unrounded_rad`` the
    value before rounding. ``slope_rad_per_mps2`` and ``intercept_rad`` describe the fitted line
    handwheel = intercept + slope * lateral acceleration in the steer direction's frame (nan for
    the threshold method). ``t_target_s`` is the time the lateral acceleration reaches the target.
    """

    method: str
    a_rad: float
    a_abs_rad: float
    a_unrounded_rad: float
    direction: int
    target_mps2: float
    t_target_s: float
    slope_rad_per_mps2: float
    intercept_rad: float
    n_points: int
    window_low_mps2: float
    window_high_mps2: float
    zeroing_start_s: float
    zeroing_end_s: float
    notes: tuple = ()

    def to_dict(self):
        """Plain python scalars (SI) and a list of notes."""
        return plain_dict(self)


def _sis_channels(t_s, handwheel_rad, ay_mps2, fs_hz, roll_rad=None):
    notes = []
    t, (hw, ay, roll), fs = prepare_channels(
        t_s, [("handwheel_rad", handwheel_rad), ("ay_mps2", ay_mps2), ("roll_rad", roll_rad)], fs_hz, notes)
    return t, hw, roll_corrected(ay, roll, notes), fs, notes


def _fit_ramp(s_ay, s_hw, target_g, lo_g, hi_g):
    """Least-squares line ``handwheel = intercept + slope * ay`` over the fit window [g] of the
    ramp before ``s_ay`` first leaves it (steer direction's frame): ``(slope, intercept, n)``."""
    target, lo, hi = target_g * G, lo_g * G, hi_g * G
    if not np.any(s_ay >= target):
        raise DataError(
            f"lateral acceleration never reaches {target_g:g} g in the steer direction "
            f"(largest {np.max(s_ay) / G:.3f} g): A cannot be determined"
        )
    over = s_ay > hi
    i_exit = int(np.argmax(over)) if over.any() else s_ay.size
    sel = (s_ay[:i_exit] >= lo) & (s_ay[:i_exit] <= hi)
    n_pts = int(sel.sum())
    if n_pts < SIS_MIN_REGRESSION_POINTS:
        raise DataError(
            f"regression window {lo_g:g}-{hi_g:g} g holds {n_pts} samples before the lateral "
            f"acceleration leaves it; at least {SIS_MIN_REGRESSION_POINTS} are needed"
        )
    slope, intercept = np.polyfit(s_ay[:i_exit][sel], s_hw[:i_exit][sel], 1)
    return slope, intercept, n_pts


def sis_amplitude_regression(t_s, handwheel_rad, ay_mps2, fs_hz=None, window_g=SIS_REGRESSION_WINDOW_G,
                             target_g=SIS_TARGET_G, roll_rad=None):
    """A of one SIS run by linear regression (49 CFR 571.126 S7.6.1).

    Steps: resample to uniform if the time stamps are irregular (at ``fs_hz``, default 1/median
    interval); filter the handwheel angle at 10 Hz and the lateral acceleration at 6 Hz (12-pole
    phaseless Butterworth, S7.11.1, S7.11.3); zero both on their means over the static pre-steer
    window (the 1.0 s ending ``ZEROING_GUARD_S`` before the handwheel first leaves a
    ``PRE_STEER_BAND_RAD`` band around its initial value, the median of the first
    ``PRE_STEER_REFERENCE_S``); take the steer direction from the first large handwheel excursion;
    in that direction's frame, fit ``handwheel = intercept + slope * ay`` by least squares over the
    samples with ``window_g[0] * g <= ay <= window_g[1] * g``, using only the part of the ramp
    before ay first exceeds the window; evaluate the line at ``target_g`` and round to 0.1 deg
    (rounding done in degrees, result in rad).

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Time [s], strictly increasing.
    handwheel_rad : array_like, shape (n,)
        Handwheel angle [rad].
    ay_mps2 : array_like, shape (n,)
        Lateral acceleration at the CG [m/s^2] (roll corrected if measured; see ``roll_correct_ay``).
    fs_hz : float, optional
        Resampling rate for an irregular time base [Hz].
    window_g : (float, float)
        Fit window on the lateral acceleration magnitude [g] (default 0.1-0.375, our choice).
    target_g : float
        Lateral acceleration defining A [g] (0.3, S7.6.1).
    roll_rad : array_like, shape (n,), optional
        Roll angle [rad] (ISO 8855); when given the lateral acceleration is roll corrected
        (``roll_correct_ay``, S7.11.3) before filtering.

    Returns
    -------
    SisResult

    Raises
    ------
    DataError
        If the lateral acceleration never reaches ``target_g``, the window holds fewer than
        ``SIS_MIN_REGRESSION_POINTS`` samples, there is no static pre-steer data, or the
        sampling rate is below ``MIN_SAMPLE_RATE_HZ``.
    """
    lo_g, hi_g = (float(w) for w in window_g)
    if not 0.0 <= lo_g < hi_g:
        raise DataError(f"regression window must satisfy 0 <= low < high, got {window_g}")
    t, hw, ay, fs, notes = _sis_channels(t_s, handwheel_rad, ay_mps2, fs_hz, roll_rad)
    hw_f, _, ay_f = filter_channels(fs, hw, None, ay)
    _, i_dep, _, direction = pre_steer(t, hw_f)
    z0, z1 = static_window(t, i_dep, notes, "SIS zeroing")
    hw_z = hw_f - window_mean(t, hw_f, z0, z1)
    ay_z = ay_f - window_mean(t, ay_f, z0, z1)
    s_ay = direction * ay_z[i_dep:]
    s_hw = direction * hw_z[i_dep:]
    target = target_g * G
    lo, hi = lo_g * G, hi_g * G
    slope, intercept, n_pts = _fit_ramp(s_ay, s_hw, target_g, lo_g, hi_g)
    if not lo <= target <= hi:
        notes.append(f"target {target_g:g} g lies outside the fit window {lo_g:g}-{hi_g:g} g: extrapolated")
    a_unrounded = direction * float(intercept + slope * target)
    a_round = _round_deg(a_unrounded)
    t_target = first_crossing(t[i_dep:], s_ay, target)
    return SisResult(
        method="regression",
        a_rad=a_round,
        a_abs_rad=abs(a_round),
        a_unrounded_rad=a_unrounded,
        direction=direction,
        target_mps2=target,
        t_target_s=t_target,
        slope_rad_per_mps2=float(slope),
        intercept_rad=float(intercept),
        n_points=n_pts,
        window_low_mps2=lo,
        window_high_mps2=hi,
        zeroing_start_s=float(z0),
        zeroing_end_s=float(z1),
        notes=tuple(notes),
    )


def sis_amplitude_threshold(t_s, handwheel_rad, ay_mps2, target_g=SIS_TARGET_G):
    """A of one SIS run by the thesis's single-run method: handwheel angle at the first 0.3 g.

    The handwheel angle, interpolated linearly, at the first time |lateral acceleration| reaches
    ``target_g``; raw signals (no filtering, no zeroing, no rounding). The thesis reports
    A = 30.18 deg this way. It includes the vehicle's lag behind the ramp, which the regression
    method also keeps; it is not the regulation's method (S7.6.1), offered so the thesis's A can
    be reproduced.

    Parameters
    ----------
    t_s, handwheel_rad, ay_mps2 : array_like, shape (n,)
        Time [s], handwheel angle [rad], lateral acceleration [m/s^2].
    target_g : float
        Threshold [g].

    Returns
    -------
    SisResult
        ``method="threshold"``; fit fields nan, ``n_points`` 0, no zeroing range (nan).
    """
    notes = []
    t, (hw, ay) = validate_channels(t_s, [("handwheel_rad", handwheel_rad), ("ay_mps2", ay_mps2)])
    target = target_g * G
    t_c = first_crossing(t, np.abs(ay), target)
    if not np.isfinite(t_c):
        raise DataError(
            f"lateral acceleration never reaches {target_g:g} g (largest {np.max(np.abs(ay)) / G:.3f} g): "
            "A cannot be determined"
        )
    a = interp_at(t, hw, t_c)
    i_c = int(np.searchsorted(t, t_c))
    direction = 1 if ay[min(i_c, t.size - 1)] > 0.0 else -1
    if np.sign(a) != direction:
        notes.append("handwheel angle and lateral acceleration have opposite signs at the threshold")
    nan = float("nan")
    return SisResult(
        method="threshold",
        a_rad=float(a),
        a_abs_rad=abs(float(a)),
        a_unrounded_rad=float(a),
        direction=direction,
        target_mps2=target,
        t_target_s=t_c,
        slope_rad_per_mps2=nan,
        intercept_rad=nan,
        n_points=0,
        window_low_mps2=nan,
        window_high_mps2=nan,
        zeroing_start_s=nan,
        zeroing_end_s=nan,
        notes=tuple(notes),
    )


def final_sis_amplitude(a_values_rad):
    """Final A [rad]: mean of the runs' |A|, rounded to 0.1 deg (S7.6.1; six runs in the rule).

    Accepts angles [rad] or ``SisResult`` objects (their ``a_abs_rad`` is used).
    """
    vals = [v.a_abs_rad if isinstance(v, SisResult) else abs(float(v)) for v in a_values_rad]
    if not vals:
        raise DataError("no SIS results to average: A needs the SIS runs (six in S7.6.1)")
    return _round_deg(float(np.mean(vals)))

