"""The verdict over a set of measured logs: each vehicle's SwD series (:func:`series_summary`), the
reasons a measured procedure is not the regulation's, and the gated vehicle's verdict; the
statuses of a file in the set."""

from __future__ import annotations

from ..regulation import compliance, rules
from ..regulation.rules import swd_amplitude_series
from ..results.tables import table_verdict
from ..units import DEG

#: What became of a file of the set: judged, an error named, not in the series.
STATUS_JUDGED, STATUS_ERROR, STATUS_NOT_IN_SERIES = "judged", "error", "not in the series"
#: A file whose channels no car could have produced (:mod:`ivdc_bench.measured.plausibility`): never judged.
STATUS_IMPLAUSIBLE = "implausible"

#: The vehicles of a measured set, in table order: runs of the ``runs`` list's controller on /
#: off configurations, or the one vehicle when no configuration is given.
VEHICLE_ORDER = ("controlled", "uncontrolled", "measured")


#: How the console and the files table name a displacement's source.
DISPLACEMENT_WORDS = {"integrated": "integrated", "position": "from the position channel"}


def vehicle_words(vehicle):
    """``"controlled "`` / ``"uncontrolled "`` before a run's series, nothing for one vehicle."""
    return "" if vehicle in (None, "measured") else f"{vehicle} "


def gated_vehicle(vehicles):
    """The vehicle the verdict gates on: the controlled one when there is one (the regulation's
    ESC-equipped vehicle), else the one measured vehicle, else the uncontrolled one."""
    return next(v for v in VEHICLE_ORDER if v in vehicles)


def series_summary(typed, rows, a_deg, a_source, notes):
    """Verdicts per vehicle (a configuration of the ``runs`` list: controlled, uncontrolled, or
    the one measured vehicle), per series and overall, from the typed rows; coverage from the
    table rows [deg]. ``series_verdicts`` and ``coverage`` are the gated vehicle's
    (:func:`gated_vehicle`); ``by_vehicle`` holds every vehicle's."""
    series = [float(a) for a in swd_amplitude_series(a_deg * DEG) / DEG]
    vehicles = [v for v in VEHICLE_ORDER if any(t.vehicle == v for t in typed)]
    verdicts, by_vehicle = {}, {}
    for veh in vehicles:
        mine = [t for t in typed if t.vehicle == veh]
        by_dir, coverage = {}, {}
        for d in ("ccw", "cw"):
            sel = [r for r in rows if r["series"] == d and r["vehicle"] == veh]
            done = {round(series[r["run"] - 1], 6) for r in sel}   # by the series index: a commanded
            #                                                       amplitude may differ from the series' A
            missing = [a for a in series if round(a, 6) not in done]
            coverage[d] = {"judged_amplitudes_deg": sorted(done), "missing_amplitudes_deg": missing,
                           "complete": not missing}
            if sel:
                by_dir[d] = table_verdict([t for t in mine if t.direction == (1 if d == "ccw" else -1)])
        incomplete = [d for d in ("ccw", "cw") if not coverage[d]["complete"]]
        if incomplete:
            notes.append(f"incomplete series{'' if veh == 'measured' else ' of the ' + veh + ' vehicle'} "
                         "(a homologation runs every amplitude in both directions, S7.9.2-S7.9.4): "
                         + "; ".join(f"{d} misses {len(coverage[d]['missing_amplitudes_deg'])} of {len(series)}"
                                     for d in incomplete))
        verdicts[veh] = table_verdict(mine)
        by_vehicle[veh] = {"series_verdicts": by_dir, "coverage": coverage}
    gated = gated_vehicle(vehicles)
    return {"a_deg": a_deg, "a_source": a_source, "amplitudes_deg": series, "verdicts": verdicts,
            "gated_vehicle": gated, "series_verdicts": by_vehicle[gated]["series_verdicts"],
            "coverage": by_vehicle[gated]["coverage"], "by_vehicle": by_vehicle}


def measured_reasons(summary, entries):
    """Every rule of the regulation's procedure the measured set breaks
    (:mod:`ivdc_bench.regulation.compliance`): SIS runs and speeds, SwD entry speeds, the series'
    coverage, files not judged (each named)."""
    sis, swd, tables = summary.get("sis") or {}, summary.get("swd") or {}, summary.get("tables", {})
    reasons = [
        compliance.sis_runs_reason(sis.get("runs_ccw", 0), sis.get("runs_cw", 0)),
        compliance.speed_reason(compliance.SIS_SPEED, [r.get("mean_speed_kph") for r in tables.get("sis", [])],
                                rules.SIS_SPEED_MPS, rules.SIS_SPEED_TOLERANCE_MPS),
        compliance.speed_reason(compliance.SWD_SPEED, [r.get("entry_speed_kph") for r in tables.get("swd", [])],
                                rules.SWD_SPEED_MPS, rules.SWD_SPEED_TOLERANCE_MPS),
        compliance.series_reason(swd.get("a_deg"), {d: c["judged_amplitudes_deg"]
                                                    for d, c in (swd.get("coverage") or {}).items()}),
        compliance.files_reason(entries),
    ]
    return [r for r in reasons if r is not None]


def vehicle_runs_text(vehicle, v):
    """"the controlled vehicle passes 38 of 38 sine-with-dwell runs" (or fails N of M, naming the first)."""
    if v["passed"]:
        return f"the {vehicle} vehicle passes {v['n_passed']} of {v['n_runs']} sine-with-dwell runs"
    return (f"the {vehicle} vehicle fails {v['n_runs'] - v['n_passed']} of {v['n_runs']} sine-with-dwell runs "
            f"(first failing: {v['first_failing_run_id']})")


def verdict_of_set(summary, entries, criteria):
    """PASS / FAIL of the measured vehicle over its judged SwD runs, NOT COMPLIANT when the set is
    not the regulation's procedure (every reason named), with the scope and the assumptions."""
    n_files = len(entries)
    not_judged = [e for e in entries if e["status"] != STATUS_JUDGED]
    n_sis = sum(e["status"] == STATUS_JUDGED and e["kind"] == "sis" for e in entries)
    extra = f"; {len(not_judged)} of {n_files} files not judged (tables/files.csv)" if not_judged else ""
    mass = (summary.get("vehicle") or {}).get("mass_kg")
    swd_entries = [e for e in entries if e["status"] == STATUS_JUDGED and e["kind"] == "swd"]
    no_mass = mass is None and (not swd_entries or any(e.get("vehicle_mass_kg") is None for e in swd_entries))
    assumptions = [] if not no_mass else [
        f"vehicle {criteria.mass_basis} not given (--mass-kg, the mapping's vehicle_mass_kg or a run's): assumed "
        f"<= {criteria.mass_limit_kg:g} kg, displacement limit {criteria.displacement_limit_light_m:g} m"]
    swd = summary.get("swd")
    gated = (swd or {}).get("gated_vehicle", "measured")
    common = {"judged_vehicle": gated, "files_not_judged": len(not_judged), "assumptions": assumptions,
              "scope": compliance.scope(criteria.title, None)}
    if swd is None:
        usable = n_sis > 0 and not not_judged
        if usable:
            text = (f"no sine-with-dwell run given: A = {summary['sis']['a_deg']:.1f} deg from {n_sis} SIS run(s) "
                    f"({criteria.key})")
        else:
            text = f"NO VERDICT: no sine-with-dwell run could be judged ({criteria.key}){extra}"
        return {"gated": False, "passed": None, "compliant": None, "state": "not-gated", "reasons": [],
                "text": text, "usable": usable, **common}
    v = swd["verdicts"][gated]
    passed = bool(v["passed"])
    runs = "; ".join(vehicle_runs_text(veh, swd["verdicts"][veh]) for veh in swd["verdicts"])
    reasons = measured_reasons(summary, entries)
    return {"gated": True, "passed": passed, "compliant": not reasons,
            "state": compliance.verdict_state(True, passed, reasons), "reasons": [r.to_dict() for r in reasons],
            "text": compliance.verdict_text(passed, runs, criteria.key, reasons), "usable": True, **common}
