"""The report's section of the thesis's double lane change (Table 5.3): tables, findings, and the
cases' time histories (drawn in the browser: :mod:`~ivdc_bench.report.run_views`)."""

from __future__ import annotations

from typing import Optional

from ..procedures import uncertainty as unc
from ..procedures.metrics import SETTLE_CRITERION
from .building import (
    TABLE_DIGITS,
    Cell,
    Page,
    explorer_link,
    field,
    fmt,
    holds_cell,
    make_table,
    outcome_cell,
    with_uncertainties,
)
from .labels import actuators_title, case_title
from .run_views import run_view

#: The DLC section's views of its cases, in order: (kind, caption).
DLC_VIEWS = (("yaw-rate", "Yaw rate vs desired yaw rate, one chart per case"),
             ("side-slip", "Side slip with the bounds of eq. 4.7, one chart per case"),
             ("phase-plane", "Phase plane with the stable region of eq. 4.8, one chart per case"),
             ("trajectory", "Trajectory of every case"),
             ("brakes", "Brake torques (DYC through the brake actuator), one chart per case"),
             ("road-wheel", "AFS correction, one chart per case"))


def _outcome_by_step(r) -> Cell:
    """Whether a verified DLC run's outcome is the same at every step it was run at."""
    if r.get("outcome_depends_on_step"):
        return Cell(unc.OUTCOME_DEPENDS, "fail")
    return Cell("same at every step", "ok")


def dlc_section(page: Page) -> Optional[dict]:
    dlc = page.summary.block("dlc")
    if not dlc:
        return None
    tables = page.summary.tables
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
    columns = [
        ("run", field("run_id")), ("case", field("case")), ("AFS acts", field("afs_actuated")),
        ("DYC acts", field("dyc_actuated")), ("RMSE yaw rate [deg/s]", field("rmse_yaw_rate_deg_s")),
        ("RMSE side slip [deg]", field("rmse_side_slip_deg")),
        ("max |side slip| [deg]", field("max_abs_side_slip_deg")),
        ("brake guard acted [s]", field("brake_reallocated_s")),
        ("final y [m]", field("final_lateral_position_m")), ("final heading [deg]", field("final_heading_deg")),
        ("outcome", lambda r: outcome_cell(r.get("outcome"))), ("event at [s]", field("event_time_s")),
        ("end |yaw rate| max [deg/s]", field("settle_max_abs_yaw_rate_deg_s")),
        ("end |side slip| max [deg]", field("settle_max_abs_side_slip_deg")),
        ("not settled because", lambda r: r.get("settle_reason") or None)]
    if any((r.get("verify_levels") or 1) > 1 for r in rows):
        columns.append(("outcome by step", _outcome_by_step))
    ours = make_table("DLC runs on our plant: the judged metrics (with their numerical uncertainty when verified), "
                      "outcome and end state", with_uncertainties(columns, rows, TABLE_DIGITS),
                      rows, id="table-dlc", significant_digits=TABLE_DIGITS, row_link=explorer_link("dlc"))
    findings = [{"thesis": f.get("thesis", f.get("finding")), "ours": f.get("ours", ""),
                 "tolerance": f.get("tolerance"), "holds": holds_cell(f.get("holds"))}
                for f in dlc.get("findings", [])]
    mu = dlc.get("mu")
    run_ids = [r["run_id"] for r in rows if r.get("run_id")]
    views = [run_view(kind, "dlc", run_ids, caption) for kind, caption in DLC_VIEWS] if run_ids else []
    return {"dlc": dlc, "thesis_table": thesis, "table": ours, "findings": findings,
            "amplitude": fmt(dlc.get("amplitude_deg")), "speed": fmt(dlc.get("speed_kph")), "mu": fmt(mu),
            "settle_criterion": SETTLE_CRITERION,
            "views": views, "cases": ", ".join(f"{case_title(r.get('case'))} ({r.get('case')})" for r in rows)}
