"""Our results beside the thesis's published ones, and its findings checked on our plant.

Tables in the thesis's layout (Table 5.1, Table 5.3) with a ``source`` column ("thesis" /
"ivdc-bench"), and one line per finding saying whether it holds here, with the numbers. These
are checks to report honestly, never targets: no parameter is tuned to them.
"""

from __future__ import annotations

from ..procedures.metrics import OUTCOME_NOT_SETTLED, SETTLE_CRITERION
from ..regulation.rules import SIS_TARGET_G, SWD_FIRST_AMPLITUDE_FACTOR
from . import values as tv
from .findings import OUTCOME, SIGN, finding, less

_FIRST = f"{SWD_FIRST_AMPLITUDE_FACTOR:g}A"   # the first run of a series, "1.5A" (S7.9.3)

TABLE_5_1_COLUMNS = ("peak_yaw_rate_deg_s", "yaw_rate_cos_1_deg_s", "yaw_rate_cos_175_deg_s",
                     "displacement_m", "ratio_1_pct", "ratio_175_pct")
TABLE_5_3_COLUMNS = ("rmse_yaw_rate_deg_s", "rmse_side_slip_deg", "rmse_side_slip_estimator_deg",
                     "rmse_side_slip_rate_estimator_deg_s", "mean_speed_kph", "max_abs_ay_g")
#: Our DLC rows' extra columns in the Table 5.3 comparison: the spin time (the metrics are judged
#: up to it) and the final lateral offset.
DLC_EXTRA_COLUMNS = ("event_time_s", "judged_until_s", "final_lateral_position_m")


def sis_comparison(sis: dict) -> list[dict]:
    """A by both methods beside the thesis's 30.18 deg."""
    return [
        {"quantity": f"A, regulation (regression at {SIS_TARGET_G:g} g, mean of six runs)", "source": "ivdc-bench",
         "a_deg": sis.get("a_regression_deg")},
        {"quantity": f"A, thesis method (first crossing of {SIS_TARGET_G:g} g, one run)", "source": "ivdc-bench",
         "a_deg": sis.get("a_threshold_first_run_deg")},
        {"quantity": f"A, thesis method (first crossing of {SIS_TARGET_G:g} g, one run)", "source": "thesis",
         "a_deg": tv.SIS_A_DEG},
    ]


def pick_row(rows, vehicle, amplitude=None, last=False):
    """The ccw series' row of ``vehicle``: the first, the last, or the one at ``amplitude`` [deg]."""
    sel = [r for r in rows if r["vehicle"] == vehicle and r["series"] == "ccw"]
    if not sel:
        return None
    if last:
        return sel[-1]
    if amplitude is None:
        return sel[0]
    close = [r for r in sel if abs(r["amplitude_deg"] - amplitude) < 1e-6]
    return close[0] if close else None


def swd_comparison(rows: list[dict]) -> list[dict]:
    """Table 5.1: the thesis's four runs beside ours (the first run, 1.5A, and the thesis's 270 deg /
    our largest).

    The thesis's peaks are negative: its first steer was counter-clockwise, so ours are taken
    from the counter-clockwise series.
    """
    out = []
    for t in tv.TABLE_5_1:
        vehicle = "controlled" if t["ivdc"] == "Equipped" else "uncontrolled"
        first = t["test"] <= 2
        out.append({"source": "thesis", "case": f"{_FIRST if first else format(t['amplitude_deg'], 'g') + ' deg'}, "
                                                f"{t['ivdc']}",
                    "amplitude_deg": t["amplitude_deg"], **{c: t[c] for c in TABLE_5_1_COLUMNS}})
        ours = pick_row(rows, vehicle, last=False) if first else (
            pick_row(rows, vehicle, amplitude=t["amplitude_deg"]) or pick_row(rows, vehicle, last=True))
        if ours is not None:
            out.append({"source": "ivdc-bench", "case": f"{_FIRST if first else 'largest'}, {t['ivdc']}",
                        "amplitude_deg": ours["amplitude_deg"],
                        **{c: ours.get(c) for c in TABLE_5_1_COLUMNS},
                        "passed": ours.get("passed"), "outcome": ours.get("outcome")})
    return out


def dlc_comparison(rows: list[dict]) -> list[dict]:
    """Table 5.3: each case, thesis row then ours (ours with the spin time, the end of the judged
    samples and the final lateral offset)."""
    ours = {r["case"]: r for r in rows}
    out = []
    for t in tv.TABLE_5_3:
        out.append({"source": "thesis", "case": t["case"], "afs_dyc": t["afs_dyc"],
                    **{c: t[c] for c in TABLE_5_3_COLUMNS}, "outcome": "spin-out" if t["case"] == "none" else "ok"})
        r = ours.get(t["case"])
        if r is not None:
            out.append({"source": "ivdc-bench", "case": r["case"], "afs_dyc": r["afs_dyc"],
                        **{c: r[c] for c in TABLE_5_3_COLUMNS}, "outcome": r["outcome"],
                        **{c: r.get(c) for c in DLC_EXTRA_COLUMNS}})
    return out


def dlc_findings(rows: list[dict]) -> list[dict]:
    """Each of the thesis's DLC findings (``thesis_values.DLC_FINDINGS``): does it hold here, by its
    stated ``tolerance`` (:mod:`ivdc_bench.thesis.findings`)? A controlled case "stabilizes" only when its
    outcome is "ok": no spin, and settled after the steer (``metrics.SETTLE_CRITERION``)."""
    by = {r["case"]: r for r in rows}

    def rm(case, key="rmse_yaw_rate_deg_s"):
        return by[case][key]

    controlled = ("afs", "dyc", "afs_dyc")

    def beta(case):
        return f"max |beta| {by[case]['max_abs_side_slip_deg']:.1f} deg"

    def speed(case):
        return by[case]["mean_speed_kph"]

    def side_slip(case):
        return rm(case, "rmse_side_slip_deg")

    def state(case):
        r = by[case]
        why = f", {r['settle_reason']}" if r["outcome"] == OUTCOME_NOT_SETTLED and r.get("settle_reason") else ""
        return (f"{case}: {r['outcome']} ({beta(case)}, final y {r['final_lateral_position_m']:.1f} m{why})")

    def spun(case):
        t = by[case].get("event_time_s")
        return f", spin at {t:.2f} s (judged up to it)" if t is not None and t == t else ""

    checks = {
        "none_spins": (("none",), f"{OUTCOME}: spin-out", lambda: by["none"]["outcome"] == "spin-out",
                       lambda: f"no-controller outcome: {state('none')}{spun('none')}"),
        "all_stabilize": (controlled, f"{OUTCOME}: ok (no spin, settled: {SETTLE_CRITERION})",
                          lambda: all(by[c]["outcome"] == "ok" for c in controlled),
                          lambda: "; ".join(state(c) for c in controlled)),
        "afs_beats_dyc_on_yaw": (("afs", "dyc"), SIGN, lambda: less(rm("afs"), rm("dyc")),
                                 lambda: f"RMSE yaw rate AFS {rm('afs'):.2f} vs DYC {rm('dyc'):.2f} deg/s"),
        "afs_dyc_beats_dyc_on_yaw": (
            ("afs_dyc", "dyc"), SIGN, lambda: less(rm("afs_dyc"), rm("dyc")),
            lambda: f"RMSE yaw rate AFS+DYC {rm('afs_dyc'):.2f} vs DYC {rm('dyc'):.2f} deg/s"),
        "dyc_costs_speed": (
            controlled, SIGN, lambda: less(speed("dyc"), min(speed("afs"), speed("afs_dyc"))),
            lambda: "mean ground speed " + ", ".join(f"{c} {speed(c):.1f}" for c in controlled) + " km/h"),
        "afs_dyc_beats_none_on_side_slip": (
            ("afs_dyc", "none"), SIGN, lambda: less(side_slip("afs_dyc"), side_slip("none")),
            lambda: f"RMSE side slip AFS+DYC {side_slip('afs_dyc'):.2f} vs none {side_slip('none'):.2f} deg"
                    f"{spun('none')}"),
    }
    out = []
    for key, text in tv.DLC_FINDINGS:
        needs, tolerance, holds, evidence = checks[key]
        if all(c in by for c in needs):
            out.append({"finding": key, **finding(text, tolerance, holds(), evidence(), key="thesis")})
        else:
            out.append({"finding": key, **finding(text, tolerance, None, "not run (case missing)", key="thesis")})
    return out


def calibration_checks(summary: dict) -> list[dict]:
    """The plant's construction checks that neither the calibration targets nor the validation
    claims (:mod:`ivdc_bench.thesis.calibration`) cover: the steady-state steering ratio of Table 3.3."""
    return [{"check": "steady-state steering ratio about 18.4 (Table 3.3)", "thesis": "18.1-18.7, mean 18.4",
             "ours": "18.40 by construction: the kinematic ratio (compliance steer acts at the tires)",
             "holds": True}]
