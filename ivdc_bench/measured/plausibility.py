"""Plausibility of a measured run before and after it is judged: no verdict on data no car made.

A log can be read and still be wrong: a stuck or dead sensor, a channel in another unit than
the mapping says, a value no passenger car reaches. Judged as it is, such a run can PASS (a
constant yaw rate has ratios of rounding noise). :func:`check_run` looks at the logged channels
before the evaluator does, :func:`check_swd_result` at the evaluated displacement; each raises
:class:`ImplausibleData` (a :class:`~ivdc_bench.errors.DataError`) naming the channel and the
reason, and ``evaluate`` lists the file as implausible, never judged, and goes on with the others.

Checks (limits are far beyond what a production car does on a test track, far below what a
wrong unit gives):

* a channel that is all zero (a dead channel) or does not vary while the handwheel does (a stuck
  sensor): peak-to-peak below :data:`STUCK_PTP` in the channel's SI unit;
* |yaw rate| above :data:`MAX_YAW_RATE_DEG_S` on the first steer (a unit mix-up is a factor of
  57 there: a spin comes later, so a spinning car is judged, not refused; its FAIL carries a
  spin note, :mod:`.judge`), above :data:`MAX_SPIN_YAW_RATE_DEG_S` anywhere (no car spins
  faster); |lateral acceleration| above :data:`MAX_AY_G`;
* the kinematics of a turning car, a_y ~ v r, over the steady parts of the run (the first steer,
  up to :data:`FIRST_LOBE_MARGIN_S` after the handwheel's first peak, before a spin can start;
  samples whose |yaw rate| is at least a third of its peak there): the median ratio
  |a_y| / (v |r|) outside [1 / :data:`KINEMATIC_RATIO_LIMIT`, :data:`KINEMATIC_RATIO_LIMIT`] is a
  unit mismatch (a_y logged in m/s^2 but mapped as g reads
  9.8; a yaw rate in rad/s mapped as deg/s reads 57);
* a lateral displacement at BOS + 1.07 s beyond :data:`MAX_DISPLACEMENT_M`;
* the speed at BOS (SwD) or at the start of the ramp (SIS) outside :data:`SPEED_PLAUSIBLE_KPH`
  (:func:`check_speed`: a speed logged in km/h and mapped as m/s reads 3.6 times too high, one in
  m/s mapped as km/h 3.6 times too low).
"""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..regulation import rules
from ..units import DEG, KPH, G

#: |yaw rate| no car reaches on the first steer of a SIS or SwD test [deg/s] (a SwD's first lobe
#: stays below about 60 deg/s; a yaw rate logged in deg/s and mapped as rad/s reads 57 times that).
MAX_YAW_RATE_DEG_S = 150.0
#: |yaw rate| no car reaches even spinning [deg/s] (a car spinning out of a SwD at 80 km/h turns at
#: up to about 200 deg/s; two turns a second is beyond any).
MAX_SPIN_YAW_RATE_DEG_S = 720.0
#: Speeds a SIS or SwD is driven at [km/h]: half and twice the regulation's 80 km/h (S7.6, S7.9).
SPEED_PLAUSIBLE_KPH = (40.0, 160.0)
#: |lateral acceleration| no road tire gives [g].
MAX_AY_G = 2.0
#: Lateral displacement at BOS + 1.07 s no car covers at 80 km/h [m] (the limit is 1.83 m).
MAX_DISPLACEMENT_M = 10.0
#: a_y / (v r) beyond this factor either way is a unit mismatch (g for m/s^2 is 9.8, deg/s for rad/s 57).
KINEMATIC_RATIO_LIMIT = 5.0
#: The kinematic check's window ends this long after the first steer reaches its peak [s].
FIRST_LOBE_MARGIN_S = 0.3
#: Peak-to-peak below which a channel does not vary, in its SI unit (rad, rad/s, m/s^2).
STUCK_PTP = {"handwheel": 0.5 * DEG, "yaw rate": 0.2 * DEG, "lateral acceleration": 0.02 * G}
#: Fallback speed for the kinematic check when no speed channel is logged [m/s].
NOMINAL_SPEED_MPS = rules.SWD_SPEED_MPS


class ImplausibleData(DataError):
    """A measured run whose channels no car could have produced (the reason in the message)."""


def _finite(x):
    x = np.asarray(x, dtype=float)
    return x[np.isfinite(x)]


def _values(run) -> dict:
    channels = {"handwheel": run.handwheel_rad, "yaw rate": run.yaw_rate_rad_s,
                "lateral acceleration": run.ay_mps2}
    return {name: _finite(x) for name, x in channels.items()}


def check_alive(run) -> None:
    """Raise :class:`ImplausibleData` when a channel of ``run`` is dead (all zero) or stuck
    (does not vary): checked as soon as a file is read, before it is classified."""
    values = _values(run)
    for name, x in values.items():
        if x.size == 0 or not np.any(x != 0.0):
            raise ImplausibleData(f"the {name} channel is all zero (a dead channel)")
    for name, x in values.items():
        if np.ptp(x) < STUCK_PTP[name]:
            raise ImplausibleData(f"the {name} channel does not vary (peak-to-peak {_in_unit(name, np.ptp(x))}): "
                                  "a stuck sensor")


def check_run(run) -> None:
    """Raise :class:`ImplausibleData` when the logged channels of ``run`` (a
    :class:`~ivdc_bench.measured.log_run.LoggedRun`) are not a car's (every check above)."""
    check_alive(run)
    values = _values(run)
    r = np.abs(np.nan_to_num(np.asarray(run.yaw_rate_rad_s, dtype=float)))
    first = _first_lobe(np.asarray(run.t_s, dtype=float), np.asarray(run.handwheel_rad, dtype=float))
    r_first = float(np.max(r[first])) if np.any(first) else 0.0
    if r_first > MAX_YAW_RATE_DEG_S * DEG:
        raise ImplausibleData(f"|yaw rate| reaches {r_first / DEG:.4g} deg/s on the first steer, beyond what a car "
                              f"does there ({MAX_YAW_RATE_DEG_S:g} deg/s): check the unit in the mapping (a yaw rate "
                              "in deg/s mapped as rad/s reads 57 times too high)")
    r_max = float(np.max(r))
    if r_max > MAX_SPIN_YAW_RATE_DEG_S * DEG:
        raise ImplausibleData(f"|yaw rate| reaches {r_max / DEG:.4g} deg/s, beyond what even a spinning car does "
                              f"({MAX_SPIN_YAW_RATE_DEG_S:g} deg/s): check the unit in the mapping")
    ay_max = float(np.max(np.abs(values["lateral acceleration"])))
    if ay_max > MAX_AY_G * G:
        raise ImplausibleData(f"|lateral acceleration| reaches {ay_max / G:.4g} g, beyond what a car does "
                              f"({MAX_AY_G:g} g): check the unit in the mapping")
    ratio = kinematic_ratio(run)
    if ratio is not None and not (1.0 / KINEMATIC_RATIO_LIMIT <= ratio <= KINEMATIC_RATIO_LIMIT):
        raise ImplausibleData(f"lateral acceleration and yaw rate disagree: a_y / (v r) = {ratio:.3g} over the "
                              "steady parts (about 1 for a turning car): a unit mismatch between the two "
                              "channels (e.g. a_y logged in m/s^2 but mapped as g)")


def _in_unit(name, value):
    if name == "lateral acceleration":
        return f"{value / G:.3g} g"
    if name == "yaw rate":
        return f"{value / DEG:.3g} deg/s"
    return f"{value / DEG:.3g} deg"


def _first_lobe(t, hw):
    """Samples up to FIRST_LOBE_MARGIN_S after the handwheel first comes within 10 % of its peak
    (the whole ramp of a SIS run)."""
    a = np.abs(np.nan_to_num(hw))
    peak = float(np.max(a)) if a.size else 0.0
    if peak <= 0.0:
        return np.zeros(a.shape, bool)
    first = int(np.argmax(a >= 0.9 * peak))
    within = np.flatnonzero(a[first:] < 0.5 * peak)
    end = first + (int(within[0]) if within.size else a.size - first)
    t_end = t[min(end, a.size - 1)] + FIRST_LOBE_MARGIN_S
    return t <= t_end


def kinematic_ratio(run):
    """Median |a_y| / (v |r|) over the first steer's samples whose |yaw rate| is at least a third
    of its peak there and |a_y| above 0.05 g; None when there are fewer than 10 such samples."""
    r = np.asarray(run.yaw_rate_rad_s, dtype=float)
    ay = np.asarray(run.ay_mps2, dtype=float)
    v = (np.asarray(run.speed_mps, dtype=float) if run.speed_mps is not None
         else np.full_like(r, NOMINAL_SPEED_MPS))
    ok = (np.isfinite(r) & np.isfinite(ay) & np.isfinite(v) & (v > 1.0)
          & _first_lobe(np.asarray(run.t_s, dtype=float), np.asarray(run.handwheel_rad, dtype=float)))
    if not np.any(ok):
        return None
    peak = float(np.max(np.abs(r[ok])))
    sel = ok & (np.abs(r) >= peak / 3.0) & (np.abs(ay) > 0.05 * G)
    if np.count_nonzero(sel) < 10:
        return None
    return float(np.median(np.abs(ay[sel]) / (v[sel] * np.abs(r[sel]))))


def check_speed(speed_mps, what) -> None:
    """Raise :class:`ImplausibleData` when a run's test speed [m/s] (``what``: "at BOS", "at the
    start of the ramp") is outside :data:`SPEED_PLAUSIBLE_KPH`: the speed channel's unit is wrong."""
    if speed_mps is None or not np.isfinite(speed_mps):
        return
    lo, hi = SPEED_PLAUSIBLE_KPH
    kph = float(speed_mps) / KPH
    if not lo <= kph <= hi:
        hint = ("a speed logged in km/h and mapped as m/s reads 3.6 times too high" if kph > hi else
                "a speed logged in m/s and mapped as km/h reads 3.6 times too low")
        raise ImplausibleData(f"speed {what} {kph:.1f} km/h, outside what a SIS or SwD is driven at "
                              f"({lo:g}-{hi:g} km/h, half and twice the regulation's 80 km/h): check the speed "
                              f"channel's unit in the mapping ({hint})")


def check_swd_result(evaluation) -> None:
    """Raise :class:`ImplausibleData` when an evaluated SwD run's displacement is not a car's."""
    y = getattr(evaluation, "lateral_displacement_m", None)
    if y is not None and np.isfinite(y) and abs(y) > MAX_DISPLACEMENT_M:
        raise ImplausibleData(f"lateral displacement {y:.4g} m at BOS + {rules.LATERAL_DISPLACEMENT_TIME_S:g} s, "
                              f"beyond what a car covers ({MAX_DISPLACEMENT_M:g} m): check the lateral "
                              "acceleration's unit")
    if y is not None and not np.isfinite(y):
        raise ImplausibleData("the lateral displacement is not finite")
