"""The measured-input replay: a logged handwheel angle and speed drive the plant.

Stated tolerances: replaying the bench's own uncontrolled SwD and SIS runs (their recorded
handwheel, S7.11.1 filtered) reproduces their yaw rate within 0.5 deg/s and their speed within
0.1 km/h; the replay's entry speed from a noisy (0.05 km/h) speed channel within 0.05 km/h.
"""

import numpy as np
import pandas as pd
import pytest

from ivdc_bench import results
from ivdc_bench.config import load_config
from ivdc_bench.errors import DataError
from ivdc_bench.measured.log_run import LoggedRun
from ivdc_bench.measured.replay import replay_input, simulate_replay
from ivdc_bench.measured.synthetic import Logger, logger_frame, mapping_for
from ivdc_bench.procedures import maneuvers
from ivdc_bench.procedures.context import context_from_config, make_batch, simulate
from ivdc_bench.units import DEG, KPH


def test_replay_handwheel_interpolates_and_broadcasts_like_the_other_profiles():
    a = np.array([[0.0, 1.0, 2.0, 3.0], [0.0, -1.0, -2.0, -3.0]])
    assert maneuvers.replay_handwheel(0.15, a, 0.1).tolist() == pytest.approx([1.5, -1.5])
    column = maneuvers.replay_handwheel(np.array([[-1.0], [0.05], [0.3], [9.0]]), a, 0.1)
    assert column.shape == (4, 2) and column[:, 0].tolist() == pytest.approx([0.0, 0.5, 3.0, 3.0])
    assert maneuvers.replay_handwheel(np.array([0.05, 0.25]), a, 0.1).tolist() == pytest.approx([0.5, -2.5])
    assert maneuvers.replay_handwheel(np.array([0.05, 0.25]), a[0], 0.1, t_start_s=0.05).tolist() == (
        pytest.approx([0.0, 2.0]))
    profile = maneuvers.Profile(maneuvers.replay_handwheel, {"angle_rad": a}, dt_s=0.1)
    assert profile.take(np.array([1]))(np.array([[0.2]])).tolist() == [[-2.0]]


@pytest.fixture(scope="module")
def bench_runs():
    """The bench's own uncontrolled SwD (150 deg ccw, 100 deg cw) and a SIS ramp, and their context."""
    ctx = context_from_config(load_config("configs/fmvss126.yaml").config)
    amp, d = np.array([150.0, 100.0]) * DEG, np.array([1.0, -1.0])
    hw = maneuvers.Profile(maneuvers.swd_handwheel, {"amplitude_rad": amp, "direction": d}, t_start_s=2.0)
    b, p = make_batch(ctx, hw, ["a", "b"], speed_mps=80 * KPH, hold_speed=False, mu=ctx.road_mu, afs=False,
                      dyc=False, t_end_s=6.5)
    swd = simulate(ctx, b, p)
    hw = maneuvers.Profile(maneuvers.sis_handwheel, {"direction": np.array([1.0])}, rate_rad_s=13.5 * DEG,
                           t_start_s=2.0)
    b, p = make_batch(ctx, hw, ["s"], speed_mps=80 * KPH, hold_speed=True, mu=ctx.road_mu, afs=False, dyc=False,
                      t_end_s=6.0)
    sis = simulate(ctx, b, p)
    return ctx, [swd.run(0), swd.run(1), sis.run(0)]


def _logged(r):
    return LoggedRun("sim", r["time_s"], r["handwheel_rad"], r["yaw_rate_rad_s"], r["ay_mps2"], speed_mps=r["vx_mps"])


def test_replaying_the_benchs_own_runs_reproduces_them(bench_runs):
    ctx, runs = bench_runs
    inputs = [replay_input(_logged(r), f"r{i}", kind=k, controller=False)
              for i, (r, k) in enumerate(zip(runs, ("swd", "swd", "sis")))]
    assert [i.hold_speed for i in inputs] == [False, False, True]       # SwD coasting, SIS held (auto)
    _, sims = simulate_replay(ctx, inputs)
    for r, s, inp in zip(runs, sims, inputs):
        assert s["time_s"][-1] == pytest.approx(inp.duration_s)
        yaw = np.interp(s["time_s"], r["time_s"], r["yaw_rate_rad_s"])
        assert np.max(np.abs(yaw - s["yaw_rate_rad_s"])) / DEG < 0.5
        assert abs(s["vx_mps"][-1] - r["vx_mps"][-1]) / KPH < 0.1


def test_replay_input_zeroes_the_handwheel_and_takes_the_entry_speed(bench_runs):
    _, runs = bench_runs
    r = runs[0]
    rng = np.random.default_rng(3)
    run = LoggedRun("x", r["time_s"], r["handwheel_rad"] + 2.0 * DEG, r["yaw_rate_rad_s"], r["ay_mps2"],
                    speed_mps=r["vx_mps"] + 0.05 * KPH * rng.standard_normal(r["time_s"].size))
    inp = replay_input(run, "x", kind="swd")
    assert inp.zeroing_s is not None and inp.zeroing_s[1] < 2.0      # the static pre-steer window
    assert np.median(inp.handwheel_rad[inp.t_s < 1.5]) / DEG == pytest.approx(0.0, abs=0.02)
    assert inp.speed_mps / KPH == pytest.approx(80.0, abs=0.05)
    assert any("offset +2.00 deg" in n for n in inp.notes)
    held = LoggedRun("y", r["time_s"], r["handwheel_rad"], r["yaw_rate_rad_s"], r["ay_mps2"],
                     speed_mps=np.full(r["time_s"].size, 70 * KPH))
    assert replay_input(held, "y").hold_speed is True                   # auto: a held speed is held
    bare = LoggedRun("z", r["time_s"], r["handwheel_rad"], r["yaw_rate_rad_s"], r["ay_mps2"])
    z = replay_input(bare, "z", longitudinal="hold")
    assert z.hold_speed and z.speed_mps / KPH == pytest.approx(80.0) and any("nominal 80" in n for n in z.notes)
    with pytest.raises(DataError, match="longitudinal must be one of"):
        replay_input(bare, "z", longitudinal="brake")


def test_replay_from_a_run_config(tmp_path, bench_runs, monkeypatch):
    """``procedures.replay`` of a run config: the logs replayed, the model's time series written
    (and in the explorer), a log that cannot be read a row with its message."""
    from ivdc_bench.bench import run_bench

    _, runs = bench_runs
    logger = Logger(channels=("handwheel", "yaw_rate", "lateral_acceleration", "roll", "speed"))
    logs = tmp_path / "logs"
    logs.mkdir()
    for name, r in (("swd_a.csv", runs[0]), ("sis_s.csv", runs[2])):
        true = {"handwheel": r["handwheel_rad"], "yaw_rate": r["yaw_rate_rad_s"],
                "lateral_acceleration": r["ay_mps2"], "roll": r["roll_rad"], "speed": r["vx_mps"]}
        logger_frame(r["time_s"], true, logger, np.random.default_rng(1)).to_csv(logs / name, index=False)
    (logs / "broken.csv").write_text("Time[ms],SWA[deg]\n1,2\n")
    import yaml

    (tmp_path / "map.yaml").write_text(yaml.safe_dump(mapping_for(logger)))
    (tmp_path / "replay.yaml").write_text(
        f"extends: {Path_configs()}/fmvss126.yaml\nname: replay\nprocedures:\n  sis: null\n  swd: null\n  dlc: null\n"
        f"  replay: {{logs: ['{logs}/*.csv'], mapping: '{tmp_path / 'map.yaml'}', controller: 'off'}}\n")
    loaded = load_config(tmp_path / "replay.yaml", allow_outside=True)
    summary = run_bench(loaded, tmp_path / "out", render_report=True)
    rows = {r["file"].split("/")[-1]: r for r in summary.tables["replay"]}
    assert rows["broken.csv"]["status"] == "error" and "not in the file" in rows["broken.csv"]["message"]
    for name, kind, driving in (("swd_a.csv", "swd", "coast"), ("sis_s.csv", "sis", "hold")):
        r = rows[name]
        assert r["status"] == "replayed" and r["kind"] == kind and r["longitudinal"] == driving, r
        assert r["entry_speed_kph"] == pytest.approx(80.0, abs=0.1)
        assert r["rms_difference_yaw_rate_deg_s"] < 0.3          # the log was this plant: the replay is it
        assert r["max_abs_yaw_rate_model_deg_s"] == pytest.approx(r["max_abs_yaw_rate_log_deg_s"], rel=0.05)
    assert summary.block("replay")["replayed"] == 2 and summary.block("replay")["not_replayed"] == 1
    ts = results.read_timeseries(tmp_path / "out", "replay", "swd_a")
    assert {"time_s", "yaw_rate_rad_s", "brake_lf_nm", "side_slip_rad"} <= set(ts.columns)
    html = (tmp_path / "out" / "report.html").read_text()
    assert "Replayed logs (the model)" in html and "swd_a: the model replaying" in html
    assert pd.read_csv(tmp_path / "out" / "tables" / "replay.csv").shape[0] == 3


def Path_configs():
    from pathlib import Path

    return (Path(__file__).resolve().parents[2] / "configs").as_posix()
