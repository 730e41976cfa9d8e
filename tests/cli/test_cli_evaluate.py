"""``ivdc-bench evaluate``: the shipped sample log, exit codes 0 / 1 / 2 / 3, options."""

import json
import os
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from ivdc_bench.cli.commands import cli
from tests.procedures.test_measured import A_DEG, SwdLog

REPO = Path(__file__).resolve().parents[2]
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

    # the script's folder is first on its sys.path: this checkout's package must be the one it imports
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))}
    subprocess.run([sys.executable, str(REPO / "scripts" / "make_sample_log.py"), "--out", str(tmp_path)],
                   check=True, capture_output=True, env=env)
    fresh = sorted(str(p) for p in tmp_path.glob("*.csv"))
    assert [Path(p).name for p in fresh] == [Path(p).name for p in SAMPLE_CSV]
    res = invoke(*fresh, "--mapping", tmp_path / "mapping.yaml", "-o", tmp_path / "out", "--no-report", "-q")
    assert res.exit_code == 4, res.output      # two SIS runs, three SwD runs: a reduced procedure
    assert res.stdout.startswith("NOT COMPLIANT: PASS on a reduced procedure: the measured vehicle passes 3 of 3")


# --- issue 29: every failure named, exit 2, nothing written -----------------------------------
@pytest.mark.parametrize("a_deg", ["1e-9", "0.5", "250", "nan"])
def test_a_deg_out_of_range_exits_2_before_any_work(synth, a_deg):
    out = synth / "out"
    res = invoke(synth / "ok_2A.csv", "--mapping", synth / "map.yaml", "--a-deg", a_deg, "-o", out)
    assert res.exit_code == 2, res.output                   # 1e-9 was exit 3, MemoryError
    lines = [ln.strip() for ln in res.stderr.splitlines() if ln.strip().startswith("--a-deg")]
    assert lines == [f"--a-deg: A must be between 1 and 200 deg (no car reaches 0.3 g below; 1.5A above is past the "
                     f"300 deg cap), got {float(a_deg)!r}"]
    assert not out.exists() and "Traceback" not in res.output


def _one_file(synth, mapping_text, out):
    (synth / "m.yaml").write_text(mapping_text)
    return invoke(synth / "ok_2A.csv", "--mapping", synth / "m.yaml", "--a-deg", A_DEG, "-o", out, "--no-report")


def test_skip_rows_beyond_the_file_is_an_error_at_once(synth):
    n_lines = len((synth / "ok_2A.csv").read_text().splitlines())
    res = _one_file(synth, SYNTH_MAPPING + "csv: {skip_rows: 100000000}\n", synth / "out")
    assert res.exit_code == 2, res.output                    # was 4 GB of memory, still running after 47 s
    assert f"ok_2A.csv: error: csv.skip_rows (100000000) exceeds the file's {n_lines} line(s)" in res.stderr


def test_a_numeric_units_row_is_a_mapping_error(synth):
    res = _one_file(synth, SYNTH_MAPPING + "csv: {units_row: true}\n", synth / "out")
    assert res.exit_code == 2, res.output                    # the first data row was taken as units, judged
    assert ("ok_2A.csv: error: csv.units_row is true, but the line after the header is numeric (a data row, not "
            "units): set csv.units_row: false in the mapping") in res.stderr


def test_truncated_mdf_files_give_one_clean_line_each(tmp_path):
    pytest.importorskip("asammdf")
    good = SAMPLE / "swd_cw_5A.mf4"
    data = good.read_bytes()
    logs = tmp_path / "logs"
    logs.mkdir()
    for name, size in (("half.mf4", len(data) // 2), ("b200.mf4", 200), ("b64.mf4", 64)):
        (logs / name).write_bytes(data[:size])
    (logs / "good.mf4").write_bytes(data)
    res = invoke(logs, "--mapping", MAPPING, "--a-deg", "22.5", "-o", tmp_path / "out", "--no-report")
    assert res.exit_code == 4, res.output                    # the good file judged, three not: not compliant
    assert "Exception ignored" not in res.stderr and "Traceback" not in res.stderr, res.stderr
    for name in ("half.mf4", "b200.mf4", "b64.mf4"):
        (line,) = [ln for ln in res.stderr.splitlines() if name in ln]
        assert "error: cannot be read as ASAM MDF (truncated, or not an MDF file)" in line and "mmap" not in line
    assert any("good.mf4: judged" in ln for ln in res.stderr.splitlines())


def test_asammdf_teardown_filter_passes_other_unraisable_errors():
    import gc
    import sys

    from ivdc_bench.measured.readers import _quiet_asammdf_teardown

    seen = []

    class Noisy:
        def __del__(self):
            raise AttributeError("not asammdf's")

    previous = sys.unraisablehook
    sys.unraisablehook = seen.append
    try:
        with _quiet_asammdf_teardown():
            Noisy()
            gc.collect()
    finally:
        sys.unraisablehook = previous
    assert len(seen) == 1 and str(seen[0].exc_value) == "not asammdf's"


def test_implausible_files_say_so_once(synth):
    from tests.test_catalogue import _unit_mismatch

    frame = _unit_mismatch(SwdLog(3 * A_DEG, 1).frame())            # a_y in m/s^2 mapped as g
    frame.to_csv(synth / "mismatch.csv", index=False)
    res = invoke(synth / "ok_2A.csv", synth / "mismatch.csv", "--mapping", synth / "map.yaml", "--a-deg", A_DEG,
                 "-o", synth / "out", "--no-report")
    (line,) = [ln for ln in res.stderr.splitlines() if "mismatch.csv" in ln]
    assert "mismatch.csv: implausible: SwD: " in line and "implausible: implausible" not in res.output
    assert "(implausible: SwD: " in res.stdout and "implausible: implausible" not in res.stdout
