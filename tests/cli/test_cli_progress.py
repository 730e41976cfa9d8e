"""The console of `run`: off a terminal (a CI log) a line per procedure with its runs, its key
figure and its time, and lines for the report; on a terminal a progress bar per procedure (runs
done of the total, rate, ETA); silent with -q; a line per run with -v; a line when the loop
compiles on a cold cache."""

import io
import re
from pathlib import Path

from click.testing import CliRunner

from ivdc_bench.cli import progress as cli_module
from ivdc_bench.cli.commands import cli

REPO = Path(__file__).resolve().parents[2]


def _run(tmp_path, *args, env=None):
    runner = CliRunner()
    return runner.invoke(cli, ["run", str(REPO / "configs" / "quick.yaml"), "-o", str(tmp_path / "out"),
                               "--no-report", "-j", "1", *args], env=env, catch_exceptions=False)


def test_one_line_per_procedure_with_its_key_figure_and_time(tmp_path):
    res = _run(tmp_path)
    assert res.exit_code == 4, res.output            # quick.yaml is a reduced procedure
    lines = res.stderr.splitlines()
    found = [m for m in (re.match(r"  (\w+): done in [0-9.]+ s, (\d+) runs?: (.*)", ln) for ln in lines) if m]
    done = {m.group(1): m.group(3) for m in found}
    counts = {m.group(1): int(m.group(2)) for m in found}
    assert set(done) == {"sis", "characterization", "swd", "dlc"}
    assert counts["sis"] == 2 and counts["swd"] == 4 and counts["dlc"] == 2     # quick.yaml's runs
    assert "  swd: running, 4 runs" in lines and "  dlc: running, 2 runs" in lines
    assert re.match(r"A = \d+\.\d deg from 2 runs$", done["sis"])
    assert "understeer gradient" in done["characterization"]
    assert re.match(r"controlled passes \d+ of 2; uncontrolled passes \d+ of 2$", done["swd"])
    assert "none " in done["dlc"] and "afs_dyc " in done["dlc"]
    assert not any("\r" in ln for ln in lines)        # no terminal control codes in a log
    assert "compiling" not in res.stderr             # the cache is warm by now


def test_quiet_prints_only_the_verdict(tmp_path):
    res = _run(tmp_path, "-q")
    assert res.stderr == "" and res.stdout.startswith("NOT COMPLIANT")


def test_verbose_adds_a_line_per_run(tmp_path):
    res = _run(tmp_path, "-v")
    lines = res.stderr.splitlines()
    swd = [ln for ln in lines if ln.startswith("    swd_")]
    assert len(swd) == 4
    assert re.match(r"    swd_controlled_ccw_02: controlled, 270\.00 deg: (pass|fail), ratios -?\d+\.\d % / "
                    r"-?\d+\.\d %, Y \d\.\d{3} m, ok$", swd[1])
    assert sum(ln.startswith("    sis_") for ln in lines) == 2 and sum(ln.startswith("    dlc_") for ln in lines) == 2


def test_report_rendering_has_its_lines(tmp_path):
    runner = CliRunner()
    res = runner.invoke(cli, ["run", str(REPO / "configs" / "quick.yaml"), "-o", str(tmp_path / "out"), "-j", "1",
                              "--set", "procedures.dlc=null", "--set", "procedures.sis=null",
                              "--set", "procedures.swd.amplitude_deg=30.2"], catch_exceptions=False)
    lines = res.stderr.splitlines()
    assert "  report: rendering" in lines
    assert any(re.match(r"  report: done in [0-9.]+ s$", ln) for ln in lines)


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_on_a_terminal_a_bar_counts_runs_with_rate_and_eta(monkeypatch):
    monkeypatch.setattr(cli_module, "first_compile", lambda: False)
    out = _Terminal()
    progress = cli_module.Progress(False, stream=out)
    progress.runs("swd", 64)
    progress("swd", 0.0)
    progress.bar.mininterval = 0.0            # draw every update (tqdm throttles to 10 a second)
    for f in (0.25, 0.5, 1.0):
        progress("swd", f)
    progress.done("swd", 1.0, "controlled passes 32 of 32")
    text = out.getvalue()
    frames = text.split("\r")
    assert any(re.match(r"  swd: 16/64 runs \|.*\| [0-9.?]+ ?runs/s ETA ", f) for f in frames)
    assert any(f.startswith("  swd: 64/64 runs |##########|") for f in frames)
    assert text.endswith("  swd: done in 1.0 s, 64 runs: controlled passes 32 of 32\n")
