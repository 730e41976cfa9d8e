"""``ivdc-bench evaluate``: the shipped sample log, exit codes 0 / 1 / 2 / 3, options."""

import json
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from ivdc_bench.cli import cli
from tests.procedures.test_measured import A_DEG, SwdLog

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "examples" / "track_log"
SAMPLE_CSV = sorted(str(p) for p in SAMPLE.glob("*.csv"))
MAPPING = str(SAMPLE / "mapping.yaml")
SYNTH_MAPPING = """\
channels:
  time: {column: "Time[ms]", unit: ms}
  handwheel: {column: "SWA[deg]"}
  yaw_rate: {column: "YawRate[deg/s]"}
  lateral_acceleration: {column: "AccY[g]"}
  roll: {column: "Roll[deg]"}
"""


def invoke(*args):
    return CliRunner().invoke(cli, ["evaluate", *map(str, args)])


@pytest.fixture
def synth(tmp_path):
    """Two passing SwD logs, one failing one, and their mapping."""
    (tmp_path / "map.yaml").write_text(SYNTH_MAPPING)
    for name, log in (("ok_2A.csv", SwdLog(2 * A_DEG, 1)), ("ok_5A.csv", SwdLog(5 * A_DEG, -1)),
                      ("slow_4A.csv", SwdLog(4 * A_DEG, 1, decay_s=3.0))):
        log.frame(seed=len(name)).to_csv(tmp_path / name, index=False)
    return tmp_path


def test_sample_is_shipped_small_and_evaluates_to_pass(tmp_path):
    assert len(SAMPLE_CSV) == 5 and (SAMPLE / "mapping.yaml").is_file()
    assert sum(p.stat().st_size for p in SAMPLE.iterdir()) < 1.5e6
    out = tmp_path / "out"
    res = invoke(*SAMPLE_CSV, "--mapping", MAPPING, "-o", out, "--no-report")
    assert res.exit_code == 4, res.output      # two SIS runs, three SwD runs: not the regulation's procedure
    lines = res.stdout.splitlines()
    assert lines[0].startswith("NOT COMPLIANT: PASS on a reduced procedure: the measured vehicle passes 3 of 3 "
                               "sine-with-dwell runs; not the fmvss126 procedure: S7.6: 3 SIS runs")
    assert lines[1] == f"results: {out}"
    files = pd.read_csv(out / "tables" / "files.csv")
    assert len(files) == 5 and set(files["status"]) == {"judged"}
    assert sorted(files["kind"]) == ["sis", "sis", "swd", "swd", "swd"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["sis"]["a_deg"] == pytest.approx(22.5, abs=0.2)
    swd = pd.read_csv(out / "tables" / "swd.csv")
    assert list(swd["series"]) == ["ccw", "ccw", "cw"] and swd["notes"].str.contains("body roll").all()
    assert summary["swd"]["verdicts"]["measured"]["n_passed"] == 3
    assert summary["vehicle"]["mass_kg"] == pytest.approx(1700.0)   # from the mapping


def test_sample_mdf_file_is_read(tmp_path):
    pytest.importorskip("asammdf")
    res = invoke(SAMPLE / "swd_cw_5A.mf4", *SAMPLE_CSV[:2], "--mapping", MAPPING, "-o", tmp_path, "--no-report", "-q")
    assert res.exit_code == 4, res.output
    assert res.stdout.startswith("NOT COMPLIANT: PASS on a reduced procedure: the measured vehicle passes 1 of 1")
    files = pd.read_csv(tmp_path / "tables" / "files.csv").set_index("kind")
    assert files.loc["swd", "format"] == "mdf"


def test_sample_with_report(tmp_path):
    pytest.importorskip("ivdc_bench.report.render")
    res = invoke(*SAMPLE_CSV, "--mapping", MAPPING, "-o", tmp_path, "-q")
    assert res.exit_code == 4, res.output
    assert (tmp_path / "report.html").stat().st_size > 10_000
    from bs4 import BeautifulSoup

    soup = BeautifulSoup((tmp_path / "report.html").read_text(), "html.parser")
    # Measured data: every input file listed; no simulated-plant sections or thesis comparisons.
    files = soup.find(id="table-files")
    assert files is not None and len(files.find("tbody").find_all("tr")) == len(SAMPLE_CSV)
    assert soup.find(id="model-card") is None and soup.find(id="table-sis-thesis") is None
    assert soup.find(id="sis") is not None and soup.find(id="swd") is not None


def test_fail_on_a_reduced_set_counts_the_failing_runs_exits_4_and_no_gate_exits_0(synth):
    args = [synth / "ok_2A.csv", synth / "ok_5A.csv", synth / "slow_4A.csv", "--mapping", synth / "map.yaml",
            "--a-deg", A_DEG, "--no-report", "-o", synth / "out"]
    res = invoke(*args)
    assert res.exit_code == 4, res.output
    # one run fails: "fails 1 of 3" (it said "fails 2 of 3", counting the passing runs)
    assert res.stdout.startswith("NOT COMPLIANT: FAIL on a reduced procedure: the measured vehicle fails 1 of 3 "
                                 "sine-with-dwell runs")
    assert "ok " in res.stderr and "slow_4A.csv: judged: SwD ccw 80.0 deg (4A): FAIL" in res.stderr
    assert invoke(*args, "--no-gate").exit_code == 0


def test_regulation_and_mass_options(synth):
    out = synth / "out"
    res = invoke(synth / "ok_5A.csv", "--mapping", synth / "map.yaml", "--a-deg", A_DEG, "--regulation",
                 "unece-r13h", "--mass-kg", 3600, "--no-report", "-q", "-o", out)
    assert res.exit_code == 4, res.output          # one run: a reduced procedure
    assert "not the unece-r140 procedure" in res.stdout      # the old name maps to UN R140
    row = pd.read_csv(out / "tables" / "swd.csv").iloc[0]
    assert row["displacement_limit_m"] == 1.52 and bool(row["responsiveness_applies"])
    assert invoke(synth / "ok_5A.csv", "--regulation", "ece").exit_code == 2


def test_bad_mapping_exits_2_and_writes_nothing(synth):
    (synth / "bad.yaml").write_text("channels:\n  handwheel: {column: SWA, unit: furlong}\n")
    res = invoke(synth / "ok_2A.csv", "--mapping", synth / "bad.yaml", "-o", synth / "out")
    assert res.exit_code == 2
    assert "channels.handwheel.unit: unit 'furlong' is not one of deg | rad" in res.stderr
    assert "channels.yaw_rate: required key missing" in res.stderr
    assert not (synth / "out").exists()


def test_no_usable_file_exits_2_but_lists_every_file(synth):
    out = synth / "out"
    res = invoke(synth / "ok_2A.csv", synth / "nope.csv", "-o", out, "--no-report")   # no mapping, no A
    assert res.exit_code == 2, res.output
    assert res.stdout.startswith("NO VERDICT: no sine-with-dwell run could be judged")
    files = pd.read_csv(out / "tables" / "files.csv")
    assert list(files["status"]) == ["error", "error"]
    assert "no mapping for its columns" in files["message"][0] and files["message"][1] == "no such file"
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"


def test_internal_error_exits_3(synth, monkeypatch):
    import ivdc_bench.measured.evaluate as measured

    def boom(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(measured, "evaluate_logs", boom)
    res = invoke(synth / "ok_2A.csv", "-o", synth / "out")
    assert res.exit_code == 3 and "internal error" in res.stderr


def test_only_sis_runs_give_a_and_exit_0(tmp_path):
    res = invoke(*SAMPLE_CSV[:2], "--mapping", MAPPING, "-o", tmp_path, "--no-report", "-q")
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("no sine-with-dwell run given: A = 22.")


@pytest.mark.slow
def test_make_sample_log_regenerates_an_equivalent_sample(tmp_path):
    import subprocess
    import sys

    subprocess.run([sys.executable, str(REPO / "scripts" / "make_sample_log.py"), "--out", str(tmp_path)],
                   check=True, capture_output=True)
    fresh = sorted(str(p) for p in tmp_path.glob("*.csv"))
    assert [Path(p).name for p in fresh] == [Path(p).name for p in SAMPLE_CSV]
    res = invoke(*fresh, "--mapping", tmp_path / "mapping.yaml", "-o", tmp_path / "out", "--no-report", "-q")
    assert res.exit_code == 4, res.output      # two SIS runs, three SwD runs: a reduced procedure
    assert res.stdout.startswith("NOT COMPLIANT: PASS on a reduced procedure: the measured vehicle passes 3 of 3")
