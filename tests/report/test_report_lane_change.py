"""The report's closed-loop lane-change section from a short ISO 3888-2 ladder on disk."""

import pandas as pd
from bs4 import BeautifulSoup

from ivdc_bench.report.render import build_context, render_report


def test_section_tables_and_figures(lane_change_run_dir):
    ctx = build_context(lane_change_run_dir)
    lc = ctx["lane_change"]
    ladders = pd.read_csv(lane_change_run_dir / "tables" / "lane_change.csv")
    assert len(lc["ladder"].rows) == len(ladders) == 4          # two cases x two roads
    runs = pd.read_csv(lane_change_run_dir / "tables" / "lane_change_runs.csv")
    assert len(lc["runs"].rows) == len(runs)
    assert [ln["name"] for ln in lc["lanes"]] == ["1 entry lane", "3 offset lane", "5 exit lane"]
    assert len(lc["figures"]) == 2 and all("<svg" in f["svg"] for f in lc["figures"])
    assert ctx["missing_notes"] == []


def test_ladder_table_shows_the_highest_passed_speed(lane_change_run_dir):
    soup = BeautifulSoup(render_report(lane_change_run_dir), "html.parser")
    table = soup.select_one("#table-lane-change-ladder")
    col = [th.get_text(strip=True) for th in table.select("thead th")].index("highest passed [km/h]")
    shown = [tr.find_all("td")[col].get_text(strip=True) for tr in table.select("tbody tr")]
    ladders = pd.read_csv(lane_change_run_dir / "tables" / "lane_change.csv")
    assert shown == [f"{v:g}" if pd.notna(v) else "\u2014" for v in ladders["highest_passed_kph"]]


def test_the_ivdc_and_the_uncontrolled_car_side_by_side(lane_change_run_dir):
    """One line per road: the IVDC's (afs_dyc) highest passed speed beside the controller-off car's."""
    lines = build_context(lane_change_run_dir)["lane_change"]["comparisons"]
    ladders = pd.read_csv(lane_change_run_dir / "tables" / "lane_change.csv")
    assert len(lines) == ladders["mu"].nunique() == 2
    for line, mu in zip(lines, sorted(ladders["mu"].unique(), reverse=True)):
        ivdc = ladders[(ladders["case"] == "afs_dyc") & (ladders["mu"] == mu)]["highest_passed_kph"].iloc[0]
        at = "no speed of the ladder" if pd.isna(ivdc) else f"{ivdc:g} km/h"
        assert line.startswith(f"mu {mu:g}: the IVDC car gets through at {at}")
