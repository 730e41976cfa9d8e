"""The report's words for signals and the regulation's instants.

Signals: the one table :data:`ivdc_bench.sim.signals.SIGNALS` gives each time-series column its
SI unit and description; the report shows a column in the display unit of its SI unit
(:data:`DISPLAY_UNITS`, converted by :mod:`ivdc_bench.units`) and labels an axis with the
table's description (or shorter words) and that unit, so a signal's name, unit and label are
stated once.

Regulation: the evaluation instants and limits as the tables, figures and template state them,
from :mod:`ivdc_bench.regulation.rules`.
"""

from __future__ import annotations

import numpy as np

from ..regulation import rules
from ..sim.signals import DESCRIPTIONS, UNITS
from ..units import mps2kph, mps22g, rad2deg

#: Display unit and conversion of each SI unit of the signal table; other units show as they are.
DISPLAY_UNITS = {"rad": ("deg", rad2deg), "rad/s": ("deg/s", rad2deg), "m/s^2": ("g", mps22g),
                 "m/s": ("km/h", mps2kph)}


def display_unit(name: str) -> str:
    """The unit the report shows signal ``name`` in (its SI unit from the signal table, converted)."""
    unit = UNITS[name]
    return DISPLAY_UNITS[unit][0] if unit in DISPLAY_UNITS else unit


def display_values(ts, name: str) -> np.ndarray:
    """Column ``name`` of the time series ``ts`` (SI; a DataFrame or a mapping of arrays) in its display unit."""
    x = np.asarray(ts[name], dtype=float)
    unit = UNITS[name]
    return DISPLAY_UNITS[unit][1](x) if unit in DISPLAY_UNITS else x


def axis_label(name: str, words: str | None = None) -> str:
    """``"<words> [<display unit>]"`` of signal ``name``; ``words`` default to its description."""
    return f"{DESCRIPTIONS[name] if words is None else words} [{display_unit(name)}]"


#: Labels of the evaluation instants (S5.2.1-S5.2.3), "COS + 1.00 s".
T_1 = f"{rules.YAW_RATIO_1_DELAY_S:.2f}"               # "1.00": the S5.2.1 instant after COS [s]
T_175 = f"{rules.YAW_RATIO_175_DELAY_S:.2f}"           # "1.75": the S5.2.2 instant after COS [s]
T_DISP = f"{rules.LATERAL_DISPLACEMENT_TIME_S:.2f}"    # "1.07": the S5.2.3 instant after BOS [s]
COS_1 = f"COS + {T_1} s"
COS_175 = f"COS + {T_175} s"
BOS_DISP = f"BOS + {T_DISP} s"

#: FMVSS 126 S5.2.1 / S5.2.2 limits of the yaw-rate ratios [%] (drawn as limit lines).
RATIO_1_LIMIT_PCT = 100.0 * rules.YAW_RATIO_1_LIMIT
RATIO_175_LIMIT_PCT = 100.0 * rules.YAW_RATIO_175_LIMIT
#: FMVSS 126 S5.2.3 lateral displacement limit for vehicles of GVWR <= 3500 kg [m].
DISPLACEMENT_LIMIT_M = rules.LATERAL_DISPLACEMENT_LIMIT_LIGHT_M

#: The regulation's numbers as the report states them (display units: g, deg, %, s, m); the
#: template reads them as ``rule.<name>``.
RULE_TEXT = {
    "target_g": f"{rules.SIS_TARGET_G:g}",
    "resolution_deg": f"{rules.SIS_AMPLITUDE_RESOLUTION_DEG:g}",
    "ratio_1_pct": f"{RATIO_1_LIMIT_PCT:g}",
    "ratio_175_pct": f"{RATIO_175_LIMIT_PCT:g}",
    "cos_1": COS_1,
    "cos_175": COS_175,
    "bos_disp": BOS_DISP,
    "responsiveness_factor": f"{rules.RESPONSIVENESS_MIN_AMPLITUDE_FACTOR:g}",
    "displacement_light_m": f"{DISPLACEMENT_LIMIT_M:g}",
}


#: How the report names the DLC cases and their actuators (the tables on disk keep the thesis's
#: labels: case ``none``, actuators ``None``).
CASE_TITLES = {"none": "no controller", "afs": "AFS only", "dyc": "DYC only", "afs_dyc": "AFS + DYC"}
ACTUATOR_TITLES = {"None": "neither", "AFS, DYC": "AFS and DYC"}


def case_title(case) -> str:
    """``"none"`` -> ``"no controller"``; an unknown case as it is."""
    return CASE_TITLES.get(str(case), str(case))


def actuators_title(label) -> str:
    """The thesis's Table 5.3 actuator label as the report shows it (``"None"`` -> ``"neither"``)."""
    if label is None:
        return "\u2014"
    return ACTUATOR_TITLES.get(str(label), str(label))
