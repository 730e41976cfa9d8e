"""The CLI end to end: run, report, validate; exit codes; nothing written for a bad config."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from ivdc_bench.cli.commands import cli
from ivdc_bench.results.timeseries import read_timeseries, timeseries_units

REPO = Path(__file__).resolve().parents[2]
QUICK = str(REPO / "configs" / "quick.yaml")
# One SwD run at 270 deg with a fixed A, nothing else: the cheapest gated run.
SWD_ONLY = ["--set", "procedures.sis=null", "--set", "procedures.dlc=null",
            "--set", "procedures.swd.amplitude_deg=30", "--set", "procedures.swd.fixed_amplitudes_deg=[270]",
            "--set", "procedures.swd.directions=[ccw]", "--set", "procedures.swd.vehicles=[controlled]"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick")
    res = CliRunner().invoke(cli, ["run", QUICK, "-o", str(out), "--quiet"])
    return res, out


@pytest.mark.slow
def test_run_quick_passes_and_writes_everything(quick_run):
    res, out = quick_run
    assert res.exit_code == 4, res.output          # a reduced procedure: NOT COMPLIANT
    assert res.output.startswith("NOT COMPLIANT: PASS on a reduced procedure")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["dt_s"] == 0.001
    assert set(manifest["versions"]) >= {"ivdc_bench", "numpy", "python"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"]["passed"] is True
    for table in ("sis", "sis_thesis", "swd", "swd_thesis", "dlc", "dlc_thesis", "dlc_findings"):
        assert (out / "tables" / f"{table}.csv").is_file(), table
    swd = pd.read_csv(out / "tables" / "swd.csv")
    assert len(swd) == 4 and set(swd["vehicle"]) == {"controlled", "uncontrolled"}
    assert sorted(p.name for p in (out / "timeseries").iterdir()) == ["dlc.parquet", "sis.parquet", "swd.parquet"]
    ts = read_timeseries(out, "swd", "swd_controlled_ccw_02")
    assert ts.columns[0] == "time_s" and {"yaw_rate_rad_s", "ay_mps2", "handwheel_rad"} <= set(ts.columns)
    assert timeseries_units(out, "swd")["yaw_rate_rad_s"] == "rad/s"
    assert (out / "report.html").is_file()
    assert not list(out.rglob("*.tmp"))


@pytest.mark.slow
def test_report_regenerates_from_disk(quick_run, tmp_path):
    _, out = quick_run
    target = tmp_path / "again.html"
    res = CliRunner().invoke(cli, ["report", str(out), "-o", str(target)])
    assert res.exit_code == 0, res.output
    assert target.stat().st_size > 10_000


@pytest.mark.slow
def test_report_alone_starts_no_numba_and_draws_the_same_page(quick_run, tmp_path):
    """``report`` in a process of its own evaluates its few bounds as plain Python: numba is
    never imported (half a second of its start), and the page is the one ``run`` wrote."""
    _, out = quick_run
    target = tmp_path / "alone.html"
    code = ("import sys\n"
            "from ivdc_bench.cli import cli\n"
            f"cli.main(['report', {str(out)!r}, '-o', {str(target)!r}], standalone_mode=False)\n"
            "print(sorted(m for m in ('numba', 'llvmlite', 'scipy') if m in sys.modules))\n")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2]))     # this checkout's package
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-1] == "[]", res.stdout
    assert target.read_text(encoding="utf-8") == (out / "report.html").read_text(encoding="utf-8")


def test_run_imports_no_tuning_module_and_tune_loads_on_use(tmp_path):
    """``tune`` is a lazy subcommand: a ``run`` never imports ``ivdc_bench.tuning``; ``--help``
    lists it and ``tune --help`` loads it."""
    out = tmp_path / "run"
    code = ("import sys\n"
            "from ivdc_bench.cli import cli\n"
            "try:\n"
            f"    cli.main(['run', {QUICK!r}, '-o', {str(out)!r}, '-q', '--no-report', '--no-verify'])\n"
            "except SystemExit as exc:\n"
            "    print('exit', exc.code)\n"
            "print(sorted(m for m in sys.modules if m.startswith('ivdc_bench.tuning')))\n")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2]))
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-2:] == ["exit 4", "[]"], res.stdout      # quick.yaml: NOT COMPLIANT
    listing = CliRunner().invoke(cli, ["--help"])
    assert listing.exit_code == 0 and "  tune " in listing.output
    tune = CliRunner().invoke(cli, ["tune", "--help"])
    assert tune.exit_code == 0 and "--space" in tune.output


@pytest.mark.parametrize("user_value", [None, "2"])
def test_the_console_entry_gives_openblas_one_thread_before_numpy_unless_the_user_set_it(user_value):
    """``ivdc-bench`` (``cli.entry.main``) sets OPENBLAS_NUM_THREADS=1 before numpy loads (its worker
    threads only spin on the bench's small matrices); a user's value stays; importing the package
    imports no numpy and sets nothing."""
    code = ("import os, sys\n"
            "import ivdc_bench.cli\n"
            "print('numpy' in sys.modules, os.environ.get('OPENBLAS_NUM_THREADS'))\n"
            "from ivdc_bench.cli import entry\n"
            "sys.argv = ['ivdc-bench', '--version']\n"
            "try:\n"
            "    entry.main()\n"
            "except SystemExit:\n"
            "    pass\n"
            "print(os.environ.get('OPENBLAS_NUM_THREADS'))\n")
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2])
    if user_value is not None:
        env["OPENBLAS_NUM_THREADS"] = user_value
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert lines[0] == f"False {user_value}"
    assert "ivdc-bench, version" in res.stdout and lines[-1] == (user_value or "1")


@pytest.mark.slow
def test_controller_off_fails_on_a_reduced_procedure_with_exit_4(tmp_path):
    args = ["run", QUICK, "-o", str(tmp_path / "off"), "--quiet", "--no-report",
            "--set", "controller.enabled=false", *SWD_ONLY]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 4, res.output
    assert res.output.startswith("NOT COMPLIANT: FAIL on a reduced procedure")
    res = CliRunner().invoke(cli, args + ["--no-gate"])
    assert res.exit_code == 0, res.output


@pytest.mark.slow
def test_ungated_run_exits_0(tmp_path):
    res = CliRunner().invoke(cli, ["run", QUICK, "-o", str(tmp_path / "u"), "--quiet", "--no-report",
                                   "--set", "controller.enabled=false", "--set", "procedures.swd.gate=false",
                                   *SWD_ONLY])
    assert res.exit_code == 0, res.output


def test_validate_good_and_bad(tmp_path):
    assert CliRunner().invoke(cli, ["validate", QUICK]).exit_code == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"extends: {REPO / 'configs' / 'fmvss126.yaml'}\nroad: {{mu: -0.2}}\nbogus_key: 1\n")
    res = CliRunner().invoke(cli, ["validate", str(bad)])
    assert res.exit_code == 2
    assert "road.mu" in res.output and "bogus_key" in res.output and "bad.yaml" in res.output


def test_bad_config_writes_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"extends: {REPO / 'configs' / 'fmvss126.yaml'}\nvehicle: {{mass_kg: -5}}\n")
    out = tmp_path / "never"
    res = CliRunner().invoke(cli, ["run", str(bad), "-o", str(out)])
    assert res.exit_code == 2
    assert "vehicle.mass_kg" in res.output
    assert not out.exists()


def test_missing_and_non_yaml_files(tmp_path):
    res = CliRunner().invoke(cli, ["run", str(tmp_path / "nope.yaml")])
    assert res.exit_code == 2
    junk = tmp_path / "junk.yaml"
    junk.write_text("a: [unclosed\n")
    res = CliRunner().invoke(cli, ["validate", str(junk)])
    assert res.exit_code == 2 and "junk.yaml" in res.output


def test_report_of_missing_or_incomplete_dir(tmp_path):
    assert CliRunner().invoke(cli, ["report", str(tmp_path / "nothing")]).exit_code == 2
    (tmp_path / "half").mkdir()
    (tmp_path / "half" / "manifest.json").write_text('{"status": "running"}')
    res = CliRunner().invoke(cli, ["report", str(tmp_path / "half")])
    assert res.exit_code == 2 and "incomplete" in res.output


def test_usage_error_is_exit_2():
    assert CliRunner().invoke(cli, ["run"]).exit_code == 2
    assert CliRunner().invoke(cli, ["frobnicate"]).exit_code == 2


def test_console_script_help():
    res = subprocess.run([sys.executable, "-m", "ivdc_bench.cli", "--help"], capture_output=True, text=True)
    assert res.returncode == 0 and "Exit codes" in res.stdout
    for cmd in ("run", "report", "validate"):
        assert cmd in res.stdout


def test_a_commands_imports_are_frozen_with_the_collector_on_only_in_the_clis_own_process(monkeypatch):
    """``_import_for_command``: in the console entry's process the imports run without the cyclic
    collector and what they made is frozen, the collector on again after; inside another program
    (here pytest) a plain import that freezes nothing."""
    import gc

    from ivdc_bench.cli import commands as cli_module

    name = "ivdc_bench_probe_module_for_gc"
    monkeypatch.setattr(sys, "modules", dict(sys.modules))       # the probe module is forgotten after
    seen = []

    class Finder:
        def find_spec(self, fullname, path=None, target=None):
            if fullname != name:
                return None
            import importlib.util

            class Loader:
                def create_module(self, spec):
                    return None

                def exec_module(self, module):
                    seen.append(gc.isenabled())
                    module.data = [[i] for i in range(1000)]

            return importlib.util.spec_from_loader(name, Loader())

    monkeypatch.setattr(sys, "meta_path", [Finder(), *sys.meta_path])
    frozen = gc.get_freeze_count()
    cli_module._import_for_command(name)
    assert seen == [gc.isenabled()] and gc.get_freeze_count() == frozen   # not the CLI's own process
    del sys.modules[name]
    monkeypatch.setattr(cli_module, "_OWN_PROCESS", True)
    try:
        cli_module._import_for_command(name)
        assert seen[-1] is False                                   # imported with the collector off
        assert gc.isenabled() and gc.get_freeze_count() > frozen   # back on; the import's objects frozen
    finally:
        gc.unfreeze()


def test_a_command_leaves_the_process_s_signal_handlers_as_it_found_them(tmp_path):
    """While a command runs, SIGTERM and SIGHUP unwind it like Ctrl-C; after it (done or failed),
    the handlers of the process that ran it (here pytest's) are back."""
    import signal

    from ivdc_bench.cli import guard

    def mine(signum, frame):
        pass

    before = {sig: signal.signal(sig, mine) for sig in guard.ENDING_SIGNALS}
    try:
        seen = {}

        def job():
            seen.update({sig: signal.getsignal(sig) for sig in guard.ENDING_SIGNALS})
            return 1

        assert guard.guarded(job) == 1
        assert all(h is guard._on_signal for h in seen.values())          # during the command
        assert all(signal.getsignal(sig) is mine for sig in guard.ENDING_SIGNALS)   # after it
        res = CliRunner().invoke(cli, ["validate", str(tmp_path / "absent.yaml")])
        assert res.exit_code == 2
        assert all(signal.getsignal(sig) is mine for sig in guard.ENDING_SIGNALS)
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)


def test_run_names_the_hardware_chain_its_esc_sees():
    """`run` prints the chain it runs on: the config's, which `--set controller=FILE` keeps unless the
    file sets `hardware:` itself (its keys merge over the config's controller)."""
    from ivdc_bench.config import load_config
    from ivdc_bench.procedures.conditions import hardware_line

    configs = Path(__file__).resolve().parents[2] / "configs"
    default = hardware_line(load_config(configs / "fmvss126.yaml").config)
    assert default == ("hardware: the production chain (controller.hardware), ECU every 10 ms; "
                       "tire relaxation length 0.3 m")
    swapped = load_config(configs / "fmvss126.yaml", [f"controller={configs / 'controllers' / 'ivdc_tuned.yaml'}"])
    assert hardware_line(swapped.config) == default
    ideal = load_config(configs / "fmvss126.yaml", [f"controller.hardware={configs / 'hardware' / 'ideal.yaml'}"])
    assert hardware_line(ideal.config).startswith("hardware: the ideal chain (controller.hardware), ECU every 1 ms")
    assert hardware_line(load_config(configs / "thesis_ideal.yaml").config).endswith("tire relaxation off")
