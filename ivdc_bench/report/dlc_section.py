"""The report's section of the thesis's double lane change (Table 5.3): tables, findings, figures."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from ..metrics import SETTLE_CRITERION
from . import dlc_figures
from .building import TABLE_DIGITS, explorer_link, field, fmt, holds_cell, make_table, outcome_cell, read_series
from .labels import actuators_title
from .plotting import svg_markup


def dlc_section(run_dir: Path, summary: dict, notes: list) -> Optional[dict]:
    dlc = summary.get("dlc")
    if not dlc:
        return None
    tables = summary.get("tables", {})
    rows = tables.get("dlc", [])
    thesis = make_table(
        "Table 5.3 beside ours: RMSE by eq. 4.37, mean ground speed and max lateral acceleration over the run, "
        "up to the spin where the run spins",
        [("source", field("source")), ("case", field("case")),
         ("AFS / DYC", lambda r: actuators_title(r.get("afs_dyc"))),
         ("RMSE yaw rate [deg/s]", field("rmse_yaw_rate_deg_s")), ("RMSE side slip [deg]", field("rmse_side_slip_deg")),
         ("RMSE side-slip estimator [deg]", field("rmse_side_slip_estimator_deg")),
         ("RMSE side-slip-rate estimator [deg/s]", field("rmse_side_slip_rate_estimator_deg_s")),
         ("mean speed [km/h]", field("mean_speed_kph")), ("max |a_y| [g]", field("max_abs_ay_g")),
         ("outcome", lambda r: outcome_cell(r.get("outcome"))), ("spin at [s]", field("event_time_s")),
         ("final y [m]", field("final_lateral_position_m"))],
        tables.get("dlc_thesis", []), id="table-dlc-thesis",
        significant_digits=TABLE_DIGITS, row_class=lambda r: f"src-{r.get('source')}")
    ours = make_table(
        "DLC runs on our plant: outcome and end state",
        [("run", field("run_id")), ("case", field("case")), ("AFS acts", field("afs_actuated")),
         ("DYC acts", field("dyc_actuated")), ("max |side slip| [deg]", field("max_abs_side_slip_deg")),
         ("final y [m]", field("final_lateral_position_m")), ("final heading [deg]", field("final_heading_deg")),
         ("outcome", lambda r: outcome_cell(r.get("outcome"))), ("event at [s]", field("event_time_s")),
         ("end |yaw rate| max [deg/s]", field("settle_max_abs_yaw_rate_deg_s")),
         ("end |side slip| max [deg]", field("settle_max_abs_side_slip_deg")),
         ("not settled because", lambda r: r.get("settle_reason") or None)],
        rows, id="table-dlc", significant_digits=TABLE_DIGITS, row_link=explorer_link("dlc"))
    findings = [{"thesis": f.get("thesis", f.get("finding")), "ours": f.get("ours", ""),
                 "tolerance": f.get("tolerance"), "holds": holds_cell(f.get("holds"))}
                for f in dlc.get("findings", [])]
    cases, case_rows = {}, {}
    for r in rows:
        ts = read_series(run_dir, "dlc", r["run_id"], notes)
        if ts is not None:
            cases[r["case"]], case_rows[r["case"]] = ts, r
    mu = dlc.get("mu")
    max_angle = (summary.get("controller") or {}).get("afs_max_angle_deg")
    figs = [
        ("Yaw rate vs desired yaw rate", dlc_figures.dlc_yaw_rate(cases, case_rows)),
        ("Side slip with the bounds of eq. 4.7", dlc_figures.dlc_side_slip(cases, mu, case_rows)),
        ("Phase plane with the stable region of eq. 4.8", dlc_figures.dlc_phase_plane(cases, case_rows)),
        ("Trajectory", dlc_figures.dlc_trajectory(cases, case_rows)),
        ("Brake torques", dlc_figures.dlc_brake_torques(cases, case_rows)),
        ("AFS correction", dlc_figures.dlc_afs_correction(cases, case_rows, max_angle)),
    ] if cases else []
    return {"dlc": dlc, "thesis_table": thesis, "table": ours, "findings": findings,
            "amplitude": fmt(dlc.get("amplitude_deg")), "speed": fmt(dlc.get("speed_kph")), "mu": fmt(mu),
            "settle_criterion": SETTLE_CRITERION,
            "figures": [{"caption": c, "svg": svg_markup(s)} for c, s in figs]}
