"""The numerical verification's rules on constructed numbers (ivdc_bench.procedures.uncertainty): the
uncertainty and the observed order, the tolerances, marginal SwD runs on both sides of each
limit, the verdict states and their exit codes with NOT COMPLIANT's precedence."""

import math
from pathlib import Path

import pytest

from ivdc_bench.cli.exit_codes import EXIT_FAIL, EXIT_MARGINAL, EXIT_NOT_COMPLIANT, EXIT_PASS, verdict_exit_code
from ivdc_bench.config import load_config
from ivdc_bench.procedures import uncertainty as unc
from ivdc_bench.procedures.swd import plan_amplitudes
from ivdc_bench.procedures.verdict import verdict
from ivdc_bench.procedures.verification import refined_settings
from ivdc_bench.regulation import compliance
from ivdc_bench.results.summary import Summary
from ivdc_bench.sim.handwheel import step_counts
from ivdc_bench.sim.simulate import Settings

REPO = Path(__file__).resolve().parents[2]
FMVSS = REPO / "configs" / "fmvss126.yaml"
QUICK = REPO / "configs" / "quick.yaml"
LIMITS = unc.SwdLimits(35.0, 20.0)


def levels(m0, c, p, dt=1e-3):
    """m = m0 + c dt^p at dt, dt/2, dt/4."""
    return [m0 + c * (dt / d) ** p for d in (1, 2, 4)]


def test_observed_order_is_2_on_m0_plus_c_dt_squared():
    c1, c2 = unc.changes(levels(-20.84, 3.0e4, 2))
    assert unc.observed_order(c1, c2) == pytest.approx(2.0, abs=1e-9)


@pytest.mark.parametrize("p", [1, 2, 3])
def test_observed_order_of_a_power_law_is_its_exponent(p):
    c1, c2 = unc.changes(levels(-20.84, 3.0e4, p))
    assert unc.observed_order(c1, c2) == pytest.approx(p, abs=1e-6)


def test_the_uncertainty_is_the_dt_to_dt2_change_whatever_the_levels():
    values = levels(-20.84, 3.0e5, 2)            # m(dt) = m0 + 0.3, m(dt/2) = m0 + 0.075
    assert unc.uncertainty(values) == pytest.approx(0.225)
    assert unc.uncertainty(values[:2]) == pytest.approx(0.225)
    assert unc.changes(values[:2]) == (pytest.approx(0.225), None)


@pytest.mark.parametrize("c1, c2", [(0.0, 0.1), (0.1, 0.0), (None, 0.1), (0.1, None), (math.nan, 0.1), (0.0, 0.0)])
def test_the_observed_order_is_nan_when_undefined(c1, c2):
    assert math.isnan(unc.observed_order(c1, c2))


def test_unc_column_keeps_the_unit_last():
    assert unc.unc_column("peak_yaw_rate_deg_s") == "peak_yaw_rate_unc_deg_s"
    assert unc.unc_column("ratio_1_pct") == "ratio_1_unc_pct"
    assert unc.unc_column("displacement_m") == "displacement_unc_m"
    assert unc.unc_column("a_regression_deg") == "a_regression_unc_deg"
    assert unc.unc_column("window_ratio_to_bound") == "window_ratio_to_bound_unc"


def test_default_tolerances_are_the_issues():
    swd = {m.key: m for m in unc.METRICS["swd"]}
    assert swd["peak_yaw_rate_deg_s"].tolerance(-20.0) == pytest.approx(0.2)      # 1 % relative
    assert swd["ratio_1_pct"].tolerance(80.0) == 0.1                                # 0.1 percentage points
    assert swd["displacement_m"].tolerance(2.5) == 0.005                            # 5 mm
    dlc = {m.key: m for m in unc.METRICS["dlc"]}
    assert dlc["rmse_yaw_rate_deg_s"].tolerance(0.5) == 0.01                        # the absolute floor
    assert dlc["rmse_yaw_rate_deg_s"].tolerance(20.0) == pytest.approx(0.2)


def test_tolerance_overrides_replace_only_what_they_give():
    metrics = unc.with_tolerances({"ratio_1_pct": {"abs": 0.5}, "displacement_m": {"rel": 0.01}})
    swd = {m.key: m for m in metrics["swd"]}
    assert swd["ratio_1_pct"].abs_tol == 0.5 and swd["ratio_1_pct"].rel_tol == 0.0
    assert swd["displacement_m"].tolerance(2.0) == pytest.approx(0.02)
    assert swd["ratio_175_pct"] == {m.key: m for m in unc.METRICS["swd"]}["ratio_175_pct"]


def test_a_run_beyond_a_tolerance_needs_dt4_and_its_lines_say_so():
    dt = {"run_id": "r", "peak_yaw_rate_deg_s": -20.0, "displacement_m": 2.000, "outcome": "ok", "passed": True}
    within = {**dt, "displacement_m": 2.004}
    beyond = {**dt, "displacement_m": 2.006}
    assert not unc.needs_finer(unc.run_lines("swd", [dt, within]))
    lines = unc.run_lines("swd", [dt, beyond])
    assert unc.needs_finer(lines)
    disp = next(ln for ln in lines if ln["metric"] == "displacement_m")
    assert disp["change_1"] == pytest.approx(0.006) and disp["tolerance"] == 0.005 and not disp["within_tolerance"]
    assert {ln["metric"] for ln in lines} == {"peak_yaw_rate_deg_s", "displacement_m", "outcome", "passed"}


def test_an_outcome_that_differs_between_levels_is_reported_and_needs_dt4():
    rows = [{"run_id": "dlc_none", "rmse_yaw_rate_deg_s": 24.7, "outcome": "ok"},
            {"run_id": "dlc_none", "rmse_yaw_rate_deg_s": 24.7, "outcome": "spin-out"}]
    lines = unc.run_lines("dlc", rows)
    assert unc.needs_finer(lines)
    col = unc.annotation(lines, 2)
    assert col["outcome_depends_on_step"] is True and col["verify_levels"] == 2
    assert col["rmse_yaw_rate_unc_deg_s"] == 0.0


def test_a_metric_lost_at_one_level_is_not_within_tolerance():
    lines = unc.run_lines("swd", [{"run_id": "r", "ratio_1_pct": 10.0}, {"run_id": "r", "ratio_1_pct": None}])
    assert lines[0]["change_1"] is None and not lines[0]["within_tolerance"]


def _row(ratio_1=5.0, ratio_175=2.0, disp=2.5, u_ratio=0.0, u_disp=0.0, applies=True):
    return {"ratio_1_pct": ratio_1, "ratio_175_pct": ratio_175, "displacement_m": disp,
            "displacement_limit_m": 1.83, "responsiveness_applies": applies,
            "ratio_1_unc_pct": u_ratio, "ratio_175_unc_pct": u_ratio, "displacement_unc_m": u_disp}


@pytest.mark.parametrize("row, is_marginal, words", [
    (_row(ratio_1=34.99, u_ratio=0.02), True, "ratio 1.00 s"),        # passes by less than u
    (_row(ratio_1=35.01, u_ratio=0.02), True, "ratio 1.00 s"),        # fails by less than u
    (_row(ratio_1=34.90, u_ratio=0.02), False, None),                 # passes by more than u
    (_row(ratio_1=35.10, u_ratio=0.02), False, None),                 # fails by more than u
    (_row(ratio_175=19.99, u_ratio=0.02), True, "ratio 1.75 s"),
    (_row(ratio_175=20.01, u_ratio=0.02), True, "ratio 1.75 s"),
    (_row(ratio_175=19.90, u_ratio=0.02), False, None),
    (_row(disp=1.835, u_disp=0.01), True, "displacement"),
    (_row(disp=1.825, u_disp=0.01), True, "displacement"),
    (_row(disp=1.850, u_disp=0.01), False, None),
    (_row(disp=1.835, u_disp=0.01, applies=False), False, None),      # responsiveness does not judge it
    (_row(ratio_1=34.5, u_ratio=0.5), False, None),                   # |margin| = u: not smaller
])
def test_marginal_on_both_sides_of_each_limit(row, is_marginal, words):
    got, reason = unc.marginal(row, LIMITS)
    assert got is is_marginal
    assert (reason is None) if words is None else (words in reason and "within the uncertainty" in reason)


def test_pass_or_fail_depending_on_the_step_is_marginal():
    got, reason = unc.marginal(_row(), LIMITS, [True, False])
    assert got and "pass/fail depends on the step (pass at dt, fail at dt/2)" in reason
    assert unc.marginal(_row(), LIMITS, [True, True, True]) == (False, None)


def test_limits_are_the_regulations():
    assert unc.swd_limits("fmvss126") == LIMITS and unc.swd_limits("unece-r140") == LIMITS


@pytest.mark.parametrize("rows, state", [
    ([{"passed": True}, {"passed": True}], "pass"),
    ([{"passed": True}, {"passed": True, "marginal": True}], "marginal"),
    ([{"passed": True}, {"passed": False, "marginal": True}], "marginal"),       # fails, but within its uncertainty
    ([{"passed": False}, {"passed": True, "marginal": True}], "fail"),           # a clear failure wins
    ([{"passed": None}], "fail"),                                               # not judged: fails
])
def test_series_state(rows, state):
    assert unc.series_state(rows) == state


def _summary(cfg, rows, verified=True, a_deg=30.0):
    swd_cfg = cfg.procedures.swd
    n = len(plan_amplitudes(swd_cfg, a_deg)) * len(swd_cfg.directions)
    rows = [{"run_id": f"swd_controlled_ccw_{k:02d}", "vehicle": "controlled", "passed": True} for k in range(n)
            if k >= len(rows)] + rows
    n_pass = sum(r["passed"] is True for r in rows)
    return {"regulation": cfg.regulation, "controller": {"enabled": True, "mode": "actuate", "dyc_enabled": True},
            "swd": {"a_deg": a_deg, "amplitudes_deg": plan_amplitudes(swd_cfg, a_deg), "verdicts": {"controlled": {
                "passed": n_pass == n, "n_passed": n_pass, "n_runs": n,
                "first_failing_run_id": next((r["run_id"] for r in rows if not r["passed"]), None)}}},
            "tables": {"swd": rows}, "verification": {"enabled": verified}}


def _verdict(path, rows, verified=True):
    cfg = load_config(path).config
    return verdict(Summary.from_dict(_summary(cfg, rows, verified)), cfg.procedures.swd, cfg)


MARGINAL_PASS = {"run_id": "swd_controlled_ccw_09", "vehicle": "controlled", "passed": True, "marginal": True}
MARGINAL_FAIL = {"run_id": "swd_controlled_ccw_10", "vehicle": "controlled", "passed": False, "marginal": True}
CLEAR_FAIL = {"run_id": "swd_controlled_ccw_11", "vehicle": "controlled", "passed": False, "marginal": False}


def test_marginal_runs_make_the_verdict_marginal_exit_5():
    v = _verdict(FMVSS, [MARGINAL_PASS, {**MARGINAL_PASS, "run_id": "swd_controlled_cw_09"}])
    assert v["state"] == "marginal" and v["passed"] is True and verdict_exit_code(v, False) == EXIT_MARGINAL == 5
    assert v["text"] == ("MARGINAL: the controlled vehicle passes 32 of 32 sine-with-dwell runs, 2 within the "
                         "numerical uncertainty of a limit (fmvss126)")
    assert v["marginal_runs"] == ["swd_controlled_ccw_09", "swd_controlled_cw_09"]
    assert verdict_exit_code(v, True) == EXIT_PASS                         # --no-gate


def test_a_failing_run_within_its_uncertainty_is_marginal_not_fail():
    v = _verdict(FMVSS, [MARGINAL_FAIL])
    assert v["state"] == "marginal" and v["passed"] is False and verdict_exit_code(v, False) == EXIT_MARGINAL
    assert v["text"].startswith("MARGINAL: the controlled vehicle fails 1 of 32 sine-with-dwell runs")


def test_a_clear_failure_fails_even_beside_marginal_runs():
    v = _verdict(FMVSS, [MARGINAL_PASS, CLEAR_FAIL])
    assert v["state"] == "fail" and verdict_exit_code(v, False) == EXIT_FAIL
    assert v["text"].startswith("FAIL: ") and "1 within the numerical uncertainty of a limit" in v["text"]


def test_verified_without_marginal_runs_passes_and_says_so():
    v = _verdict(FMVSS, [])
    assert v["state"] == "pass" and verdict_exit_code(v, False) == EXIT_PASS
    assert v["text"].endswith("runs, none within the numerical uncertainty of a limit (fmvss126)")


def test_not_verified_says_so_and_ignores_marginal_flags():
    v = _verdict(FMVSS, [MARGINAL_PASS], verified=False)
    assert v["state"] == "pass" and "numerics not verified" in v["text"] and v["numerics_verified"] is False


def test_not_compliant_takes_precedence_over_marginal():
    v = _verdict(QUICK, [MARGINAL_PASS])
    assert v["state"] == "not-compliant" and verdict_exit_code(v, False) == EXIT_NOT_COMPLIANT
    assert v["text"].startswith("NOT COMPLIANT: MARGINAL on a reduced procedure: the controlled vehicle passes")
    assert compliance.verdict_state(True, True, ["a reason"], marginal=True) == "not-compliant"
    assert compliance.verdict_state(False, True, [], marginal=True) == "not-gated"


def test_worst_changes_and_observed_orders_summarise_the_lines():
    series = [levels(5.0, 1e5, 2), levels(5.0, 4e5, 1)]
    rows = [[{"run_id": f"r{k}", "ratio_1_pct": x} for x in v] for k, v in enumerate(series)]
    lines = [ln for r in rows for ln in unc.run_lines("swd", r)]
    worst = unc.worst_changes(lines)["swd"]["ratio_1_pct"]
    assert worst["run_id"] == "r1" and worst["change"] == pytest.approx(200.0) and worst["within_tolerance"] is False
    orders = unc.observed_orders(lines)["swd"]["ratio_1_pct"]
    assert orders["n"] == 2 and orders["min"] == pytest.approx(1.0) and orders["max"] == pytest.approx(2.0)


@pytest.mark.parametrize("period", [None, 1e-3, 2e-3])
def test_the_finer_steps_change_only_the_plants_step(period):
    base = Settings(dt_s=1e-3, controller_period_s=period, output_rate_hz=200.0)
    _, n1, every1, ctrl1, out1 = step_counts(3.0, base)
    for divisor in (2, 4):
        fine = refined_settings(base, divisor)
        dt, n, every, ctrl, out = step_counts(3.0, fine)
        assert dt == pytest.approx(1e-3 / divisor) and n == n1 * divisor
        assert out == out1 and every * dt == pytest.approx(every1 * 1e-3)          # the same record
        assert ctrl * dt == pytest.approx(ctrl1 * 1e-3)                           # the same ECU period
        assert fine._replace(dt_s=base.dt_s, controller_period_s=base.controller_period_s) == base
