"""ivdc-bench compare: the metric judgement, the effort integrals, the tolerances file, the CLI gate."""

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from ivdc_bench import results
from ivdc_bench.cli.commands import cli
from ivdc_bench.errors import ConfigError
from ivdc_bench.results import regression_gate as compare
from ivdc_bench.units import DEG

REPO = Path(__file__).resolve().parents[2]
QUICK = str(REPO / "configs" / "quick.yaml")
# One controlled SwD run at 270 deg (A fixed) and the AFS + DYC lane change: cheap, both tables.
SMALL = ["--set", "procedures.sis=null", "--set", "procedures.swd.amplitude_deg=30",
         "--set", "procedures.swd.fixed_amplitudes_deg=[270]", "--set", "procedures.swd.directions=[ccw]",
         "--set", "procedures.swd.vehicles=[controlled]", "--set", "procedures.dlc.cases=[afs_dyc]",
         "--no-report", "--no-gate", "-q"]
# Both runs on the thesis's controller setting: Appendix A's gains against Table 4.1's.
THESIS = ["--set", f"controller={REPO / 'configs' / 'controllers' / 'ivdc_thesis.yaml'}"]
SMALL = SMALL + THESIS
#: The worse controller of the gate's test: the same setting with its AFS off (the brakes alone).
NO_AFS = ["--set", "controller.afs.enabled=false"]


@pytest.mark.parametrize("worse, a, b, status", [
    ("higher", 10.0, 10.5, compare.WITHIN),       # tolerance max(1, 0.1 * 10) = 1
    ("higher", 10.0, 11.5, compare.REGRESSION),
    ("higher", 10.0, 8.0, compare.BETTER),
    ("lower", 10.0, 8.0, compare.REGRESSION),
    ("lower", 10.0, 12.0, compare.BETTER),
    ("change", 10.0, 8.5, compare.REGRESSION),
    ("change", 10.0, 10.9, compare.WITHIN),
    ("none", 10.0, 20.0, compare.CHANGED),
    ("higher", 10.0, 10.0, compare.SAME),
])
def test_judge_by_direction_and_tolerance(worse, a, b, status):
    m = compare.Metric("x", "-", worse, abs_tol=1.0, rel_tol=0.1)
    d, tol, got = compare.judge(m, a, b)
    assert got == status
    assert d == pytest.approx(b - a)


def test_tolerance_is_the_larger_of_absolute_and_relative():
    m = compare.Metric("x", "-", "higher", abs_tol=0.5, rel_tol=0.1)
    assert m.tolerance(2.0) == 0.5 and m.tolerance(-20.0) == pytest.approx(2.0)
    assert compare.judge(m, 20.0, 21.9)[2] == compare.WITHIN and compare.judge(m, 20.0, 22.1)[2] == compare.REGRESSION


def test_a_value_lost_in_b_regresses_unless_the_metric_only_informs():
    assert compare.judge(compare.Metric("x", "-", "higher"), 1.0, None)[2] == compare.REGRESSION
    assert compare.judge(compare.Metric("x", "-", "none"), 1.0, float("nan"))[2] == compare.CHANGED
    assert compare.judge(compare.Metric("x", "-", "higher"), None, None)[2] == compare.SAME


def test_effort_integrals_closed_form():
    # 100 N m on each wheel for 2 s at 20 m/s on a 0.4 m wheel: 4 * 100 * 20 / 0.4 * 2 = 40 kJ;
    # an AFS triangle of 2 deg peak over 2 s: integral 2 deg s, largest 2 deg.
    t = np.linspace(0.0, 2.0, 2001)
    afs = np.interp(t, [0.0, 1.0, 2.0], [0.0, 2.0 * DEG, 0.0])
    frame = pd.DataFrame({"time_s": t, "vx_mps": np.full_like(t, 20.0), "afs_correction_rad": -afs,
                          **{f"brake_{w}_nm": np.full_like(t, 100.0) for w in ("lf", "rf", "lr", "rr")}})
    e = compare.effort(frame, 0.4)
    assert e["brake_energy_kj"] == pytest.approx(40.0)
    assert e["afs_max_deg"] == pytest.approx(2.0)
    assert e["afs_integral_deg_s"] == pytest.approx(2.0, rel=1e-6)


def test_tolerances_file_overrides_defaults(tmp_path):
    f = tmp_path / "tol.yaml"
    f.write_text("ratio_1_pct: {abs: 0.25}\npeak_yaw_rate_deg_s: {worse: change, rel: 0.02}\n")
    metrics = compare.load_tolerances(f)
    swd = {m.key: m for m in metrics["swd"]}
    assert swd["ratio_1_pct"].abs_tol == 0.25 and swd["ratio_1_pct"].worse == "higher"
    assert swd["peak_yaw_rate_deg_s"].worse == "change" and swd["peak_yaw_rate_deg_s"].rel_tol == 0.02
    assert swd["ratio_175_pct"] == {m.key: m for m in compare.METRICS["swd"]}["ratio_175_pct"]


@pytest.mark.parametrize("text, key, words", [
    ("ratio_9_pct: {abs: 1}\n", "ratio_9_pct", "unknown metric"),
    ("ratio_1_pct: {abs: -1}\n", "ratio_1_pct.abs", "greater than or equal to 0"),
    ("ratio_1_pct: {worse: up}\n", "ratio_1_pct.worse", "'higher'"),
    ("ratio_1_pct: {absolute: 1}\n", "ratio_1_pct.absolute", "Extra inputs"),
])
def test_bad_tolerances_name_the_file_and_key(tmp_path, text, key, words):
    f = tmp_path / "tol.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as err:
        compare.load_tolerances(f)
    (file, where, message), = err.value.problems
    assert file == str(f) and where == key and words in message


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("compare")
    a, b = base / "appendix_a", base / "no_afs"
    for out, extra in ((a, []), (b, NO_AFS)):
        res = CliRunner().invoke(cli, ["run", QUICK, "-o", str(out), *SMALL, *extra])
        assert res.exit_code == 0, res.output
    return a, b


def test_compare_a_run_with_itself_exits_0(two_runs, tmp_path):
    a, _ = two_runs
    res = CliRunner().invoke(cli, ["compare", str(a), str(a), "-o", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "NO REGRESSION" in res.output and "0 differ" in res.output
    table = pd.read_csv(tmp_path / "comparison.csv")
    assert set(table["status"]) == {"same"}
    assert {"ratio_1_pct", "ratio_175_pct", "displacement_m", "peak_yaw_rate_deg_s", "rmse_yaw_rate_deg_s",
            "rmse_side_slip_deg", "brake_energy_kj", "afs_max_deg"} <= set(table["metric"])
    assert "NO REGRESSION" in (tmp_path / "comparison.html").read_text()


def test_compare_two_gain_sets_lists_differences_and_gates(two_runs, tmp_path):
    a, b = two_runs
    res = CliRunner().invoke(cli, ["compare", str(a), str(b), "-o", str(tmp_path)])
    table = pd.read_csv(tmp_path / "comparison.csv")
    changed = table[table["status"] != "same"]
    assert len(changed) > 0
    dlc = table[(table["procedure"] == "dlc") & (table["metric"] == "rmse_yaw_rate_deg_s")].iloc[0]
    assert dlc["difference"] == pytest.approx(float(dlc["b"]) - float(dlc["a"])) and dlc["difference"] != 0
    # With the default tolerances, the brakes alone do the lane change worse.
    assert res.exit_code == 1, res.output
    assert "dlc dlc_afs_dyc " in res.output and "(regression)" in res.output
    # A tolerance no change can meet gates; one no change can exceed passes.
    tight, loose = tmp_path / "tight.yaml", tmp_path / "loose.yaml"
    tight.write_text("rmse_yaw_rate_deg_s: {abs: 0, rel: 0, worse: change}\n")
    loose.write_text("".join(f"{k}: {{abs: 1.0e+9, worse: none}}\n" for k in compare.METRIC_KEYS))
    res_t = CliRunner().invoke(cli, ["compare", str(a), str(b), "--tolerances", str(tight), "-o", str(tmp_path)])
    assert res_t.exit_code == 1, res_t.output
    assert "REGRESSION" in res_t.output and "rmse_yaw_rate_deg_s" in res_t.output
    res_l = CliRunner().invoke(cli, ["compare", str(a), str(b), "--tolerances", str(loose), "-o", str(tmp_path)])
    assert res_l.exit_code == 0, res_l.output


def test_compare_refuses_a_folder_that_is_not_a_run(two_runs, tmp_path):
    a, _ = two_runs
    res = CliRunner().invoke(cli, ["compare", str(a), str(tmp_path), "-o", str(tmp_path / "out")])
    assert res.exit_code == 2
    assert "not a results directory" in res.output and "Traceback" not in res.output


def test_compare_bad_tolerances_exit_2(two_runs, tmp_path):
    a, _ = two_runs
    f = tmp_path / "tol.yaml"
    f.write_text("ratio_9_pct: {abs: 1}\n")
    res = CliRunner().invoke(cli, ["compare", str(a), str(a), "--tolerances", str(f), "-o", str(tmp_path)])
    assert res.exit_code == 2 and "unknown metric" in res.output


@pytest.mark.parametrize("worse, a, b, numerical, status", [
    ("higher", 10.0, 11.5, 0.0, compare.REGRESSION),     # beyond the tolerance max(1, 0.1 * 10) = 1
    ("higher", 10.0, 11.5, 2.0, compare.WITHIN),         # within the numerical uncertainty of a run
    ("higher", 10.0, 10.5, 0.2, compare.WITHIN),         # the configured tolerance is the larger
    ("lower", 10.0, 7.5, 2.0, compare.REGRESSION),
])
def test_the_numerical_uncertainty_widens_a_tolerance(worse, a, b, numerical, status):
    m = compare.Metric("x", "-", worse, abs_tol=1.0, rel_tol=0.1)
    d, tol, got = compare.judge(m, a, b, numerical)
    assert got == status and tol == max(1.0, numerical)


def test_the_numerical_tolerance_needs_both_runs_uncertainties():
    ra, rb = {"displacement_unc_m": 0.02}, {"displacement_unc_m": 0.07}
    assert compare.numerical_tolerance("displacement_m", ra, rb) == 0.07
    assert compare.numerical_tolerance("displacement_m", ra, {}) == 0.0
    assert compare.numerical_tolerance("displacement_m", {"displacement_unc_m": None}, rb) == 0.0


@pytest.fixture(scope="module")
def verified_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare_verified") / "a"
    res = CliRunner().invoke(cli, ["run", QUICK, "-o", str(out), *SMALL, "--verify"])
    assert res.exit_code == 0, res.output
    return out


def _shifted(run_dir, shift_m=0.0, unc=None, drop_unc=False):
    """Move the SwD run's displacement of ``run_dir`` by ``shift_m``, set its uncertainty to
    ``unc`` (None: as run) or drop it."""
    summary = results.read_json(run_dir / results.SUMMARY)
    (row,) = summary["tables"]["swd"]
    row["displacement_m"] += shift_m
    if unc is not None:
        row["displacement_unc_m"] = unc
    if drop_unc:
        row.pop("displacement_unc_m")
    results.write_json(run_dir / results.SUMMARY, summary)


@pytest.mark.parametrize("unc_a, unc_b, drop_b, code, tolerance", [
    (None, None, False, 1, 0.05),     # the run's own uncertainties (mm): the configured 5 cm
    (0.1, 0.1, False, 0, 0.1),        # 8 cm less, within a 10 cm numerical uncertainty
    (0.02, 0.1, False, 0, 0.1),       # either run's uncertainty
    (0.1, None, True, 1, 0.05),       # B carries none: the configured tolerance alone
])
def test_compare_takes_the_numerical_uncertainty_of_both_runs_as_the_tolerance(verified_run, tmp_path, unc_a, unc_b,
                                                                              drop_b, code, tolerance):
    (row,) = results.read_json(verified_run / results.SUMMARY)["tables"]["swd"]
    # below the configured 5 cm, so that the first case's tolerance is the configured one
    assert row["verify_levels"] >= 2 and 0 <= row["displacement_unc_m"] < 0.05
    a, b = tmp_path / "a", tmp_path / "b"
    shutil.copytree(verified_run, a)
    shutil.copytree(verified_run, b)
    _shifted(a, 0.0, unc_a)
    _shifted(b, -0.08, unc_b, drop_b)     # displacement: lower is worse
    res = CliRunner().invoke(cli, ["compare", str(a), str(b), "-o", str(tmp_path / "out")])
    assert res.exit_code == code, res.output
    table = pd.read_csv(tmp_path / "out" / "comparison.csv")
    line = table[(table["procedure"] == "swd") & (table["metric"] == "displacement_m")].iloc[0]
    assert line["difference"] == pytest.approx(-0.08) and line["tolerance"] == pytest.approx(tolerance)
