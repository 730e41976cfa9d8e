"""FMVSS 126 / UN R140 (GTR 8) rules: every number of the regulation, the criteria records, the series.

This module is the only place the regulation's numbers are stated; each says its paragraph.
Everything else (the processing, the evaluators, the config schema, the report) imports them.
SI units inside: rad, rad/s, m, m/s, m/s^2, s, kg; the ``_G`` and ``_DEG`` names say where a
quantity is kept in the regulation's own unit (g, deg) because the regulation states it so.
"""

from dataclasses import dataclass, fields

import numpy as np

from ivdc_bench.errors import DataError
from ivdc_bench.units import DEG, KPH, G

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

# --- UN R140 / GTR No. 8 performance requirements -------------------------------------------
# UN Regulation No. 140 (electronic stability control systems, 00 series, in force 31 January
# 2017, adopted from ECE/TRANS/WP.29/2016/62) holds the ESC provisions extracted from UN R13-H
# (formerly its Annex 9); GTR No. 8 (ECE/TRANS/180/Add.8, 2008) states the same test: section 5
# performance requirements, section 6 test conditions, section 7 test procedure (both confirmed
# with the search tool: globalautoregs.com, UN R140 texts; the GTR 8 table of contents). The
# criteria are FMVSS 126 S5.2's; the displacement limit is selected by the vehicle's maximum mass
# instead of its GVWR. The sub-paragraph numbers "5.2.1" to "5.2.3" below follow GTR 8's
# section 5 and FMVSS 126 S5.2; they were NOT confirmed with the search tool for R140 or GTR 8.
#: Largest yaw rate at COS + 1.00 s, fraction of the first peak (R140 / GTR 8 5.2.1, unconfirmed: 35 per cent).
UNECE_YAW_RATIO_1_LIMIT = 0.35
#: Largest yaw rate at COS + 1.75 s, fraction of the first peak (R140 / GTR 8 5.2.2, unconfirmed: 20 per cent).
UNECE_YAW_RATIO_175_LIMIT = 0.20
#: Smallest lateral displacement at BOS + 1.07 s, maximum mass <= 3500 kg [m] (R140 / GTR 8 5.2.3, unconfirmed).
UNECE_LATERAL_DISPLACEMENT_LIMIT_LIGHT_M = 1.83
#: Smallest lateral displacement at BOS + 1.07 s, maximum mass > 3500 kg [m] (R140 / GTR 8 5.2.3, unconfirmed).
UNECE_LATERAL_DISPLACEMENT_LIMIT_HEAVY_M = 1.52
#: Maximum mass separating the two displacement limits [kg] (R140 / GTR 8 5.2.3, unconfirmed: 3,500 kg).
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

# --- Our choices for the gaps (package docstring of ivdc_bench.regulation) -------------------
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


# --- plain values ------------------------------------------------------------------------------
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


def plain_dict(obj):
    """A dataclass's fields as plain python scalars and lists (for ``to_dict`` and JSON)."""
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
        d = plain_dict(self)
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
    "unece-r140": Regulation(
        key="unece-r140", title="UN R140 / GTR No. 8",
        yaw_ratio_1_limit=UNECE_YAW_RATIO_1_LIMIT, yaw_ratio_175_limit=UNECE_YAW_RATIO_175_LIMIT,
        displacement_limit_light_m=UNECE_LATERAL_DISPLACEMENT_LIMIT_LIGHT_M,
        displacement_limit_heavy_m=UNECE_LATERAL_DISPLACEMENT_LIMIT_HEAVY_M,
        mass_limit_kg=UNECE_MAXIMUM_MASS_LIMIT_KG, mass_basis="maximum mass",
        paragraphs=(("ratio_1", "R140 / GTR 8 5.2.1 (unconfirmed)"), ("ratio_175", "R140 / GTR 8 5.2.2 (unconfirmed)"),
                    ("responsiveness", "R140 / GTR 8 5.2.3 (unconfirmed)"))),
}

#: Old names accepted for a regulation (configs written before R140): name -> key of ``REGULATIONS``.
#: UN R13-H's ESC provisions stand in UN R140 since 2017.
REGULATION_ALIASES = {"unece-r13h": "unece-r140"}
#: Every name a config or ``--regulation`` accepts.
REGULATION_NAMES = (*REGULATIONS, *REGULATION_ALIASES)


def regulation_key(name):
    """The key of ``REGULATIONS`` for ``name`` (an alias maps to its regulation; unknown names unchanged)."""
    return REGULATION_ALIASES.get(name, name)


def regulation_rules(regulation="fmvss126"):
    """The :class:`Regulation` named ``regulation`` (a key of ``REGULATIONS`` or an alias, or a Regulation)."""
    if isinstance(regulation, Regulation):
        return regulation
    try:
        return REGULATIONS[regulation_key(regulation)]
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
