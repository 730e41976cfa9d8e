"""Is the procedure the regulation's? The rules that make a verdict NOT COMPLIANT, and the scope.

A PASS or FAIL of the S5.2 criteria is a regulation verdict only when the data come from the
regulation's procedure. Each rule below is a named constant with the paragraph that states it;
the functions check one rule each and return a :class:`Reason` when it is broken. ``run``
(:func:`ivdc_bench.bench.verdict`) checks the configured procedure, ``evaluate``
(:mod:`ivdc_bench.measured.evaluate`) the measured runs; both build their verdict with
:func:`verdict_state` and :func:`verdict_text`.

Four verdicts: ``pass`` and ``fail`` (the regulation's procedure, judged by S5.2), ``marginal``
(with the numerical verification on: no run fails beyond its numerical uncertainty and one is
within it of a limit; :mod:`ivdc_bench.procedures.uncertainty`), and ``not-compliant`` (PASS, FAIL or
MARGINAL on a reduced procedure; every reason is named; it takes precedence). The CLI exits 0,
1, 5 and 4 for them (:mod:`ivdc_bench.cli`).

Paragraphs are FMVSS 126 (49 CFR 571.126). GTR No. 8 states the same procedure in its
section 6 (test conditions) and section 7 (test procedure); UN R140 took it over from UN
R13-H. Sub-paragraph numbers of GTR 8 and R140 were not confirmed with the search tool and
are not cited here.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from . import rules
from .rules import swd_amplitude_series


@dataclass(frozen=True)
class Rule:
    """One condition of the regulation's procedure: a short ``code``, its ``paragraph`` and what
    it asks (``requirement``)."""

    code: str
    paragraph: str
    requirement: str


@dataclass(frozen=True)
class Reason:
    """A broken :class:`Rule`: the rule's code and paragraph, and what was found (``found``)."""

    code: str
    paragraph: str
    requirement: str
    found: str

    def text(self) -> str:
        return f"{self.paragraph}: {self.requirement}; {self.found}"

    def to_dict(self) -> dict:
        return {**asdict(self), "text": self.text()}


def _kph(mps):
    return mps / rules.KPH


#: SIS entry speed (S7.6: 80 +/- 2 km/h).
SIS_SPEED = Rule("sis_speed", "S7.6",
                 f"SIS at {_kph(rules.SIS_SPEED_MPS):g} +/- {_kph(rules.SIS_SPEED_TOLERANCE_MPS):g} km/h")
#: SwD entry speed (S7.9.1: coasting from 80 +/- 2 km/h).
SWD_SPEED = Rule("swd_speed", "S7.9.1",
                 f"SwD from {_kph(rules.SWD_SPEED_MPS):g} +/- {_kph(rules.SWD_SPEED_TOLERANCE_MPS):g} km/h")
#: SwD longitudinal condition (S7.9.1: the vehicle coasts through the manoeuvre).
SWD_COAST = Rule("swd_coast", "S7.9.1", "SwD coasting, no throttle")
#: SwD steering profile (S7.9.1: 0.7 Hz sine, 500 ms dwell at the second peak).
SWD_PROFILE = Rule("swd_profile", "S7.9.1",
                   f"SwD {rules.SWD_FREQUENCY_HZ:g} Hz sine with a {rules.SWD_DWELL_S * 1000:g} ms dwell")
#: SIS runs per direction (S7.6: three runs counter-clockwise, three clockwise).
SIS_RUNS = Rule("sis_runs", "S7.6",
                f"{rules.SIS_RUNS_PER_DIRECTION} SIS runs in each direction (A is the mean of six, S7.6.1)")
#: A by the regulation's method (S7.6.1: linear regression at 0.3 g).
SIS_METHOD = Rule("sis_method", "S7.6.1", f"A by linear regression at {rules.SIS_TARGET_G:g} g")
#: Both SwD series (S7.9.2: first steer counter-clockwise, then clockwise).
SWD_DIRECTIONS = Rule("swd_directions", "S7.9.2", "two SwD series, counter-clockwise and clockwise")
#: Every amplitude of both series up to the last (S7.9.3, S7.9.4).
SWD_SERIES = Rule("swd_series", "S7.9.3-S7.9.4",
                  "every SwD amplitude 1.5A, 2.0A, ... up to the series' last (max(6.5A, 270 deg), cap 300 deg)")
#: High-friction dry test surface (S6.2.2: peak friction coefficient 0.9).
ROAD_MU = Rule("road_mu", "S6.2.2", "dry test surface of peak friction coefficient 0.9")
#: Road friction accepted as the S6.2.2 surface (our choice: 0.9 +/- 0.05 of the config's road.mu).
ROAD_MU_NOMINAL = 0.9
ROAD_MU_TOLERANCE = 0.05
#: Test load (S6.3: the vehicle as loaded for the test, within its GVWR; our reading).
LOAD = Rule("load", "S6.3", "test mass within the vehicle's GVWR / maximum mass")
#: Every measured file judged (S7.11: each run's data processed; a broken log is an untested run).
FILES_JUDGED = Rule("files_not_judged", "S7.11", "every file given judged")
#: Relative tolerance of an amplitude matching the series (as the measured-data classifier).
AMPLITUDE_RTOL = 1e-3


def speed_reason(rule: Rule, speeds_kph, nominal_mps, tolerance_mps):
    """``rule`` broken when any speed [km/h] is outside nominal +/- tolerance (None: no speed known)."""
    vals = [float(v) for v in speeds_kph if v is not None and np.isfinite(v)]
    lo, hi = _kph(nominal_mps - tolerance_mps), _kph(nominal_mps + tolerance_mps)
    out = [v for v in vals if not (lo - 1e-9 <= v <= hi + 1e-9)]
    if not out:
        return None
    return Reason(rule.code, rule.paragraph, rule.requirement,
                  "speed " + ", ".join(f"{v:.1f}" for v in out) + " km/h")


def sis_runs_reason(n_ccw: int, n_cw: int):
    """SIS_RUNS broken with fewer than three SIS runs in either direction."""
    n = rules.SIS_RUNS_PER_DIRECTION
    if n_ccw >= n and n_cw >= n:
        return None
    return Reason(SIS_RUNS.code, SIS_RUNS.paragraph, SIS_RUNS.requirement,
                  f"{n_ccw} ccw and {n_cw} cw SIS run(s)")


def sis_method_reason(method: str):
    if method == "regression":
        return None
    return Reason(SIS_METHOD.code, SIS_METHOD.paragraph, SIS_METHOD.requirement, f"method {method!r}")


def directions_reason(directions):
    missing = [d for d in ("ccw", "cw") if d not in set(directions)]
    if not missing:
        return None
    return Reason(SWD_DIRECTIONS.code, SWD_DIRECTIONS.paragraph, SWD_DIRECTIONS.requirement,
                  "no " + " and no ".join(missing) + " series")


def series_reason(a_deg, amplitudes_by_direction: dict):
    """SWD_SERIES broken when a series misses an amplitude of the regulation's series of A
    [deg] (``amplitudes_by_direction``: direction -> amplitudes run [deg])."""
    if a_deg is None:
        return Reason(SWD_SERIES.code, SWD_SERIES.paragraph, SWD_SERIES.requirement, "A unknown")
    series = [float(a) for a in swd_amplitude_series(a_deg * rules.DEG) / rules.DEG]
    found = []
    for d, amps in amplitudes_by_direction.items():
        missing = [a for a in series if not any(abs(a - b) <= AMPLITUDE_RTOL * a for b in amps)]
        if missing:
            last = "" if abs(missing[-1] - series[-1]) > AMPLITUDE_RTOL * series[-1] else \
                f", not reaching the last {series[-1]:.1f} deg"
            found.append(f"{d} misses {len(missing)} of {len(series)} amplitudes{last}")
    if not found:
        return None
    return Reason(SWD_SERIES.code, SWD_SERIES.paragraph, SWD_SERIES.requirement, "; ".join(found))


def road_mu_reason(mu):
    if mu is None or abs(float(mu) - ROAD_MU_NOMINAL) <= ROAD_MU_TOLERANCE + 1e-12:
        return None
    return Reason(ROAD_MU.code, ROAD_MU.paragraph,
                  f"{ROAD_MU.requirement} (accepted: road mu {ROAD_MU_NOMINAL:g} +/- {ROAD_MU_TOLERANCE:g})",
                  f"road mu {float(mu):g}")


def load_reason(mass_kg, gvwr_kg):
    if mass_kg is None or gvwr_kg is None or float(mass_kg) <= float(gvwr_kg) + 1e-9:
        return None
    return Reason(LOAD.code, LOAD.paragraph, LOAD.requirement,
                  f"test mass {float(mass_kg):g} kg above {float(gvwr_kg):g} kg")


def files_reason(files: list):
    """FILES_JUDGED broken when a file could not be judged (error, or not on the series); every
    such file is named with its problem."""
    bad = [f for f in files if f.get("status") != "judged"]
    if not bad:
        return None
    return Reason(FILES_JUDGED.code, FILES_JUDGED.paragraph, FILES_JUDGED.requirement,
                  f"{len(bad)} of {len(files)} not judged: "
                  + "; ".join(f"{f['file']} ({f.get('status')}: {f.get('message')})" for f in bad))


def config_reasons(cfg, a_deg, amplitudes_deg) -> list:
    """Every rule the configured procedure breaks (``ivdc-bench run``): SIS and SwD speeds,
    runs, method, profile, directions, the series of A, the road and the load."""
    procs = cfg.procedures
    sis = procs.sis if procs.sis is not None and procs.sis.enabled else None
    swd = procs.swd
    n_sis = sis.runs_per_direction if sis is not None else 0
    reasons = [
        speed_reason(SIS_SPEED, [sis.speed_kph], rules.SIS_SPEED_MPS, rules.SIS_SPEED_TOLERANCE_MPS) if sis else None,
        sis_runs_reason(n_sis, n_sis),
        sis_method_reason(sis.method) if sis else None,
        speed_reason(SWD_SPEED, [swd.speed_kph], rules.SWD_SPEED_MPS, rules.SWD_SPEED_TOLERANCE_MPS),
        None if swd.longitudinal == "coast" else Reason(SWD_COAST.code, SWD_COAST.paragraph,
                                                        SWD_COAST.requirement, f"longitudinal {swd.longitudinal!r}"),
        _profile_reason(swd.frequency_hz, swd.dwell_s),
        directions_reason(swd.directions),
        series_reason(a_deg, {d: amplitudes_deg for d in swd.directions}),
        road_mu_reason(cfg.road.mu),
        load_reason(cfg.vehicle.mass_kg, cfg.vehicle.gvwr_kg),
    ]
    return [r for r in reasons if r is not None]


def _profile_reason(frequency_hz, dwell_s):
    if np.isclose(frequency_hz, rules.SWD_FREQUENCY_HZ) and np.isclose(dwell_s, rules.SWD_DWELL_S):
        return None
    return Reason(SWD_PROFILE.code, SWD_PROFILE.paragraph, SWD_PROFILE.requirement,
                  f"{frequency_hz:g} Hz, {dwell_s * 1000:g} ms dwell")


def verdict_state(gated: bool, passed, reasons: list, marginal: bool = False) -> str:
    """``pass``, ``fail``, ``marginal`` (no run fails beyond its numerical uncertainty and one is
    within it of a limit: :func:`ivdc_bench.procedures.uncertainty.series_state`), ``not-compliant`` (a
    reason given; it takes precedence) or ``not-gated``."""
    if not gated or passed is None:
        return "not-gated"
    if reasons:
        return "not-compliant"
    if marginal:
        return "marginal"
    return "pass" if passed else "fail"


def verdict_text(passed: bool, runs: str, regulation_title: str, reasons: list, marginal: bool = False) -> str:
    """The verdict line: ``PASS: <runs> (<regulation>)``, ``FAIL: ...``, ``MARGINAL: ...``, or
    ``NOT COMPLIANT: PASS on a reduced procedure: <runs>; not the <regulation> procedure: <every
    reason>``."""
    word = "MARGINAL" if marginal else "PASS" if passed else "FAIL"
    if not reasons:
        return f"{word}: {runs} ({regulation_title})"
    return (f"NOT COMPLIANT: {word} on a reduced procedure: {runs}; not the {regulation_title} procedure: "
            + " | ".join(r.text() for r in reasons))


# --- scope of a verdict ------------------------------------------------------------------------
#: What a verdict of this bench judges: the S5.2 criteria on S7.6 / S7.9 data.
JUDGED = (
    ("S5.2.1", "lateral stability: yaw rate at COS + 1.00 s at most 35 % of the first peak"),
    ("S5.2.2", "lateral stability: yaw rate at COS + 1.75 s at most 20 % of the first peak"),
    ("S5.2.3", "responsiveness: lateral displacement at BOS + 1.07 s, runs of 5A or more"),
)
#: The data they are judged on.
JUDGED_ON = "S7.6 slowly increasing steer (A) and S7.9 sine-with-dwell runs, processed by S7.11"
#: What a verdict of this bench does not judge, and why.
NOT_JUDGED = (
    ("S5.1", "required equipment: an ESC system as defined in S4",
     "a design property shown by the manufacturer's documentation, not by a test; the controller's "
     "declarations are listed"),
    ("S5.3", "ESC malfunction telltale",
     "needs the vehicle's telltale and fault detection; the bench has neither"),
    ("S5.4", "ESC off and other system controls",
     "needs the vehicle's switches and ignition cycles; the bench has neither"),
    ("S5.5", "ESC off telltale",
     "needs the vehicle's instrument cluster; the bench has none"),
)


def declarations(controller: dict) -> list:
    """What the configured controller declares towards S5.1 (stated, not tested)."""
    if not controller:
        return []
    on = controller.get("enabled", True) and controller.get("mode", "actuate") == "actuate"
    out = [
        "yaw-rate based: yaw-rate error against the bicycle-model target (thesis eqs. 4.3-4.7)",
        "side-slip based: side-slip estimate (eqs. 4.1-4.2) and its target",
    ]
    if controller.get("dyc_enabled"):
        out.append("brake torques at the four wheels individually (differential braking, eqs. 4.30-4.33), "
                   f"up to {controller.get('max_brake_torque_nm')} N m")
    else:
        out.append("no individual wheel braking (DYC off): S5.1 asks for it")
    if controller.get("afs_enabled"):
        out.append("active front steering correction (not an S5.1 element)")
    out.append("active over the whole speed range of the tests (no speed threshold in the controller)"
               if on else "switched off or observing only: no ESC acts")
    return out


def scope(regulation_title: str, controller: dict | None) -> dict:
    """The scope of a verdict: paragraphs judged and on what, paragraphs not judged and why, and
    the controller's S5.1 declarations (``controller``: the summary's controller entry)."""
    return {
        "regulation": regulation_title,
        "judged": [{"paragraph": p, "what": w} for p, w in JUDGED],
        "judged_on": JUDGED_ON,
        "not_judged": [{"paragraph": p, "what": w, "why": y} for p, w, y in NOT_JUDGED],
        "declarations": declarations(controller or {}),
    }
