"""The report's section of the closed-loop lane changes (ISO 3888-1/-2): the ladder table, every
run of the ladders, the track from above and the time histories over distance."""

from __future__ import annotations

from typing import Optional

from . import lane_change_figures
from .building import TABLE_DIGITS, Cell, Page, field, fmt, make_table, read_series
from .plotting import svg_markup


def _passed_cell(row) -> Cell:
    return Cell("pass", "pass") if row.get("passed") else Cell("fail", "fail")


def _speed(ladder_row) -> str:
    v = ladder_row.get("highest_passed_kph")
    return "no speed of the ladder" if v is None else f"{fmt(v)} km/h"


def _failure(ladder_row) -> str:
    v = ladder_row.get("first_failure_kph")
    return "none up to the ladder's top" if v is None else f"{fmt(v)} km/h, {ladder_row.get('first_failure')}"


def lane_change_section(page: Page) -> Optional[dict]:
    run_dir, notes = page.run_dir, page.notes
    lc = page.summary.block("lane_change")
    if not lc:
        return None
    tables = page.summary.tables
    ladders, rows = tables.get("lane_change", []), tables.get("lane_change_runs", [])
    ladder = make_table(
        "Highest entry speed passed per controller case and road (no cone struck, no spin; the ladder stops after "
        f"{lc['ladder']['stop_after_failures']} consecutive failures); RMSE by eq. 4.37 and peaks over the track and "
        "run-out of the highest passed run, as Table 5.3",
        [("case", field("case")), ("AFS / DYC", field("afs_dyc")), ("mu", field("mu")),
         ("highest passed [km/h]", field("highest_passed_kph")), ("first failure [km/h]", field("first_failure_kph")),
         ("why it failed", lambda r: r.get("first_failure") or None),
         ("RMSE yaw rate [deg/s]", field("rmse_yaw_rate_deg_s")), ("RMSE side slip [deg]", field("rmse_side_slip_deg")),
         ("RMSE side-slip estimator [deg]", field("rmse_side_slip_estimator_deg")),
         ("max side-slip estimator error [deg]", field("max_side_slip_estimator_error_deg")),
         ("RMSE side-slip-rate estimator [deg/s]", field("rmse_side_slip_rate_estimator_deg_s")),
         ("mean speed [km/h]", field("mean_speed_kph")), ("max |a_y| [g]", field("max_abs_ay_g")),
         ("peak |side slip| [deg]", field("peak_side_slip_deg")),
         ("peak |yaw rate| [deg/s]", field("peak_yaw_rate_deg_s")),
         ("RMS path error [m]", field("rms_path_error_m"))],
        ladders, id="table-lane-change-ladder", significant_digits=TABLE_DIGITS)
    runs_table = make_table(
        "Every run of the ladders",
        [("run", field("run_id")), ("case", field("case")), ("mu", field("mu")), ("entry [km/h]", field("speed_kph")),
         ("result", _passed_cell), ("cones struck in", lambda r: r.get("struck_lanes") or None),
         ("max outside a lane [m]", field("max_excursion_m")), ("spin", field("spin")),
         ("peak |side slip| [deg]", field("peak_side_slip_deg")),
         ("peak |yaw rate| [deg/s]", field("peak_yaw_rate_deg_s")),
         ("RMS path error [m]", field("rms_path_error_m")), ("max path error [m]", field("max_path_error_m")),
         ("exit speed [km/h]", field("exit_speed_kph")),
         ("RMSE side-slip estimator [deg]", field("rmse_side_slip_estimator_deg")),
         ("max side-slip estimator error [deg]", field("max_side_slip_estimator_error_deg"))],
        rows, id="table-lane-change-runs", significant_digits=TABLE_DIGITS)
    by_id = {r["run_id"]: r for r in rows}
    kept = {}
    for lad in ladders:
        for kind, key in (("best", "best_run_id"), ("failure", "failure_run_id")):
            run_id = lad.get(key)
            if run_id and run_id in by_id:
                ts = read_series(run_dir, "lane_change", run_id, notes)
                if ts is not None:
                    kept[(lad["case"], lad["mu"], kind)] = (ts, by_id[run_id])
    track = lc["track"]
    figs = [
        ("The track from above (lateral scale stretched): lane edges and cones, the driver's line, each case's "
         "highest passed run with the car's outline every "
         f"{fmt(lane_change_figures.OUTLINE_EVERY_M)} m, and its first failure (dashed)",
         lane_change_figures.lane_change_track(lc, kept)),
        ("Handwheel angle, yaw rate and side slip over distance of the highest passed runs (lanes shaded)",
         lane_change_figures.lane_change_over_distance(lc, kept)),
    ]
    d = lc["driver"]
    by = {(r["case"], r["mu"]): r for r in ladders}
    comparisons = []
    for mu in lc.get("mu", []):
        off, ivdc = by.get(("none", mu)), by.get(("afs_dyc", mu))
        if off is None or ivdc is None:
            continue
        comparisons.append(
            f"mu {fmt(mu)}: the IVDC car gets through at {_speed(ivdc)}, the car with the controller off at "
            f"{_speed(off)}; the IVDC's first failure: {_failure(ivdc)}; the uncontrolled car's: {_failure(off)}")
    return {"track_name": track["name"], "length": fmt(track["length_m"]), "width": fmt(track["vehicle_width_m"]),
            "lanes": [{"name": ln["name"], "width": fmt(ln["width_m"]),
                       "x": f"{fmt(ln['x_start_m'])}-{fmt(ln['x_end_m'])}", "right": fmt(ln["right_m"]),
                       "left": fmt(ln["left_m"])} for ln in track["lanes"]],
            "speed_mode": lc["speed_mode"], "driver": {k: fmt(v) for k, v in d.items()},
            "ladder_text": f"{fmt(lc['ladder']['start_kph'])} km/h up by {fmt(lc['ladder']['step_kph'])} km/h "
                           f"(at most {fmt(lc['ladder']['max_kph'])} km/h)",
            "ladder": ladder, "runs": runs_table, "comparisons": comparisons,
            "figures": [{"caption": c, "svg": svg_markup(s)} for c, s in figs]}
