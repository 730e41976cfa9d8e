"""The DLC cases on our plant: judged up to a spin, ground speed, settled or not, and the findings
with their tolerances."""

import math

import numpy as np
import pytest

from ivdc_bench.procedures.context import context_from_config
from ivdc_bench.procedures.dlc import run_dlc
from ivdc_bench.procedures.metrics import OUTCOME_NOT_SETTLED
from ivdc_bench.thesis.comparison import dlc_comparison, dlc_findings
from ivdc_bench.units import KPH


@pytest.fixture(scope="module")
def ctx(default_config):
    return context_from_config(default_config)


@pytest.fixture(scope="module")
def dlc(ctx, default_config):
    return run_dlc(ctx, default_config.procedures.dlc)


def test_a_spinning_case_is_judged_up_to_its_spin(dlc):
    response, rows = dlc
    spun = [(i, r) for i, r in enumerate(rows) if r["outcome"] == "spin-out"]
    assert spun, "the uncontrolled DLC spins on the default plant"
    for i, r in spun:
        assert math.isfinite(r["event_time_s"]) and r["judged_until_s"] < r["event_time_s"]
        run = response.run(i)
        before = run["time_s"] < r["event_time_s"]
        speed = np.hypot(run["vx_mps"], run["vy_mps"])[before]
        assert r["mean_speed_kph"] == pytest.approx(np.mean(speed) / KPH)
    for r in rows:
        if not math.isfinite(r["event_time_s"]):
            assert r["judged_until_s"] == pytest.approx(r["end_of_steer_s"] + 2.78, abs=0.01)


def test_speed_is_the_ground_speed(dlc):
    response, rows = dlc
    for i, r in enumerate(rows):
        run = response.run(i)
        keep = run["time_s"] <= r["judged_until_s"]
        assert r["mean_speed_kph"] == pytest.approx(np.mean(np.hypot(run["vx_mps"], run["vy_mps"])[keep]) / KPH)


def test_outcome_is_ok_only_when_settled(dlc):
    _, rows = dlc
    for r in rows:
        assert r["outcome"] in ("ok", "spin-out", "diverged", OUTCOME_NOT_SETTLED)
        assert "final_lateral_position_m" in r and math.isfinite(r["final_lateral_position_m"])
        if r["outcome"] == "ok":
            assert r["settled"] and r["settle_reason"] == ""
            assert r["settle_max_abs_side_slip_deg"] <= r["side_slip_bound_deg"]
        if r["outcome"] == OUTCOME_NOT_SETTLED:
            assert not r["settled"] and r["settle_reason"]


def test_a_run_ending_with_the_steer_is_not_settled(ctx, default_config):
    cfg = default_config.procedures.dlc.model_copy(update={"end_s": 7.5, "cases": ["afs_dyc"]})
    _, (row,) = run_dlc(ctx, cfg)
    assert row["outcome"] in (OUTCOME_NOT_SETTLED, "spin-out")
    assert not row["settled"] and "after the steer" in row["settle_reason"]


def test_findings_state_their_tolerance(dlc):
    _, rows = dlc
    out = dlc_findings(rows)
    assert out and all(f["tolerance"] for f in out)
    by = {f["finding"]: f for f in out}
    assert by["afs_beats_dyc_on_yaw"]["tolerance"] == "sign"
    assert by["all_stabilize"]["tolerance"].startswith("outcome: ok")
    ours = {r["case"]: r for r in rows}
    assert by["all_stabilize"]["holds"] == all(ours[c]["outcome"] == "ok" for c in ("afs", "dyc", "afs_dyc"))
    # a case that does not settle does not stabilize
    changed = [dict(r, outcome=OUTCOME_NOT_SETTLED, settle_reason="yaw-rate amplitude not decaying")
               if r["case"] == "dyc" else r for r in rows]
    f = {f["finding"]: f for f in dlc_findings(changed)}["all_stabilize"]
    assert f["holds"] is False and "not decaying" in f["ours"]


def test_comparison_reports_the_spin_time_and_final_offset(dlc):
    _, rows = dlc
    ours = [r for r in dlc_comparison(rows) if r["source"] == "ivdc-bench"]
    assert len(ours) == len(rows)
    assert all({"event_time_s", "judged_until_s", "final_lateral_position_m"} <= set(r) for r in ours)
