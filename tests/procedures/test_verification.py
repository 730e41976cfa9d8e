"""Numerical verification end to end (ivdc-bench run --verify): the uncertainty columns of the
SIS, SwD and DLC tables, tables/verification.csv, the summary's block, the dt/4 sub-batch of
the runs that moved, the report, the line a run without it prints, and a run that exits 5."""

import math
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from ivdc_bench import results
from ivdc_bench.cli.commands import cli
from ivdc_bench.cli.exit_codes import EXIT_MARGINAL, EXIT_NOT_COMPLIANT
from ivdc_bench.procedures import uncertainty as unc

REPO = Path(__file__).resolve().parents[2]
QUICK = str(REPO / "configs" / "quick.yaml")
THESIS_IDEAL = str(REPO / "configs" / "thesis_ideal.yaml")
LINE_COLUMNS = ["procedure", "run_id", "metric", "unit", "value_dt", "value_dt2", "value_dt4", "change_1", "change_2",
                "observed_order", "tolerance", "within_tolerance"]
# The quick run's controlled SwD runs move by 0.008 mm (60 deg) and 2.3 mm (270 deg) from dt to
# dt/2, the uncontrolled ones by 0.004 and 0.010 mm: with a 0.02 mm displacement tolerance exactly the
# controlled 270 deg run goes to dt/4.
TIGHT_M = 0.00002
TIGHT = ["--set", f"simulation.verify.tolerances.displacement_m.abs={TIGHT_M}"]


def run(out, *extra):
    res = CliRunner().invoke(cli, ["run", QUICK, "-o", str(out), *extra])
    return res


@pytest.fixture(scope="module")
def verified(tmp_path_factory):
    out = tmp_path_factory.mktemp("verified") / "run"
    res = run(out, "--verify", *TIGHT)
    assert res.exit_code == EXIT_NOT_COMPLIANT, res.output      # quick.yaml is a reduced procedure
    return out, res


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    out = tmp_path_factory.mktemp("plain") / "run"
    res = run(out, "--no-report")
    assert res.exit_code == EXIT_NOT_COMPLIANT, res.output
    return out, res


def test_the_tables_carry_each_judged_metrics_uncertainty(verified):
    out, res = verified
    swd = pd.read_csv(out / "tables" / "swd.csv")
    for key in ("peak_yaw_rate_deg_s", "yaw_rate_cos_1_deg_s", "yaw_rate_cos_175_deg_s", "ratio_1_pct",
                "ratio_175_pct", "displacement_m"):
        assert unc.unc_column(key) in swd.columns and swd[unc.unc_column(key)].notna().all(), key
    assert {"peak_yaw_rate_unc_deg_s", "ratio_1_unc_pct", "displacement_unc_m", "verify_levels", "marginal",
            "marginal_reason"} <= set(swd.columns)
    assert not swd["marginal"].any() and "none within the numerical uncertainty of a limit" in res.stdout
    sis = pd.read_csv(out / "tables" / "sis.csv")
    assert {"a_regression_unc_deg", "verify_levels"} <= set(sis.columns) and (sis["verify_levels"] == 2).all()
    dlc = pd.read_csv(out / "tables" / "dlc.csv")
    assert {"rmse_yaw_rate_unc_deg_s", "rmse_side_slip_unc_deg", "max_abs_side_slip_unc_deg",
            "outcome_depends_on_step"} <= set(dlc.columns)


def test_only_the_runs_that_moved_are_rerun_at_dt4(verified):
    out, _ = verified
    swd = pd.read_csv(out / "tables" / "swd.csv").set_index("run_id")
    moved = swd["displacement_unc_m"] > TIGHT_M
    assert set(swd.index[moved]) == {"swd_controlled_ccw_02"}
    assert (swd.loc[moved, "verify_levels"] == 3).all() and (swd.loc[~moved, "verify_levels"] == 2).all()
    lines = pd.read_csv(out / "tables" / "verification.csv")
    assert list(lines.columns) == LINE_COLUMNS and lines["value_dt"].dtype == float
    outcomes = pd.read_csv(out / "tables" / "verification_outcomes.csv")
    assert set(outcomes["value"]) == {"outcome", "passed"} and outcomes["same_at_every_step"].all()
    assert len(outcomes[outcomes["value"] == "outcome"]) == 8
    disp = lines[lines["metric"] == "displacement_m"].set_index("run_id")
    assert disp.loc[moved[moved].index, "value_dt4"].notna().all()
    assert disp.loc[moved[~moved].index, "value_dt4"].isna().all()
    # three levels give an observed order; the uncertainty stays the dt -> dt/2 change
    assert disp.loc[moved[moved].index, "observed_order"].map(math.isfinite).all()
    for rid, r in disp.iterrows():
        assert r["value_dt"] == pytest.approx(swd.loc[rid, "displacement_m"], abs=0, rel=1e-12)
        assert swd.loc[rid, "displacement_unc_m"] == pytest.approx(abs(r["value_dt"] - r["value_dt2"]), rel=1e-9)
        assert r["within_tolerance"] == (r["change_1"] <= r["tolerance"])


def test_the_summary_block(verified):
    out, _ = verified
    _, summary = results.load_summary(out)
    block = summary["verification"]
    assert block["enabled"] and block["procedures"] == ["sis", "swd", "dlc"]
    assert block["dt_levels_s"] == pytest.approx([1e-3, 5e-4, 2.5e-4])
    assert block["controller_period_s"] == 0.01      # the production hardware's ECU
    lines = pd.read_csv(out / "tables" / "verification.csv")
    moved = lines[~lines["within_tolerance"]].groupby(["procedure", "run_id"]).size()
    assert "swd_controlled_ccw_02" in set(moved.index.get_level_values("run_id"))
    assert block["counts"] == {"runs_checked": 8, "rerun_dt4": len(moved), "not_within_tolerance": len(moved),
                               "marginal": 0, "outcome_depends_on_step": 0}
    assert block["tolerances"]["swd"]["displacement_m"]["abs"] == TIGHT_M         # the override
    worst = block["worst"]["swd"]["displacement_m"]
    assert worst["run_id"].startswith("swd_controlled") and worst["within_tolerance"] is False
    assert set(block["worst"]) == {"sis", "swd", "dlc"}
    assert block["observed_order"]["swd"]["displacement_m"]["n"] == 1             # the one run at dt/4
    assert block["sis_a_deg"]["dt"] == summary["sis"]["a_deg"] and block["sis_a_deg"]["dt2"] is not None
    assert block["record_rates_hz"] == pytest.approx([200.0] * 3) and block["notes"] == []
    cost = block["cost"]
    assert cost["run_steps_ratio"] > 2.0 and cost["verification_wall_s"] > 0 and cost["plain_wall_s"] > 0
    manifest, _ = results.load_summary(out)
    assert manifest["verify"] is True and manifest["verdict_state"] == "not-compliant"


def test_the_reported_values_are_the_dt_runs(verified, plain):
    a = pd.read_csv(verified[0] / "tables" / "swd.csv")
    b = pd.read_csv(plain[0] / "tables" / "swd.csv")
    common = [c for c in b.columns if c != "verify_levels"]
    pd.testing.assert_frame_equal(a[common], b[common])
    assert (b["verify_levels"] == 1).all() and not any(c.endswith(("_unc_pct", "_unc_m")) for c in b.columns)


def test_the_report_shows_the_uncertainties(verified):
    out, _ = verified
    html = (out / "report.html").read_text(encoding="utf-8")
    assert 'id="verification"' in html and "Numerics verified" in html
    assert 'id="table-verification-worst"' in html and 'id="table-verification-order"' in html
    swd = html[html.index('id="table-swd-controlled"'):]
    swd = swd[:swd.index("</table>")]
    assert swd.count("\u00b1") >= 2 * 6 and "dt/4" in swd


def test_a_run_without_verification_says_so(plain):
    out, res = plain
    assert "verification: numerics not verified (simulation.verify: false); --verify" in res.stderr
    assert "numerics not verified" in res.stdout
    _, summary = results.load_summary(out)
    assert summary["verification"]["enabled"] is False and not (out / "tables" / "verification.csv").exists()


def test_no_verify_overrides_the_config(tmp_path):
    res = run(tmp_path / "run", "--no-report", "-q", "--set", "simulation.verify=true", "--no-verify")
    assert res.exit_code == EXIT_NOT_COMPLIANT and "numerics not verified" in res.stdout
    _, summary = results.load_summary(tmp_path / "run")
    assert summary["verification"]["enabled"] is False


def test_a_record_rate_that_differs_between_the_steps_is_noted(tmp_path):
    """200 Hz at dt 2 ms is a sample every 2.5 steps: the loop records every 2 (250 Hz), at dt/2 every 5."""
    res = run(tmp_path / "run", "--no-report", "-q", "--verify", "--set", "simulation.dt_s=0.002",
              "--set", "simulation.controller_period_s=0.002", "--set", "procedures.sis=null",
              "--set", "procedures.swd.amplitude_deg=30", "--set", "procedures.swd.fixed_amplitudes_deg=[60]",
              "--set", "procedures.dlc=null")
    assert res.exit_code == EXIT_NOT_COMPLIANT, res.output
    block = results.load_summary(tmp_path / "run")[1]["verification"]
    assert block["record_rates_hz"][:2] == pytest.approx([250.0, 200.0])
    assert "250 Hz at dt, 200 Hz at dt/2" in block["notes"][0]


@pytest.mark.slow
def test_a_run_within_its_uncertainty_of_a_limit_is_marginal_and_exits_5(tmp_path, monkeypatch):
    """The thesis's controller with the discontinuous sgn() (it chatters) at dt 5 ms: its
    controlled displacements move at dt/2. With the regulation's displacement limit put at the
    smallest judged controlled displacement (that run's margin zero, smaller than its uncertainty;
    every other run above it; the rest of the bench as shipped), that run is marginal, and so is
    the verdict: MARGINAL, exit 5, never a clean PASS or FAIL."""
    import dataclasses

    from ivdc_bench.regulation import rules

    args = ["run", THESIS_IDEAL, "--verify", "--no-report", "--set", "controller.sliding_law=thesis",
            "--set", "controller.sign_function=sgn", "--set", "simulation.dt_s=0.005",
            "--set", "simulation.controller_period_s=0.005"]
    first = tmp_path / "first"
    assert CliRunner().invoke(cli, [*args, "-o", str(first)]).exit_code == 0
    swd = pd.read_csv(first / "tables" / "swd.csv")
    judged = swd[swd["run_id"].str.startswith("swd_controlled") & swd["responsiveness_applies"].astype(bool)]
    pick = judged.loc[judged["displacement_m"].idxmin()]
    assert pick["displacement_unc_m"] > 1e-4
    fmvss = rules.REGULATIONS["fmvss126"]
    monkeypatch.setitem(rules.REGULATIONS, "fmvss126",
                        dataclasses.replace(fmvss, displacement_limit_light_m=float(pick["displacement_m"])))
    out = tmp_path / "run"
    res = CliRunner().invoke(cli, [*args, "-o", str(out)])
    assert res.exit_code == EXIT_MARGINAL, res.output
    _, summary = results.load_summary(out)
    v = summary["verdict"]
    assert v["state"] == "marginal"
    n = len(v["marginal_runs"])
    assert pick["run_id"] in v["marginal_runs"]
    assert n >= 1 and v["text"].startswith("MARGINAL: the controlled vehicle ")
    assert v["text"].endswith(f", {n} within the numerical uncertainty of a limit (fmvss126)")
    swd = pd.read_csv(out / "tables" / "swd.csv").set_index("run_id")
    for rid in v["marginal_runs"]:
        r = swd.loc[rid]
        margins = [abs(r["ratio_1_pct"] - 35.0) < r["ratio_1_unc_pct"], abs(r["ratio_175_pct"] - 20.0) < r[
            "ratio_175_unc_pct"], bool(r["responsiveness_applies"]) and abs(r["displacement_m"] - r[
                "displacement_limit_m"]) < r["displacement_unc_m"]]
        assert r["marginal"] and any(margins), rid
    assert summary["verification"]["counts"]["marginal"] == n
