"""The console of `run` off a terminal (a CI log): a line per procedure with its key figure and
its time; silent with -q; a line when the loop compiles on a cold cache."""

import re
from pathlib import Path

from click.testing import CliRunner

from ivdc_bench.cli import cli

REPO = Path(__file__).resolve().parents[1]


def _run(tmp_path, *args, env=None):
    runner = CliRunner()
    return runner.invoke(cli, ["run", str(REPO / "configs" / "quick.yaml"), "-o", str(tmp_path / "out"),
                               "--no-report", "-j", "1", *args], env=env, catch_exceptions=False)


def test_one_line_per_procedure_with_its_key_figure_and_time(tmp_path):
    res = _run(tmp_path)
    assert res.exit_code == 4, res.output            # quick.yaml is a reduced procedure
    lines = res.stderr.splitlines()
    done = {m.group(1): m.group(2) for m in (re.match(r"  (\w+): done in [0-9.]+ s: (.*)", ln) for ln in lines) if m}
    assert set(done) == {"sis", "characterization", "swd", "dlc"}
    assert re.match(r"A = \d+\.\d deg from 2 runs$", done["sis"])
    assert "understeer gradient" in done["characterization"]
    assert re.match(r"controlled passes \d+ of 2; uncontrolled passes \d+ of 2$", done["swd"])
    assert "none " in done["dlc"] and "afs_dyc " in done["dlc"]
    assert not any("\r" in ln for ln in lines)        # no terminal control codes in a log
    assert "compiling" not in res.stderr             # the cache is warm by now


def test_quiet_prints_only_the_verdict(tmp_path):
    res = _run(tmp_path, "-q")
    assert res.stderr == "" and res.stdout.startswith("NOT COMPLIANT")
