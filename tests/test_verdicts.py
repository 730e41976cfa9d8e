"""PASS / FAIL / NOT COMPLIANT: one test per NOT COMPLIANT reason, each naming the reason and the
exit code (4); the regulation's procedure passes with 0 and fails with 1; the scope of a verdict."""

from pathlib import Path

import pytest
from click.testing import CliRunner

from ivdc_bench.cli.commands import cli
from ivdc_bench.cli.exit_codes import EXIT_FAIL, EXIT_NOT_COMPLIANT, EXIT_PASS, verdict_exit_code
from ivdc_bench.config import load_config
from ivdc_bench.procedures.swd import plan_amplitudes
from ivdc_bench.procedures.verdict import verdict
from ivdc_bench.regulation import compliance
from ivdc_bench.regulation.rules import swd_amplitude_series
from ivdc_bench.results.summary import Summary
from ivdc_bench.units import DEG
from tests.procedures.test_measured import A_DEG, MAPPING, SwdLog, evaluate, sis_frame, write

REPO = Path(__file__).resolve().parents[1]
FMVSS = REPO / "configs" / "fmvss126.yaml"
QUICK = REPO / "configs" / "quick.yaml"


def run_verdict(overrides=(), path=FMVSS, passed=True, a_deg=30.0):
    """The verdict ``ivdc-bench run`` builds for the config, on SwD results that pass (or fail)."""
    cfg = load_config(path, list(overrides)).config
    swd_cfg = cfg.procedures.swd
    amps = plan_amplitudes(swd_cfg, a_deg)
    n = len(amps) * len(swd_cfg.directions)
    summary = {"regulation": cfg.regulation, "controller": {"enabled": True, "mode": "actuate", "dyc_enabled": True},
               "swd": {"a_deg": a_deg, "amplitudes_deg": amps, "verdicts": {"controlled": {
                   "passed": passed, "n_passed": n if passed else n - 1, "n_runs": n,
                   "first_failing_run_id": None if passed else "swd_controlled_ccw_03"}}}}
    return verdict(Summary.from_dict(summary), swd_cfg, cfg)


def codes(v):
    return {r["code"] for r in v["reasons"]}


def test_the_regulations_procedure_passes_with_0_and_fails_with_1():
    v = run_verdict()
    assert v["state"] == "pass" and v["compliant"] and v["reasons"] == []
    assert v["text"].startswith("PASS: the controlled vehicle passes") and verdict_exit_code(v, False) == EXIT_PASS
    v = run_verdict(passed=False)
    assert v["state"] == "fail" and v["text"].startswith("FAIL: the controlled vehicle fails 1 of")
    assert verdict_exit_code(v, False) == EXIT_FAIL


@pytest.mark.parametrize("code, overrides, found", [
    ("sis_speed", ["procedures.sis.speed_kph=50"], "speed 50.0 km/h"),
    ("swd_speed", ["procedures.swd.speed_kph=50"], "speed 50.0 km/h"),
    ("swd_coast", ["procedures.swd.longitudinal=hold"], "'hold'"),
    ("swd_profile", ["procedures.swd.dwell_s=0.3"], "300 ms dwell"),
    ("sis_runs", ["procedures.sis.runs_per_direction=1"], "1 ccw and 1 cw"),
    ("sis_runs", ["procedures.sis=null", "procedures.swd.amplitude_deg=30"], "0 ccw and 0 cw"),
    ("sis_method", ["procedures.sis.method=threshold"], "'threshold'"),
    ("swd_directions", ["procedures.swd.directions=[ccw]"], "no cw series"),
    ("swd_series", ["procedures.swd.fixed_amplitudes_deg=[45, 60]"], "not reaching the last 270.0 deg"),
    ("road_mu", ["road.mu=0.5"], "road mu 0.5"),
    ("load", ["vehicle.gvwr_kg=1200"], "above 1200 kg"),
])
def test_each_not_compliant_reason_is_named_and_exits_4(code, overrides, found):
    v = run_verdict(overrides)
    reason = next(r for r in v["reasons"] if r["code"] == code)
    assert found in reason["found"] and reason["paragraph"] in v["text"]
    assert v["state"] == "not-compliant" and v["compliant"] is False
    assert v["text"].startswith("NOT COMPLIANT: PASS on a reduced procedure")
    assert verdict_exit_code(v, False) == EXIT_NOT_COMPLIANT == 4
    assert verdict_exit_code(v, True) == EXIT_PASS       # --no-gate


def test_quick_config_never_names_the_regulation_alone():
    v = run_verdict(path=QUICK, a_deg=22.5)
    assert codes(v) == {"sis_runs", "swd_directions", "swd_series"}
    assert v["text"].startswith("NOT COMPLIANT: PASS on a reduced procedure")
    assert "not the fmvss126 procedure" in v["text"] and not v["text"].startswith("PASS")
    assert "reduced procedure" in load_config(QUICK).config.description


def test_road_mu_bound_is_stated():
    assert compliance.ROAD_MU.paragraph == "S6.2.2"
    assert compliance.road_mu_reason(0.9) is None and compliance.road_mu_reason(0.86) is None
    assert "0.9 +/- 0.05" in compliance.road_mu_reason(0.8).requirement


def test_scope_lists_judged_and_not_judged_paragraphs_and_declarations():
    v = run_verdict()
    sc = v["scope"]
    assert [j["paragraph"] for j in sc["judged"]] == ["S5.2.1", "S5.2.2", "S5.2.3"]
    assert [n["paragraph"] for n in sc["not_judged"]] == ["S5.1", "S5.3", "S5.4", "S5.5"]
    assert all(n["why"] for n in sc["not_judged"]) and "S7.6" in sc["judged_on"] and "S7.9" in sc["judged_on"]
    text = " ".join(sc["declarations"])
    assert "four wheels individually" in text and "yaw-rate" in text and "side-slip" in text
    assert "speed range" in text


# --- measured data ----------------------------------------------------------------------------
def full_set(tmp_path, failing_amplitude=None):
    """Six SIS runs and both complete SwD series of A = A_DEG (one run failing, optionally)."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    paths = [write(tmp_path, f"sis_{i}.csv", sis_frame(A_DEG, d, seed=i)) for i, d in enumerate([1, 1, 1, -1, -1, -1])]
    for d, name in ((1, "ccw"), (-1, "cw")):
        for k, amp in enumerate(swd_amplitude_series(A_DEG * DEG) / DEG):
            decay = 3.0 if (d == 1 and failing_amplitude is not None and abs(amp - failing_amplitude) < 1e-6) else 0.6
            paths.append(write(tmp_path, f"swd_{name}_{k:02d}.csv", SwdLog(amp, d, decay_s=decay).frame(seed=k)))
    return paths


def test_measured_complete_set_passes_with_0_and_fails_with_1(tmp_path):
    paths = full_set(tmp_path / "ok")
    s = evaluate(paths, tmp_path / "ok", a_deg=None, vehicle_mass_kg=1700.0)
    v = s["verdict"]
    assert v["state"] == "pass" and v["reasons"] == [] and v["assumptions"] == [], v["text"]
    assert verdict_exit_code(v, False) == EXIT_PASS
    bad = full_set(tmp_path / "bad", failing_amplitude=4 * A_DEG)
    v = evaluate(bad, tmp_path / "bad", a_deg=None, vehicle_mass_kg=1700.0)["verdict"]
    assert v["state"] == "fail" and v["text"].startswith("FAIL: the measured vehicle fails 1 of ")
    assert verdict_exit_code(v, False) == EXIT_FAIL


def test_measured_good_and_broken_logs_are_not_compliant_naming_every_broken_file(tmp_path):
    paths = full_set(tmp_path)
    paths.append(write(tmp_path, "broken_a.csv", SwdLog(3 * A_DEG).frame().drop(columns=["AccY[g]"])))
    paths.append(write(tmp_path, "broken_b.csv", SwdLog(3 * A_DEG).frame(t_end=3.0)))
    v = evaluate(paths, tmp_path, a_deg=None, vehicle_mass_kg=1700.0)["verdict"]
    assert v["state"] == "not-compliant" and codes(v) == {"files_not_judged"}
    found = v["reasons"][0]["found"]
    assert "2 of" in found and "broken_a.csv" in found and "broken_b.csv" in found
    assert verdict_exit_code(v, False) == EXIT_NOT_COMPLIANT


def test_measured_reasons_sis_runs_and_incomplete_series(tmp_path):
    paths = [write(tmp_path, "swd_ccw.csv", SwdLog(2 * A_DEG, 1).frame())]
    v = evaluate(paths, tmp_path, a_deg=A_DEG, vehicle_mass_kg=1700.0)["verdict"]
    assert codes(v) == {"sis_runs", "swd_series"} and verdict_exit_code(v, False) == EXIT_NOT_COMPLIANT
    series = next(r for r in v["reasons"] if r["code"] == "swd_series")
    assert "cw misses" in series["found"] and "not reaching the last 270.0 deg" in series["found"]


def test_measured_mass_not_given_is_an_assumption(tmp_path):
    paths = [write(tmp_path, "swd_ccw.csv", SwdLog(2 * A_DEG, 1).frame())]
    v = evaluate(paths, tmp_path, mapping=MAPPING, a_deg=A_DEG)["verdict"]
    assert v["assumptions"] and "not given" in v["assumptions"][0] and "1.83 m" in v["assumptions"][0]


@pytest.mark.slow
def test_cli_run_of_a_reduced_procedure_exits_4(tmp_path):
    res = CliRunner().invoke(cli, [
        "run", str(QUICK), "-o", str(tmp_path / "r"), "--quiet", "--no-report",
        "--set", "procedures.sis=null", "--set", "procedures.dlc=null", "--set", "procedures.swd.amplitude_deg=30",
        "--set", "procedures.swd.fixed_amplitudes_deg=[270]", "--set", "procedures.swd.directions=[ccw]",
        "--set", "procedures.swd.vehicles=[controlled]", "--set", "road.mu=0.5"])
    assert res.exit_code == EXIT_NOT_COMPLIANT, res.output
    assert res.output.startswith("NOT COMPLIANT: ") and "road mu 0.5" in res.output and "S7.6" in res.output
