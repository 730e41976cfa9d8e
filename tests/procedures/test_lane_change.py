"""The closed-loop lane change end to end: a short ISO 3888-2 ladder through the CLI, its tables
and time series, reproducibility, the time step, and bad track configs as one-line errors."""

import json
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from ivdc_bench import results
from ivdc_bench.cli.commands import cli
from ivdc_bench.config import load_config
from ivdc_bench.errors import ConfigError
from ivdc_bench.procedures.context import context_from_config
from ivdc_bench.procedures.lane_change import run_lane_change

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
ISO2 = str(CONFIGS / "iso3888_2.yaml")
#: A short ladder: two cases on the dry road from 48 km/h by 4 km/h (a few seconds).
SHORT = ["procedures.lane_change.ladder.start_kph=48", "procedures.lane_change.ladder.step_kph=4",
         "procedures.lane_change.ladder.max_kph=64", "procedures.lane_change.cases=[none,afs_dyc]",
         "procedures.lane_change.mu=[0.9]"]


def _ladders(overrides=()):
    cfg = load_config(ISO2, [*SHORT, *overrides]).config
    _, rows, ladders, _ = run_lane_change(context_from_config(cfg), cfg.procedures.lane_change, cfg.vehicle.body)
    return rows, ladders


def test_run_writes_the_ladder_tables_and_the_kept_runs(tmp_path):
    out = tmp_path / "iso2"
    args = ["run", ISO2, "-o", str(out), "--quiet", "--no-report"]
    for s in SHORT:
        args += ["--set", s]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    ladders = pd.read_csv(out / "tables" / "lane_change.csv")
    runs = pd.read_csv(out / "tables" / "lane_change_runs.csv")
    assert list(ladders["case"]) == ["none", "afs_dyc"]
    for _, lad in ladders.iterrows():
        mine = runs[runs["case"] == lad["case"]].sort_values("speed_kph")
        assert mine["speed_kph"].iloc[0] == 48
        # the ladder stops at its second consecutive failure, its result the highest pass before
        fails = (~mine["passed"]).astype(int).tolist()
        assert fails[-2:] == [1, 1] or mine["speed_kph"].iloc[-1] == 64
        passed = mine[mine["passed"]]["speed_kph"]
        assert (lad["highest_passed_kph"] == passed.max()) if len(passed) else pd.isna(lad["highest_passed_kph"])
        assert len(results.read_timeseries(out, "lane_change", lad["best_run_id"])) > 100
    summary = json.loads((out / "summary.json").read_text())
    assert summary["lane_change"]["track"]["length_m"] == pytest.approx(61.0)
    assert summary["verdict"]["gated"] is False


def test_ladder_is_reproducible_run_to_run():
    (rows_a, lad_a), (rows_b, lad_b) = _ladders(), _ladders()
    pd.testing.assert_frame_equal(pd.DataFrame(rows_a), pd.DataFrame(rows_b), check_exact=True)
    pd.testing.assert_frame_equal(pd.DataFrame(lad_a), pd.DataFrame(lad_b), check_exact=True)


@pytest.mark.slow
def test_halving_the_time_step_keeps_the_highest_passed_speed():
    _, coarse = _ladders()
    _, fine = _ladders(["simulation.dt_s=0.0005"])
    assert [r["highest_passed_kph"] for r in coarse] == [r["highest_passed_kph"] for r in fine]


@pytest.mark.parametrize("override, key, words", [
    ("procedures.lane_change.track.sections=[{name: a, length_m: 5}, {name: b, length_m: 5}, "
     "{name: c, length_m: 5, lane_width_per_vehicle_width: 1}]", "procedures.lane_change.track.sections",
     "first section"),
    ("procedures.lane_change.ladder.max_kph=10", "procedures.lane_change.ladder.max_kph", "start_kph"),
    ("procedures.lane_change.speed_mode=brake", "procedures.lane_change.speed_mode", ""),
    ("procedures.lane_change.driver.understeer_gradient_deg_per_g=30",
     "procedures.lane_change.driver.understeer_gradient_deg_per_g", "[0, 20]"),
])
def test_bad_lane_change_configs_are_one_line_errors(override, key, words):
    with pytest.raises(ConfigError) as info:
        load_config(ISO2, [override])
    found = info.value.problems
    assert any(k == key and words in m for _, k, m in found), found
