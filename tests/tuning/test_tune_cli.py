"""``ivdc-bench tune`` end to end through the CLI on a reduced series: the YAML out, the storage's
resumption (also after a Ctrl-C), the same seed's same trials, infeasible and failing trials, bad
inputs."""

import csv
import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

optuna = pytest.importorskip("optuna")

from ivdc_bench.cli.commands import cli  # noqa: E402
from ivdc_bench.config import load_config  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
QUICK = REPO / "configs" / "quick.yaml"

#: The quick config on the ideal hardware chain with the setting searched there (controllers/ivdc.yaml;
#: tests/conftest.py IDEAL_CHAIN), where a setting near it is feasible.
ON_IDEAL_CHAIN = f"""controller:
  extends: {REPO / 'configs' / 'controllers' / 'ivdc.yaml'}
  hardware: {REPO / 'configs' / 'hardware' / 'ideal.yaml'}
vehicle:
  tire: {{relaxation_length_lateral_m: null, relaxation_length_longitudinal_m: null}}
"""
#: A reduced training series: one SIS run each way, the SwD at 60 and 270 deg counter-clockwise.
TINY = f"extends: {QUICK}\nname: tiny tune\n" + ON_IDEAL_CHAIN
SPACE = """name: tiny
description: two keys near the production setting's, on a reduced series
parameters:
  controller.gains.afs_yaw.k2: {low: 4.0, high: 4.3}
  controller.dyc.yaw_rate_threshold_deg_s: {low: 4.5, high: 5.0, description: "DYC deadband"}
  controller.rho.chi[1]: {low: 0.6, high: 0.63}
objective: {weights: {brake_energy_kj: 1.0, afs_angle_deg_s: 0.5}}
training: {dyc_only: false, dlc: null}
"""
HELD = f"""extends: {QUICK}
name: tiny held-out
procedures:
  dlc: {{enabled: false}}
  held_out:
    variants: [{{name: "mu 1.0", mu: 1.0}}]
    directions: [ccw]
""" + ON_IDEAL_CHAIN


@pytest.fixture
def files(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    (tmp_path / "space.yaml").write_text(SPACE)
    (tmp_path / "held.yaml").write_text(HELD)
    return tmp_path


def _tune(files, out, *extra, trials=3, seed=1):
    args = ["tune", str(files / "tiny.yaml"), "--space", str(files / "space.yaml"), "--trials", str(trials),
            "--seed", str(seed), "-o", str(out), "-q", "--allow-outside", *extra]
    return CliRunner().invoke(cli, args)


def _trials(out):
    with open(out / "trials.csv") as f:
        return [{k: v for k, v in r.items() if k != "eval_s"} for r in csv.DictReader(f)]


def test_tiny_study_writes_a_gains_and_a_controller_file_a_run_can_name(files):
    out = files / "out"
    res = _tune(files, out, "--held-out", str(files / "held.yaml"), "--held-out-top", "1")
    assert res.exit_code == 0, res.output
    assert res.output.startswith("BEST SET: trial ") and "held-out check passes" in res.output
    summary = json.loads((out / "tune.json").read_text())
    best = summary["best"]
    gains = yaml.safe_load((out / "best_gains.yaml").read_text())
    assert gains["afs_yaw"]["k2"] == best["values"]["controller.gains.afs_yaw.k2"]
    ctrl = yaml.safe_load((out / "best_controller.yaml").read_text())
    assert ctrl["gains"] == "best_gains.yaml" and ctrl["tuning"]["command"].startswith("ivdc-bench tune ")
    # a run config names the controller file: it gives the best trial's values
    cfg = load_config(QUICK, [f"controller={out / 'best_controller.yaml'}"], allow_outside=True).config
    assert cfg.controller.gains.afs_yaw.k2 == best["values"]["controller.gains.afs_yaw.k2"]
    assert cfg.controller.dyc.yaw_rate_threshold_deg_s == best["values"]["controller.dyc.yaw_rate_threshold_deg_s"]
    assert cfg.controller.rho.chi[1] == best["values"]["controller.rho.chi[1]"]
    assert cfg.controller.rho.chi[0] == 0.0 and cfg.controller.rho.chi[2] == 1.0
    assert cfg.controller.tuning.summary.startswith("Searched by ivdc-bench tune")
    # the start (enqueued as trial 0) and two sampled trials; the held-out check apart
    rows = _trials(out)
    assert len(rows) == 3 and rows[0]["controller.gains.afs_yaw.k2"] == "4.16"
    assert [h["label"] for h in summary["held_out"]][0] == "start" and summary["held_out"][1]["passed"] is True
    assert summary["held_out"][1]["variants"][0]["variant"] == "mu 1.0"
    assert summary["fmvss126"]["best"]["rows"] and summary["fmvss126"]["start"]["a_deg"] is not None
    html = (out / "tune.html").read_text()
    for section in ("outcome", "best-set", "training", "held-out", "fmvss126", "history", "pareto", "importances",
                    "trials"):
        assert f'id="{section}"' in html
    assert "<svg" in html and "http://" not in html.replace("http://www.w3.org", "")


def test_resume_continues_the_study_and_the_same_seed_gives_the_same_trials(files):
    out = files / "out"
    assert _tune(files, out, "--held-out-top", "0", "--no-report").exit_code == 0
    first = _trials(out)
    res = _tune(files, out, "--held-out-top", "0", "--no-report", trials=5)
    assert res.exit_code == 0, res.output
    again = _trials(out)
    assert len(again) == 5 and again[:3] == first
    # another folder, the same seed: the same five trials
    assert _tune(files, files / "twin", "--held-out-top", "0", "--no-report", trials=5).exit_code == 0
    assert _trials(files / "twin") == again
    # another seed: other trials
    assert _tune(files, files / "other", "--held-out-top", "0", "--no-report", trials=5, seed=2).exit_code == 0
    assert _trials(files / "other")[1:] != again[1:]
    # a study resumed with another seed is refused (exit 2)
    res = _tune(files, out, "--held-out-top", "0", trials=6, seed=9)
    assert res.exit_code == 2 and "made with other settings" in res.output


def test_infeasible_trials_are_recorded_and_exit_1(files):
    (files / "space.yaml").write_text(SPACE + "constraints: {max_window_ratio: 0.5}\n")
    out = files / "out"
    res = _tune(files, out, "--held-out-top", "0")
    assert res.exit_code == 1 and res.output.startswith("NO FEASIBLE SET")
    rows = _trials(out)
    assert len(rows) == 3 and all(r["feasible"] == "False" and "whole-window ratio" in r["violations"] for r in rows)
    assert not (out / "best_gains.yaml").exists() and (out / "tune.html").exists()


def test_a_failing_trial_is_recorded_and_the_study_goes_on(files, monkeypatch):
    from ivdc_bench.tuning import objective
    from ivdc_bench.tuning import study as st

    calls = {"n": 0}

    def flaky(job):
        calls["n"] += 1
        if calls["n"] == 2:
            raise FloatingPointError("the trial's simulation raised")
        return objective.evaluate(job)

    monkeypatch.setattr(st, "evaluate", flaky)
    out = files / "out"
    res = _tune(files, out, "--held-out-top", "0", "--no-report", trials=4)
    assert res.exit_code == 0, res.output
    rows = _trials(out)
    assert [r["state"] for r in rows].count("FAIL") == 1
    failed = next(r for r in rows if r["state"] == "FAIL")
    assert failed["error"] == "FloatingPointError: the trial's simulation raised"
    assert len(rows) == 4


def test_bad_space_exits_2_naming_file_and_key(files):
    (files / "space.yaml").write_text("name: x\nparameters:\n  controller.gains.afs_yaw.k9: {low: 1, high: 2}\n")
    out = files / "out"
    res = _tune(files, out)
    assert res.exit_code == 2
    assert f"{files / 'space.yaml'}: parameters.controller.gains.afs_yaw.k9: the config has no key" in res.output
    assert not out.exists()
    res = CliRunner().invoke(cli, ["tune", str(files / "tiny.yaml"), "--space", str(files / "space.yaml"),
                                   "--trials", "1", "--scheduler", "tcp://127.0.0.1:1"])
    assert res.exit_code == 2 and "--scheduler needs --executor dask" in res.output


def _storage_complete(db):
    import sqlite3

    if not db.exists():
        return 0
    try:
        with sqlite3.connect(db) as con:
            return con.execute("select count(*) from trials where state = 'COMPLETE'").fetchone()[0]
    except sqlite3.Error:
        return 0


def _command(files, out, trials):
    return [sys.executable, "-m", "ivdc_bench.cli", "tune", str(files / "tiny.yaml"), "--space",
            str(files / "space.yaml"), "--trials", str(trials), "--seed", "5", "-o", str(out), "--held-out-top", "0",
            "--no-report", "--allow-outside"]


def test_ctrl_c_loses_no_finished_trial_and_the_resumed_study_ends_as_an_uninterrupted_one(files):
    n = 30                     # a trial of the tiny study takes about 0.1 s: room to interrupt after 3
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    whole = subprocess.run(_command(files, files / "whole", n), cwd=REPO, env=env, capture_output=True, text=True,
                           timeout=600)
    assert whole.returncode == 0, whole.stderr
    out = files / "cut"
    # As from a terminal: Ctrl-C not ignored, whatever this process's signal dispositions are (an
    # ignored SIGINT is inherited and Python then keeps ignoring it: a suite started as a background
    # job of a non-interactive shell ignores it, and the study ran to its end).
    proc = subprocess.Popen(_command(files, out, n), cwd=REPO, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # interrupt once three trials have reported (their lines on stderr: a trial is told to the
    # storage before its line is printed)
    seen, reported = [], 0
    for line in proc.stderr:
        seen.append(line)
        reported += line.lstrip().startswith("trial ")
        if reported >= 3:
            break
    proc.send_signal(signal.SIGINT)
    _, rest = proc.communicate(timeout=120)
    err = "".join(seen) + rest
    assert proc.returncode == 130, err
    done = _storage_complete(out / "study.db")
    assert 3 <= done < n
    resumed = subprocess.run(_command(files, out, n), cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    assert f"resuming at {done} of {n}" in resumed.stderr
    a, b = json.loads((files / "whole" / "tune.json").read_text()), json.loads((out / "tune.json").read_text())
    assert a["best"]["values"] == b["best"]["values"] and a["best"]["value"] == b["best"]["value"]
    def done(folder):
        return [(r["value"], r["controller.gains.afs_yaw.k2"]) for r in _trials(folder) if r["state"] == "COMPLETE"]

    assert done(files / "whole") == done(out)
    # the same set; its trial number is one higher in the resumed study when the interrupted trial
    # took a number (it is recorded as failed)
    def gains(folder):
        return re.sub(r"trial \d+", "trial N", (folder / "best_gains.yaml").read_text().split("\n", 3)[3])

    assert gains(files / "whole") == gains(out)


@pytest.mark.parametrize("runner", [("--jobs", "2"), pytest.param(("--executor", "dask", "--jobs", "2"),
                                                                   marks=pytest.mark.slow)])
def test_trials_in_parallel_give_the_trials_of_the_same_batches(files, runner):
    if "dask" in runner:
        pytest.importorskip("distributed")
    a = _tune(files, files / "a", "--held-out-top", "0", "--no-report", *runner, trials=5)
    assert a.exit_code == 0, a.output
    b = _tune(files, files / "b", "--held-out-top", "0", "--no-report", "--jobs", "2", trials=5)
    assert b.exit_code == 0, b.output
    assert _trials(files / "a") == _trials(files / "b")      # local processes or Dask: the same batches of two
    summary = json.loads((files / "a" / "tune.json").read_text())
    assert summary["jobs"] == 2 and summary["runner"] == ("dask" if "dask" in runner else "local processes")
