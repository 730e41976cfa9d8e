"""FMVSS 126 (49 CFR 571.126) electronic stability control: run planning and judging.

GTR 8 and UN R13-H (Annex 9 / 21 of R13 for the ESC test) use the same numbers. The criteria
of both are in :data:`REGULATIONS` (``regulation="fmvss126"`` or ``"unece-r13h"``); they differ
only in the mass that selects the displacement limit: the GVWR in FMVSS 126 S5.2.3, the
vehicle's maximum mass in GTR 8 paragraph 5.2.3 / UN R13-H Annex 9.

The procedure in words
----------------------
1. Slowly Increasing Steer, SIS (S7.6): at 80 +/- 2 km/h the handwheel is turned at 13.5 deg/s
   until the lateral acceleration is about 0.5 g; three runs counter-clockwise, three clockwise.
   From each run the handwheel angle giving 0.3 g of steady-state lateral acceleration is found by
   linear regression and rounded to 0.1 deg (S7.6.1); the final quantity ``A`` is the mean of the
   six absolute values, rounded to 0.1 deg (``sis_amplitude_regression``,
   ``final_sis_amplitude``).
2. Sine with Dwell, SwD (S7.9): coasting from 80 +/- 2 km/h, a 0.7 Hz sine of handwheel angle
   with a 500 ms dwell at its second peak (``ivdc_bench.maneuvers.swd_handwheel``); two series,
   first steer counter-clockwise then clockwise (S7.9.2); amplitudes 1.5A, 2.0A, ... by 0.5A
   (S7.9.3) up to the greater of 6.5A and 270 deg, with the 300 deg cap (S7.9.4)
   (``swd_amplitude_series``).
3. Data processing (S7.11): 12-pole phaseless Butterworth low-pass, 10 Hz on the handwheel angle
   (S7.11.1), 6 Hz on yaw rate (S7.11.2) and lateral acceleration (S7.11.3, which also asks for
   roll and sensor-position correction); the handwheel rate is the derivative of the filtered
   angle after a 0.1 s running average (S7.11.4); every channel is zeroed on the mean of its
   "zeroing range", the 1.0 s before the first instant the handwheel rate exceeds 75 deg/s and
   stays above it for at least 200 ms (S7.11.5); BOS is the first instant the zeroed handwheel
   reaches 5 deg in the initial steer direction after the zeroing range (S7.11.6); COS is the
   instant it returns to zero at the end of the steer (S7.11.7); the yaw-rate peak is the first
   local peak produced by the steering reversal, and the yaw rates at COS + 1.000 s and
   COS + 1.750 s are interpolated (S7.11.8); the lateral displacement is the double integral of
   the zeroed lateral acceleration, velocity and displacement zeroed at BOS, at BOS + 1.07 s
   (S7.11.9) (``evaluate_swd``).
4. Criteria per SwD run (S5.2): yaw rate at COS + 1.00 s at most 35 % of the peak (S5.2.1), at
   COS + 1.75 s at most 20 % (S5.2.2); for runs of 5A or more, lateral displacement at BOS + 1.07 s
   at least 1.83 m for a GVWR of 3500 kg or less, 1.52 m above (S5.2.3). The vehicle passes when
   every run passes (``series_verdict``).

Gaps in the regulation's words, and what we decided
----------------------------------------------------
- Zeroing at small amplitudes. The 0.1 s-averaged handwheel rate of a 0.7 Hz sine stays above
  75 deg/s for less than 200 ms when the amplitude is below about 28 deg, so the literal S7.11.5.1
  rule finds no instant at the start of the steer; read literally it then lands in the middle of
  the steer (the steeper second lobe), and its "zeroing range" would hold steering. We apply the
  rule to the rate magnitude (clockwise series steer with a negative rate) and accept the instant
  only if it falls before the first handwheel peak; otherwise we fall back to the rule's intent,
  the static pre-steer data: the 1.0 s ending ``ZEROING_GUARD_S`` before the handwheel first
  leaves a ``PRE_STEER_BAND_RAD`` band around its initial value (the median of the first
  ``PRE_STEER_REFERENCE_S`` of the record), clipped to the start of the record. The run's notes
  say so. A zeroing range cut by the start of the record is used if it holds at least
  ``MIN_ZEROING_DATA_S`` (noted), otherwise the run cannot be evaluated (DataError).
- SIS zeroing (S7.11 speaks of "static pretest data") uses the same static pre-steer window.
- SIS regression window: the regulation says "linear regression" without a range; we fit the
  handwheel angle against lateral acceleration over 0.1-0.375 g (NHTSA's test-procedure practice;
  configurable), on the part of the ramp before the lateral acceleration first exceeds the
  window, and evaluate the line at 0.3 g.
- COS on a noisy record: the zero crossing is searched only after the handwheel has been on the
  opposite side beyond half the opposite lobe's amplitude, so noise near zero before or between
  the lobes cannot be taken for COS; the crossing is interpolated.
- BOS and COS on the filtered trace: the 10 Hz filter rounds the kinks at the start and the end
  of the steer, so on an ideal profile the filtered handwheel is back at zero about 15 ms after
  the commanded COS, and at large amplitudes reaches 5 deg a few ms before the commanded BOS.
  That is the regulation's processing (S7.11.6, S7.11.7 act on filtered data); we do not undo it.
- Yaw-rate peak: the first local maximum of the yaw rate of the sign opposite to the initial
  steer after the handwheel changes sign between the lobes, ignoring noise wiggles of less than
  ``YAW_PEAK_MIN_PROMINENCE_RAD_S`` prominence. A spinning car may have no local peak: then the
  largest yaw-rate magnitude after the reversal is used and the notes say so.
- Roll correction (S7.11.3): applied only when a roll channel exists (``roll_rad`` of
  ``evaluate_swd`` and ``sis_amplitude_regression``; ``roll_correct_ay``), on the raw samples
  before the 6 Hz filter; the simulated lateral acceleration is the true CG lateral acceleration
  and needs none. Sensor placement correction is the data source's job.
- Sampling rate: the regulation names the filters but no sampling rate. A record sampled below
  ``MIN_SAMPLE_RATE_HZ`` (five times the 10 Hz handwheel cutoff) is refused (DataError): the
  12-pole filter's transition band would reach the Nyquist frequency, and BOS, COS and the
  200 ms zeroing rule would rest on a handful of samples. Test-track loggers record at
  100-200 Hz.
- Lateral displacement: from a lateral-position channel when one is given (position relative to
  the initial straight path, difference from its value at BOS), else by the S7.11.9 double
  integration.
- Responsiveness applies to runs with amplitude >= 5A within a relative tolerance of
  ``RESPONSIVENESS_AMPLITUDE_RTOL`` (5A is on the 0.5A grid, and float arithmetic must not drop
  it). The regulation's GVWR is passed as ``vehicle_mass_kg``; when it is not given the light
  vehicle limit of 1.83 m is used and noted.
- Spin-out: a heading change of more than 90 deg after BOS (NHTSA's research definition, not a
  criterion of the standard) is only noted.
"""

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.signal import find_peaks

from ivdc_bench.errors import DataError
from ivdc_bench.signal_processing import (
    butterworth_zero_phase,
    double_integrate,
    first_crossing,
    interp_at,
    is_uniform,
    resample_uniform,
    running_average,
    sample_rate,
)
from ivdc_bench.units import DEG, G, KPH

# --- S7.6 Slowly Increasing Steer -----------------------------------------------------------
#: SIS test speed [m/s] (S7.6: 80 km/h).
SIS_SPEED_MPS = 80.0 * KPH
#: SIS speed tolerance [m/s] (S7.6: +/- 2 km/h).
SIS_SPEED_TOLERANCE_MPS = 2.0 * KPH
#: SIS handwheel rate [rad/s] (S7.6: 13.5 deg/s).
SIS_STEER_RATE_RAD_S = 13.5 * DEG
#: Lateral acceleration at which the SIS ramp may end [m/s^2] (S7.6: approximately 0.5 g).
SIS_END_LATERAL_ACCEL_MPS2 = 0.5 * G
#: SIS runs per steer direction (S7.6: three repetitions per series).
SIS_RUNS_PER_DIRECTION = 3
#: Lateral acceleration defining A [g] (S7.6.1: 0.3 g).
SIS_TARGET_G = 0.3
#: Default regression window on |lateral acceleration| [g] (our default, NHTSA practice).
SIS_REGRESSION_WINDOW_G = (0.1, 0.375)
#: Resolution of each run's A and of the final A [rad] (S7.6.1: nearest 0.1 deg).
SIS_AMPLITUDE_RESOLUTION_DEG = 0.1
#: Fewest samples accepted in the regression window (our choice).
SIS_MIN_REGRESSION_POINTS = 10

# --- S7.9 Sine with Dwell ------------------------------------------------------------------
#: SwD entry speed [m/s] (S7.9.1: coasting from 80 km/h).
SWD_SPEED_MPS = 80.0 * KPH
#: SwD entry speed tolerance [m/s] (S7.9.1: +/- 2 km/h).
SWD_SPEED_TOLERANCE_MPS = 2.0 * KPH
#: SwD sine frequency [Hz] (S7.9.1).
SWD_FREQUENCY_HZ = 0.7
#: SwD dwell at the second peak [s] (S7.9.1: 500 ms).
SWD_DWELL_S = 0.5
#: Initial steer directions of the two series (S7.9.2: counter-clockwise, then clockwise).
SWD_SERIES_DIRECTIONS = (+1, -1)
#: Amplitude of the first run of a series, in units of A (S7.9.3).
SWD_FIRST_AMPLITUDE_FACTOR = 1.5
#: Amplitude increment between runs, in units of A (S7.9.3).
SWD_AMPLITUDE_STEP_FACTOR = 0.5
#: Final amplitude, in units of A, unless 270 deg is greater (S7.9.4).
SWD_FINAL_AMPLITUDE_FACTOR = 6.5
#: Smallest final amplitude [rad] (S7.9.4: 270 deg).
SWD_FINAL_AMPLITUDE_MIN_RAD = 270.0 * DEG
#: Amplitude cap [rad] (S7.9.4: 300 deg).
SWD_AMPLITUDE_CAP_RAD = 300.0 * DEG

# --- S5.2 Performance criteria --------------------------------------------------------------
#: Delay after COS of the first yaw-rate check [s] (S5.2.1).
YAW_RATIO_1_DELAY_S = 1.0
#: Largest yaw rate at COS + 1.00 s, as a fraction of the peak (S5.2.1: 35 percent).
YAW_RATIO_1_LIMIT = 0.35
#: Delay after COS of the second yaw-rate check [s] (S5.2.2).
YAW_RATIO_175_DELAY_S = 1.75
#: Largest yaw rate at COS + 1.75 s, as a fraction of the peak (S5.2.2: 20 percent).
YAW_RATIO_175_LIMIT = 0.20
#: Time after BOS of the lateral displacement check [s] (S5.2.3).
LATERAL_DISPLACEMENT_TIME_S = 1.07
#: Smallest lateral displacement, GVWR <= 3500 kg [m] (S5.2.3: 1.83 m / 6 ft).
LATERAL_DISPLACEMENT_LIMIT_LIGHT_M = 1.83
#: Smallest lateral displacement, GVWR > 3500 kg [m] (S5.2.3: 1.52 m / 5 ft).
LATERAL_DISPLACEMENT_LIMIT_HEAVY_M = 1.52
#: GVWR separating the two displacement limits [kg] (S5.2.3: 3500 kg).
GVWR_LIMIT_KG = 3500.0

# --- UN R13-H Annex 9 / GTR No. 8 performance requirements ----------------------------------
# GTR No. 8 (ECE/TRANS/180/Add.8, 2008) paragraph 5.2 and UN R13-H Annex 9 (whose ESC provisions
# were transferred to UN R140, paragraph 5.2, in 2017) use the same criteria as FMVSS 126 S5.2;
# the displacement limit is selected by the vehicle's maximum mass instead of its GVWR.
#: Largest yaw rate at COS + 1.00 s, fraction of the first peak (GTR 8 5.2.1 / R13-H Annex 9: 35 per cent).
UNECE_YAW_RATIO_1_LIMIT = 0.35
#: Largest yaw rate at COS + 1.75 s, fraction of the first peak (GTR 8 5.2.2 / R13-H Annex 9: 20 per cent).
UNECE_YAW_RATIO_175_LIMIT = 0.20
#: Smallest lateral displacement at BOS + 1.07 s, maximum mass <= 3500 kg [m] (GTR 8 5.2.3 / R13-H Annex 9).
UNECE_LATERAL_DISPLACEMENT_LIMIT_LIGHT_M = 1.83
#: Smallest lateral displacement at BOS + 1.07 s, maximum mass > 3500 kg [m] (GTR 8 5.2.3 / R13-H Annex 9).
UNECE_LATERAL_DISPLACEMENT_LIMIT_HEAVY_M = 1.52
#: Maximum mass separating the two displacement limits [kg] (GTR 8 5.2.3 / R13-H Annex 9: 3,500 kg).
UNECE_MAXIMUM_MASS_LIMIT_KG = 3500.0
#: Smallest amplitude, in units of A, of the runs judged for responsiveness (S5.2.3: 5A).
RESPONSIVENESS_MIN_AMPLITUDE_FACTOR = 5.0
#: Relative tolerance of the 5A comparison (our choice: 5A is on the 0.5A grid).
RESPONSIVENESS_AMPLITUDE_RTOL = 1e-9

# --- S7.11 Data processing ------------------------------------------------------------------
#: Poles of the phaseless Butterworth filters (S7.11.1-S7.11.3: 12-pole phaseless).
FILTER_POLES = 12
#: Handwheel-angle filter cutoff [Hz] (S7.11.1).
HANDWHEEL_CUTOFF_HZ = 10.0
#: Yaw-rate filter cutoff [Hz] (S7.11.2).
YAW_RATE_CUTOFF_HZ = 6.0
#: Lateral-acceleration filter cutoff [Hz] (S7.11.3).
LATERAL_ACCEL_CUTOFF_HZ = 6.0
#: Running-average window of the handwheel rate [s] (S7.11.4: 0.1 s).
HANDWHEEL_RATE_AVERAGE_S = 0.1
#: Handwheel rate marking the end of the zeroing range [rad/s] (S7.11.5.1: 75 deg/s).
ZEROING_RATE_THRESHOLD_RAD_S = 75.0 * DEG
#: Time the handwheel rate must stay above the threshold [s] (S7.11.5.1: 200 ms).
ZEROING_RATE_MIN_DURATION_S = 0.2
#: Length of the zeroing range [s] (S7.11.5.2: 1.0 s).
ZEROING_RANGE_S = 1.0
#: Handwheel angle defining the beginning of steer [rad] (S7.11.6: 5 deg).
BOS_HANDWHEEL_RAD = 5.0 * DEG
#: Lowest sampling rate accepted by the S7.11 processing [Hz] (our choice: 5 x the 10 Hz cutoff).
MIN_SAMPLE_RATE_HZ = 50.0

# --- Our choices for the gaps (see module docstring) ----------------------------------------
#: Band around the initial handwheel angle whose exit marks the start of steering [rad].
PRE_STEER_BAND_RAD = 1.0 * DEG
#: Start of the record whose median handwheel angle is the initial value [s].
PRE_STEER_REFERENCE_S = 0.25
#: Gap between the end of the static pre-steer window and the exit from the band [s].
ZEROING_GUARD_S = 0.1
#: Fewest seconds of zeroing data accepted when the record starts late [s].
MIN_ZEROING_DATA_S = 0.5
#: Smallest prominence of a yaw-rate local peak (rejects noise wiggles) [rad/s].
YAW_PEAK_MIN_PROMINENCE_RAD_S = 0.5 * DEG
#: Heading change after BOS that NHTSA's research calls a spin-out [rad] (90 deg; noted only).
SPINOUT_HEADING_CHANGE_RAD = 90.0 * DEG


def _round_deg(x_rad, resolution_deg=SIS_AMPLITUDE_RESOLUTION_DEG):
    """Round an angle to the nearest ``resolution_deg`` degrees, halves away from zero [rad]."""
    d = float(x_rad) / DEG / resolution_deg
    return float(np.sign(d) * np.floor(abs(d) + 0.5 + 1e-9) * resolution_deg * DEG)


def _plain(v):
    """numpy scalars to python scalars, tuples to lists (for ``to_dict``)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v)
    if isinstance(v, tuple):
        return [_plain(e) for e in v]
    return v


def _as_dict(obj):
    return {f.name: _plain(getattr(obj, f.name)) for f in fields(obj)}


# --- regulations ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Regulation:
    """The S5.2 criteria of one regulation: limits, the mass that splits the displacement limit.

    ``mass_basis`` names that mass ("GVWR" or "maximum mass"); ``paragraphs`` maps each
    criterion (``ratio_1``, ``ratio_175``, ``responsiveness``) to the paragraph stating it.
    """

    key: str
    title: str
    yaw_ratio_1_limit: float
    yaw_ratio_175_limit: float
    displacement_limit_light_m: float
    displacement_limit_heavy_m: float
    mass_limit_kg: float
    mass_basis: str
    paragraphs: tuple

    def displacement_limit_m(self, vehicle_mass_kg):
        """The displacement limit for a vehicle of ``vehicle_mass_kg`` (None: the light limit)."""
        if vehicle_mass_kg is None or float(vehicle_mass_kg) <= self.mass_limit_kg:
            return self.displacement_limit_light_m
        return self.displacement_limit_heavy_m

    def paragraph(self, criterion):
        return dict(self.paragraphs)[criterion]

    def to_dict(self):
        d = _as_dict(self)
        d["paragraphs"] = dict(self.paragraphs)
        return d


#: The regulations the evaluator judges by, keyed as in the config's ``regulation``.
REGULATIONS = {
    "fmvss126": Regulation(
        key="fmvss126", title="FMVSS 126 (49 CFR 571.126)",
        yaw_ratio_1_limit=YAW_RATIO_1_LIMIT, yaw_ratio_175_limit=YAW_RATIO_175_LIMIT,
        displacement_limit_light_m=LATERAL_DISPLACEMENT_LIMIT_LIGHT_M,
        displacement_limit_heavy_m=LATERAL_DISPLACEMENT_LIMIT_HEAVY_M,
        mass_limit_kg=GVWR_LIMIT_KG, mass_basis="GVWR",
        paragraphs=(("ratio_1", "S5.2.1"), ("ratio_175", "S5.2.2"), ("responsiveness", "S5.2.3"))),
    "unece-r13h": Regulation(
        key="unece-r13h", title="UN R13-H Annex 9 / GTR No. 8",
        yaw_ratio_1_limit=UNECE_YAW_RATIO_1_LIMIT, yaw_ratio_175_limit=UNECE_YAW_RATIO_175_LIMIT,
        displacement_limit_light_m=UNECE_LATERAL_DISPLACEMENT_LIMIT_LIGHT_M,
        displacement_limit_heavy_m=UNECE_LATERAL_DISPLACEMENT_LIMIT_HEAVY_M,
        mass_limit_kg=UNECE_MAXIMUM_MASS_LIMIT_KG, mass_basis="maximum mass",
        paragraphs=(("ratio_1", "GTR 8 5.2.1 / R13-H Annex 9"), ("ratio_175", "GTR 8 5.2.2 / R13-H Annex 9"),
                    ("responsiveness", "GTR 8 5.2.3 / R13-H Annex 9"))),
}


def regulation_rules(regulation="fmvss126"):
    """The :class:`Regulation` named ``regulation`` (a key of ``REGULATIONS``, or a Regulation)."""
    if isinstance(regulation, Regulation):
        return regulation
    try:
        return REGULATIONS[regulation]
    except KeyError:
        raise DataError(f"unknown regulation {regulation!r}: one of {', '.join(REGULATIONS)}") from None


# --- amplitude planning --------------------------------------------------------------------
def swd_amplitude_series(a_rad):
    """Handwheel amplitudes of one SwD series [rad] (49 CFR 571.126 S7.9.3, S7.9.4).

    1.5A, 2.0A, ... in increments of 0.5A, none greater than the final run. The final amplitude
    is 6.5A or 270 deg, whichever is greater, provided 6.5A <= 300 deg; if any 0.5A step up to
    6.5A exceeds 300 deg (i.e. 6.5A > 300 deg), the final run is 300 deg. The final amplitude is
    always the last element, appended when the 0.5A grid does not land on it.

    Examples (degrees)::

        A = 30.18: 45.27, 60.36, ..., 256.53 (8.5A), 270          (6.5A = 196.2 < 270)
        A = 40:    60, 80, ..., 260 (6.5A), 270
        A = 20:    30, 40, ..., 270 (13.5A = 270 lands on the final amplitude)
        A = 50:    75, 100, ..., 300 (6.5A = 325 > 300: last run 300)

    Parameters
    ----------
    a_rad : float
        The SIS quantity A [rad], > 0.

    Returns
    -------
    numpy.ndarray
        Amplitudes [rad], increasing.
    """
    a = float(a_rad)
    if not np.isfinite(a) or a <= 0.0:
        raise DataError(f"A must be a positive angle, got {a_rad!r} rad")
    six_five = SWD_FINAL_AMPLITUDE_FACTOR * a
    if six_five > SWD_AMPLITUDE_CAP_RAD:
        final = SWD_AMPLITUDE_CAP_RAD
    else:
        final = max(six_five, SWD_FINAL_AMPLITUDE_MIN_RAD)
    tol = 1e-9 * final
    n_max = int(np.floor((final + tol - SWD_FIRST_AMPLITUDE_FACTOR * a) / (SWD_AMPLITUDE_STEP_FACTOR * a)))
    k = SWD_FIRST_AMPLITUDE_FACTOR + SWD_AMPLITUDE_STEP_FACTOR * np.arange(max(n_max + 1, 0))
    amps = k * a
    amps = amps[amps <= final + tol]
    if amps.size and abs(amps[-1] - final) <= tol:
        amps[-1] = final
    else:
        amps = np.append(amps, final)
    return amps


# --- results -------------------------------------------------------------------------------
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
        return _as_dict(self)


@dataclass(frozen=True)
class SwdEvaluation:
    """S7.11 processing and S5.2 criteria of one SwD run. SI units: rad, rad/s, m, s.

    ``direction`` is the initial steer direction (+1 counter-clockwise). ``peak_yaw_rate_rad_s``
    is signed (opposite to ``direction`` for a normal run); ``ratio_1`` and ``ratio_175`` are the
    signed fractions r(COS+1.00)/r_peak and r(COS+1.75)/r_peak (positive while the car still
    turns in the peak's direction). ``lateral_displacement_m`` is positive in the initial steer
    direction. ``pass_responsiveness`` is None when the criterion does not apply (amplitude < 5A).
    ``t_reversal_s`` is the handwheel sign change between the lobes; ``zeroing_start_s`` /
    ``zeroing_end_s`` the zeroing range used, ``zeroing_fallback`` True when it is the static
    pre-steer window rather than the literal S7.11.5 range.
    """

    amplitude_rad: float
    direction: int
    bos_s: float
    cos_s: float
    t_peak_s: float
    peak_yaw_rate_rad_s: float
    yaw_rate_cos_1_rad_s: float
    yaw_rate_cos_175_rad_s: float
    ratio_1: float
    ratio_175: float
    lateral_displacement_m: float
    responsiveness_applies: bool
    displacement_limit_m: float
    pass_ratio_1: bool
    pass_ratio_175: bool
    pass_responsiveness: object
    passed: bool
    t_reversal_s: float
    zeroing_start_s: float
    zeroing_end_s: float
    zeroing_fallback: bool
    notes: tuple = ()
    regulation: str = "fmvss126"

    def to_dict(self):
        """Plain python scalars (SI), None for a criterion that does not apply, list of notes."""
        return _as_dict(self)


# --- shared processing ---------------------------------------------------------------------
def _validate(t_s, channels):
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


def _prepare(t_s, channels, fs_hz, notes):
    """Validate the channels and resample them to a uniform time base if needed.

    Returns (t, list of arrays or None, sample rate [Hz]).
    """
    t, arrays = _validate(t_s, channels)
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
    """Raise DataError if ``fs_hz`` is below ``MIN_SAMPLE_RATE_HZ`` (module docstring)."""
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


def _roll_corrected(ay, roll, notes):
    if roll is None:
        return ay
    notes.append("lateral acceleration corrected for body roll with the roll channel (S7.11.3)")
    return roll_correct_ay(ay, roll)


def processed_signals(t_s, handwheel_rad, yaw_rate_rad_s=None, ay_mps2=None, *, zeroing_s, roll_rad=None,
                      fs_hz=None):
    """The channels as the evaluator judged them: uniform time, roll corrected, filtered, zeroed.

    The same steps as ``evaluate_swd`` / ``sis_amplitude_regression`` (resampling if irregular,
    roll correction when ``roll_rad`` is given, the S7.11 filters), each channel then zeroed on
    its mean over ``zeroing_s = (start, end)`` [s] (the run's zeroing range). For plots and
    exported time series.

    Returns
    -------
    dict
        ``time_s``, ``handwheel_rad`` and, when given, ``yaw_rate_rad_s`` and ``ay_mps2``.
    """
    notes = []
    t, (hw, r, ay, roll), fs = _prepare(
        t_s, [("handwheel_rad", handwheel_rad), ("yaw_rate_rad_s", yaw_rate_rad_s), ("ay_mps2", ay_mps2),
              ("roll_rad", roll_rad)], fs_hz, notes)
    if ay is not None:
        ay = _roll_corrected(ay, roll, notes)
    hw_f, r_f, ay_f = filter_channels(fs, hw, r, ay)
    z0, z1 = (float(v) for v in zeroing_s)
    out = {"time_s": t}
    for name, x in (("handwheel_rad", hw_f), ("yaw_rate_rad_s", r_f), ("ay_mps2", ay_f)):
        if x is not None:
            out[name] = x - _window_mean(t, x, z0, z1)
    return out


def _pre_steer(t, hw_f):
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


def _static_window(t, i_dep, notes, what):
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


def _window_mean(t, x, start, end):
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


# --- SIS -----------------------------------------------------------------------------------
def _sis_prepare(t_s, handwheel_rad, ay_mps2, fs_hz, roll_rad=None):
    notes = []
    t, (hw, ay, roll), fs = _prepare(
        t_s, [("handwheel_rad", handwheel_rad), ("ay_mps2", ay_mps2), ("roll_rad", roll_rad)], fs_hz, notes)
    return t, hw, _roll_corrected(ay, roll, notes), fs, notes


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
    t, hw, ay, fs, notes = _sis_prepare(t_s, handwheel_rad, ay_mps2, fs_hz, roll_rad)
    hw_f, _, ay_f = filter_channels(fs, hw, None, ay)
    _, i_dep, _, direction = _pre_steer(t, hw_f)
    z0, z1 = _static_window(t, i_dep, notes, "SIS zeroing")
    hw_z = hw_f - _window_mean(t, hw_f, z0, z1)
    ay_z = ay_f - _window_mean(t, ay_f, z0, z1)
    s_ay = direction * ay_z[i_dep:]
    s_hw = direction * hw_z[i_dep:]
    target = target_g * G
    lo, hi = lo_g * G, hi_g * G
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
    t, (hw, ay) = _validate(t_s, [("handwheel_rad", handwheel_rad), ("ay_mps2", ay_mps2)])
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


# --- SwD -----------------------------------------------------------------------------------
def evaluate_swd(t_s, handwheel_rad, yaw_rate_rad_s, ay_mps2, *, a_rad, amplitude_rad,
                 lateral_position_m=None, vehicle_mass_kg=None, direction=None, fs_hz=None,
                 roll_rad=None, regulation="fmvss126"):
    """S7.11 processing and S5.2 criteria of one Sine-with-Dwell run, on plain signals.

    Works on any time series (simulated or measured); it never reads plant state.

    Steps:

    1. Resample to a uniform time base if the stamps are irregular (``fs_hz``, default
       1/median interval; a uniform record keeps its own rate); refuse a rate below
       ``MIN_SAMPLE_RATE_HZ``. Roll-correct the lateral acceleration when ``roll_rad`` is given.
    2. Filter: handwheel 10 Hz, yaw rate and lateral acceleration 6 Hz, 12-pole phaseless
       Butterworth (S7.11.1-S7.11.3).
    3. Zeroing range (S7.11.4, S7.11.5): handwheel rate = derivative of the filtered angle,
       0.1 s centred running average; the first instant its magnitude exceeds 75 deg/s and stays
       above for 200 ms, accepted if it precedes the first handwheel peak; the range is the 1.0 s
       before it. Otherwise (small amplitudes) the static pre-steer window is used and a note
       says so (module docstring). Each channel's mean over the range is subtracted.
    4. Initial steer direction: the sign of the first handwheel excursion beyond half the largest
       one (or ``direction``; a disagreement is noted).
    5. BOS (S7.11.6): first time after the zeroing range the zeroed handwheel reaches 5 deg in the
       initial direction (interpolated). Reversal: the handwheel's sign change after the first
       lobe. COS (S7.11.7): the first return to zero after the handwheel has been beyond half
       the opposite lobe's amplitude (interpolated).
    6. Peak (S7.11.8): first local peak of the yaw rate of the sign opposite to the initial steer
       after the reversal (prominence >= ``YAW_PEAK_MIN_PROMINENCE_RAD_S``); without one (a spin),
       the largest yaw-rate magnitude after the reversal, noted. Yaw rates at COS + 1.00 s and
       COS + 1.75 s interpolated; ratios r(T) / r_peak (signed).
    7. Lateral displacement at BOS + 1.07 s (S7.11.9, S5.2.3): from ``lateral_position_m`` (its
       change since BOS) if given, else the double integral of the zeroed, filtered lateral
       acceleration from BOS; positive in the initial steer direction. Judged only when
       ``amplitude_rad >= 5 a_rad`` (relative tolerance 1e-9): >= 1.83 m for
       ``vehicle_mass_kg <= 3500`` (or not given), else >= 1.52 m. The limits are those of
       ``regulation`` (``REGULATIONS``; FMVSS 126 and UN R13-H / GTR 8 share the numbers).

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Time [s], strictly increasing.
    handwheel_rad : array_like, shape (n,)
        Handwheel angle [rad], positive counter-clockwise.
    yaw_rate_rad_s : array_like, shape (n,)
        Yaw rate [rad/s], positive left.
    ay_mps2 : array_like, shape (n,)
        CG lateral acceleration [m/s^2], positive left, roll corrected if measured.
    a_rad : float
        The SIS quantity A [rad].
    amplitude_rad : float
        Commanded amplitude of this run [rad].
    lateral_position_m : array_like, shape (n,), optional
        CG lateral position relative to the initial straight path [m], positive left.
    vehicle_mass_kg : float, optional
        The vehicle's GVWR (FMVSS 126) or maximum mass (UN R13-H / GTR 8) [kg], selecting the
        displacement limit.
    direction : {+1, -1}, optional
        Initial steer direction; detected from the handwheel when None.
    fs_hz : float, optional
        Resampling rate for irregular time stamps [Hz].
    roll_rad : array_like, shape (n,), optional
        Roll angle [rad] (ISO 8855); when given, ``ay_mps2`` is a body-fixed accelerometer's
        reading and is roll corrected (``roll_correct_ay``, S7.11.3) before filtering.
    regulation : str or Regulation
        ``"fmvss126"`` (default) or ``"unece-r13h"``: the thresholds judged against.

    Returns
    -------
    SwdEvaluation

    Raises
    ------
    DataError
        If the record is too short (for COS + 1.75 s or for the zeroing data), a channel is
        missing or malformed, or the handwheel trace has no recognisable sine with dwell.
    """
    notes = []
    rules = regulation_rules(regulation)
    if direction is not None and direction not in (1, -1):
        raise DataError(f"direction must be +1, -1 or None, got {direction!r}")
    a_rad = float(a_rad)
    if not np.isfinite(a_rad) or a_rad <= 0.0:
        raise DataError(f"A must be a positive angle, got {a_rad!r} rad")
    t, (hw, r, ay, y_pos, roll), fs = _prepare(
        t_s,
        [("handwheel_rad", handwheel_rad), ("yaw_rate_rad_s", yaw_rate_rad_s), ("ay_mps2", ay_mps2),
         ("lateral_position_m", lateral_position_m), ("roll_rad", roll_rad)],
        fs_hz,
        notes,
    )
    ay = _roll_corrected(ay, roll, notes)
    hw_f, r_f, ay_f = filter_channels(fs, hw, r, ay)

    # Initial direction and start of steering (on the filtered, not yet zeroed handwheel).
    ref, i_dep, i_big, detected = _pre_steer(t, hw_f)
    if direction is None:
        direction = detected
    elif direction != detected:
        notes.append(
            f"given initial steer direction {direction:+d} disagrees with the handwheel trace ({detected:+d}); "
            "the given one is used"
        )
    # First handwheel peak: the top of the first lobe in the initial direction (searched from
    # the first large excursion, so the filter's ringing just before the steer cannot end it).
    lobe = direction * (hw_f - ref)
    i_lobe = i_big if lobe[i_big] > 0.0 else i_dep + int(np.argmax(lobe[i_dep:] > PRE_STEER_BAND_RAD))
    back = np.flatnonzero(lobe[i_lobe:] < 0.0)
    i_back = i_lobe + int(back[0]) if back.size else t.size
    t_first_peak = float(t[i_lobe + int(np.argmax(lobe[i_lobe:i_back]))])

    # Zeroing range (S7.11.4, S7.11.5), with our fallback.
    rate = running_average(np.gradient(hw_f, t), fs, HANDWHEEL_RATE_AVERAGE_S, centered=True)
    t_inst = _literal_zeroing_instant(t, rate)
    fallback = not (np.isfinite(t_inst) and t_inst <= t_first_peak)
    if not fallback:
        z1 = t_inst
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
    else:
        z0, z1 = _static_window(t, i_dep, notes, "SwD zeroing")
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
    hw_z = hw_f - _window_mean(t, hw_f, z0, z1)
    r_z = r_f - _window_mean(t, r_f, z0, z1)
    ay_z = ay_f - _window_mean(t, ay_f, z0, z1)

    # BOS (S7.11.6), reversal, COS (S7.11.7).
    s_hw = direction * hw_z
    i_z1 = int(np.searchsorted(t, z1))
    bos = first_crossing(t, s_hw, BOS_HANDWHEEL_RAD, start_index=i_z1, direction=+1)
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
    t1 = cos + YAW_RATIO_1_DELAY_S
    t175 = cos + YAW_RATIO_175_DELAY_S
    if t175 > t[-1] + 1e-9:
        raise DataError(
            f"record too short: it ends at {t[-1]:.3f} s, before COS + {YAW_RATIO_175_DELAY_S:g} s = "
            f"{t175:.3f} s (S5.2.2)"
        )

    # Yaw-rate peak (S7.11.8) and ratios (S5.2.1, S5.2.2).
    s_r = -direction * r_z[i_rev:]
    peaks, _ = find_peaks(s_r, height=0.0, prominence=YAW_PEAK_MIN_PROMINENCE_RAD_S)
    if peaks.size:
        i_pk = i_rev + int(peaks[0])
    else:
        i_pk = i_rev + int(np.argmax(np.abs(r_z[i_rev:])))
        notes.append(
            "the yaw rate has no local peak after the steering reversal (spinning?): its extreme "
            f"value after the reversal, at {t[i_pk]:.3f} s, is taken as the peak"
        )
    r_peak = float(r_z[i_pk])
    r1 = interp_at(t, r_z, t1)
    r175 = interp_at(t, r_z, t175)
    ratio_1 = r1 / r_peak
    ratio_175 = r175 / r_peak

    # Spin-out note (NHTSA research definition, not a criterion).
    heading = cumulative_trapezoid(r_z, t, initial=0.0)
    heading -= interp_at(t, heading, bos)
    if np.max(np.abs(heading[i_bos:])) > SPINOUT_HEADING_CHANGE_RAD:
        notes.append(
            f"heading change after BOS exceeds {SPINOUT_HEADING_CHANGE_RAD / DEG:g} deg "
            "(spin-out in NHTSA's research definition)"
        )

    # Lateral displacement (S7.11.9, S5.2.3).
    t_disp = bos + LATERAL_DISPLACEMENT_TIME_S
    if y_pos is not None:
        disp = direction * (interp_at(t, y_pos, t_disp) - interp_at(t, y_pos, bos))
        notes.append("lateral displacement from the lateral-position channel")
    else:
        disp = direction * interp_at(t, double_integrate(t, ay_z, bos), t_disp)
    amplitude = abs(float(amplitude_rad))
    applies = bool(amplitude >= RESPONSIVENESS_MIN_AMPLITUDE_FACTOR * a_rad * (1.0 - RESPONSIVENESS_AMPLITUDE_RTOL))
    limit = rules.displacement_limit_m(vehicle_mass_kg)
    if vehicle_mass_kg is None and applies:
        notes.append(
            f"{rules.mass_basis} not given: the {limit:g} m displacement limit ({rules.mass_basis} <= "
            f"{rules.mass_limit_kg:g} kg) is used"
        )
    pass_1 = bool(ratio_1 <= rules.yaw_ratio_1_limit)
    pass_175 = bool(ratio_175 <= rules.yaw_ratio_175_limit)
    pass_resp = bool(disp >= limit) if applies else None
    passed = pass_1 and pass_175 and pass_resp is not False
    return SwdEvaluation(
        amplitude_rad=amplitude,
        direction=int(direction),
        bos_s=float(bos),
        cos_s=float(cos),
        t_peak_s=float(t[i_pk]),
        peak_yaw_rate_rad_s=r_peak,
        yaw_rate_cos_1_rad_s=float(r1),
        yaw_rate_cos_175_rad_s=float(r175),
        ratio_1=float(ratio_1),
        ratio_175=float(ratio_175),
        lateral_displacement_m=float(disp),
        responsiveness_applies=applies,
        displacement_limit_m=float(limit),
        pass_ratio_1=pass_1,
        pass_ratio_175=pass_175,
        pass_responsiveness=pass_resp,
        passed=bool(passed),
        t_reversal_s=float(t_rev),
        zeroing_start_s=float(z0),
        zeroing_end_s=float(z1),
        zeroing_fallback=bool(fallback),
        notes=tuple(notes),
        regulation=rules.key,
    )


def series_verdict(evaluations):
    """Verdict over SwD runs (S5.2): passed when every run passes.

    Parameters
    ----------
    evaluations : iterable of SwdEvaluation or mapping
        The runs in test order (both series); mappings as written by ``SwdEvaluation.to_dict``
        are accepted, so a verdict can be rebuilt from results on disk.

    Returns
    -------
    dict
        ``passed`` (bool), ``n_runs``, ``n_passed``, ``n_failed``, ``n_failed_ratio_1``,
        ``n_failed_ratio_175``, ``n_responsiveness_applied``, ``n_failed_responsiveness`` (ints),
        ``first_failing_run`` (index into ``evaluations`` or None), and that run's
        ``first_failing_amplitude_rad`` and ``first_failing_direction`` (None when all pass).
    """
    runs = list(evaluations)
    if not runs:
        raise DataError("no SwD runs to judge: a series without runs has no verdict")

    def get(e, k):
        return e[k] if isinstance(e, Mapping) else getattr(e, k)

    first = next((i for i, e in enumerate(runs) if not get(e, "passed")), None)
    n_pass = sum(bool(get(e, "passed")) for e in runs)
    return {
        "passed": first is None,
        "n_runs": len(runs),
        "n_passed": n_pass,
        "n_failed": len(runs) - n_pass,
        "n_failed_ratio_1": sum(not get(e, "pass_ratio_1") for e in runs),
        "n_failed_ratio_175": sum(not get(e, "pass_ratio_175") for e in runs),
        "n_responsiveness_applied": sum(bool(get(e, "responsiveness_applies")) for e in runs),
        "n_failed_responsiveness": sum(get(e, "pass_responsiveness") is False for e in runs),
        "first_failing_run": first,
        "first_failing_amplitude_rad": None if first is None else float(get(runs[first], "amplitude_rad")),
        "first_failing_direction": None if first is None else int(get(runs[first], "direction")),
    }
