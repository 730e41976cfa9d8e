"""Logs as they come off a real car, judged by this checkout or another: ``python -m benchmarks.measured_logs``.

Writes the logs of issue 31's first part with this checkout's logger model
(:mod:`ivdc_bench.measured.synthetic` over the closed-form SwD of ``tests/synthetic_swd.py``):
a position channel with 1 cm RTK-GPS noise at 100 Hz and 1 kHz over N seeds, a car spinning at
186 deg/s, a 100 Hz log with 20 ms peak-to-peak time jitter, a 1 kHz log with one 20 ms dropout,
a flipped handwheel, a speed in km/h mapped as m/s, a file whose layout fits but whose data are
wrong beside another layout, a SIS ramp with a hold at the top, and a run commanded at 108.0 deg
where the bench's A gives 108.5; then judges them with ``evaluate_logs`` of the tree given
(``--tree DIR``, default this checkout) in a fresh process, and prints what each gives: the
status and message, the displacement scatter, the steer rate, the amplitude judged.

    python -m benchmarks.measured_logs [--seeds 20] [--tree DIR] [--keep DIR]

``--tree`` is another checkout's root (e.g. an export of the commit before: ``git archive e7344e0
| tar -x -C /tmp/before``); only ``evaluate_logs`` of that tree is used.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]

#: The judging side, run in a fresh process with the tree's package first on the path; prints JSON.
JUDGE = r'''
import json, sys, tempfile
from ivdc_bench.measured.evaluate import evaluate_logs
cases = json.loads(sys.argv[1])
out = {}
for name, c in cases.items():
    try:
        s = evaluate_logs(c["paths"], c["mapping"], out_dir=tempfile.mkdtemp() + "/o", render_report=False,
                          a_deg=c.get("a_deg"), displacement=c.get("displacement", "integrated"))
    except Exception as exc:
        out[name] = {"exception": f"{type(exc).__name__}: {exc}"}
        continue
    out[name] = {"files": [{k: e.get(k) for k in ("file", "status", "message", "amplitude_deg")} for e in s["files"]],
                 "swd": [{k: r.get(k) for k in ("run_id", "displacement_m", "bos_s", "outcome", "passed",
                                                  "amplitude_deg", "responsiveness_applies")}
                         for r in s["tables"].get("swd", [])],
                 "sis": [{"steer_rate_deg_s": r.get("steer_rate_deg_s")} for r in s["tables"].get("sis", [])]}
print(json.dumps(out, default=str))
'''


def _write(root, name, s, logger, seed=0, edit=None, t_end=None):
    from ivdc_bench.measured.synthetic import logger_frame

    t, true = s.true(s.cos + 3.0 if t_end is None else t_end)
    frame = logger_frame(t, true, logger, np.random.default_rng(seed))
    if edit is not None:
        frame = edit(frame)
    path = root / name
    frame.to_csv(path, index=False)
    return str(path)


def _mapping(root, name, data):
    path = root / name
    path.write_text(yaml.safe_dump(data))
    return str(path)


def write_cases(root: Path, seeds: int) -> dict:
    """The logs and mappings of every case, and what to judge them with."""
    sys.path.insert(0, str(ROOT))
    from ivdc_bench.measured.synthetic import Logger, logger_frame, mapping_for
    from ivdc_bench.procedures.maneuvers import sis_handwheel
    from ivdc_bench.units import DEG, KPH, G
    from tests.procedures.test_measured_realistic import Spin
    from tests.synthetic_swd import ClosedFormSwd

    def swd(amp, d=1):
        return ClosedFormSwd(amp, d, t0=2.0)

    all_ch = ("handwheel", "yaw_rate", "lateral_acceleration", "roll", "speed", "lateral_position")
    cases = {}
    for rate in (100, 1000):
        lg = Logger(rate_hz=rate, channels=all_ch)
        d = root / f"position_{rate}hz"
        d.mkdir()
        cases[f"position {rate} Hz"] = {"paths": [_write(d, f"r{k:02d}.csv", swd(100.0), lg, k) for k in range(seeds)],
                                        "mapping": _mapping(d, "m.yaml", mapping_for(lg)), "a_deg": 20.0,
                                        "displacement": "position",
                                        "truth": float(swd(100.0).displacement())}
    lg = Logger()
    base = _mapping(root, "m.yaml", mapping_for(lg))
    cases["spin 186 deg/s"] = {"paths": [_write(root, "spin.csv", Spin(120.0, t0=2.0), lg)], "mapping": base,
                               "a_deg": 20.0}
    jit = Logger(rate_hz=100.0, jitter_pp_s=0.020)
    cases["jitter 20 ms p-p at 100 Hz"] = {"paths": [_write(root, "jitter.csv", swd(100.0), jit, 3)],
                                           "mapping": _mapping(root, "mj.yaml", mapping_for(jit)), "a_deg": 20.0}
    gap = Logger(rate_hz=1000.0, dropouts=((3.0, 0.020),))
    cases["one 20 ms dropout at 1 kHz"] = {"paths": [_write(root, "dropout.csv", swd(100.0), gap, 3)],
                                           "mapping": _mapping(root, "mg.yaml", mapping_for(gap)), "a_deg": 20.0}
    hw = lg.column("handwheel")
    cases["flipped handwheel"] = {"paths": [_write(root, "flipped.csv", swd(60.0), lg,
                                                   edit=lambda f: f.assign(**{hw: -f[hw]}))],
                                  "mapping": base, "a_deg": 20.0}
    kph = mapping_for(lg)
    kph["channels"]["speed"] = {"column": lg.column("speed"), "unit": "m/s"}
    cases["km/h mapped as m/s"] = {"paths": [_write(root, "kph.csv", swd(60.0), lg)],
                                   "mapping": _mapping(root, "mk.yaml", kph), "a_deg": 20.0}
    yaw = lg.column("yaw_rate")

    def nan_gap(f):
        f.loc[400:409, yaw] = np.nan
        return f

    other = {"time": {"column": "t", "unit": "s"}, "handwheel": {"column": "steer", "unit": "deg"},
             "yaw_rate": {"column": "r", "unit": "deg/s"}, "lateral_acceleration": {"column": "ay", "unit": "g"}}
    cases["layouts: the fitting one's problem"] = {
        "paths": [_write(root, "layouts.csv", swd(60.0), lg, edit=nan_gap)],
        "mapping": _mapping(root, "ml.yaml", {"layouts": [
            {"name": "logger B", "channels": other}, {"name": "logger A", "channels": mapping_for(lg)["channels"]}]}),
        "a_deg": 20.0}
    t = np.arange(0.0, 9.0, 1e-3)
    hw_t = sis_handwheel(t, 13.5 * DEG, 1, t_start_s=2.0, max_angle_rad=54.0 * DEG)
    ay = 0.3 * G * hw_t / (20.0 * DEG)
    true = {"handwheel": hw_t, "yaw_rate": ay / (80 * KPH), "lateral_acceleration": ay, "roll": 0.4 * DEG * ay,
            "speed": np.full_like(t, 80 * KPH)}
    sis = root / "sis_hold.csv"
    logger_frame(t, true, lg, np.random.default_rng(1)).to_csv(sis, index=False)
    cases["SIS ramp 13.5 deg/s with a hold"] = {"paths": [str(sis)], "mapping": base, "a_deg": None}
    cmd = dict(mapping_for(lg), runs=[{"file": "swd_108.csv", "amplitude_deg": 108.0}])
    cases["commanded 108.0 deg, A = 21.7 deg (5A = 108.5)"] = {
        "paths": [_write(root, "swd_108.csv", swd(108.0), lg)], "mapping": _mapping(root, "mc.yaml", cmd),
        "a_deg": 21.7}
    return cases


def judge(cases: dict, tree: Path) -> dict:
    env_path = str(tree)
    proc = subprocess.run([sys.executable, "-c", JUDGE, json.dumps({k: {kk: vv for kk, vv in c.items() if kk != "truth"}
                                                                     for k, c in cases.items()})],
                          capture_output=True, text=True, env={"PYTHONPATH": env_path, "PATH": "/usr/bin:/bin"},
                          cwd=env_path)
    if proc.returncode != 0:
        raise SystemExit(proc.stderr[-3000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--tree", type=Path, default=ROOT)
    ap.add_argument("--keep", type=Path, default=None, help="write the logs here (default: a temporary folder)")
    args = ap.parse_args(argv)
    root = args.keep or Path(tempfile.mkdtemp(prefix="measured_logs_"))
    root.mkdir(parents=True, exist_ok=True)
    cases = write_cases(root, args.seeds)
    got = judge(cases, args.tree.resolve())
    print(f"tree: {args.tree.resolve()}  logs: {root}")
    for name, c in cases.items():
        r = got[name]
        if "exception" in r:
            print(f"- {name}: {r['exception'][:300]}")
            continue
        if "truth" in c:
            err = [1e3 * (row["displacement_m"] - c["truth"]) for row in r["swd"]]
            judged = sum(f["status"] == "judged" for f in r["files"])
            print(f"- {name}: {judged} of {len(r['files'])} judged; displacement from the position channel - closed "
                  f"form: mean {np.mean(err):+.1f} mm, sd {np.std(err, ddof=1):.1f} mm, range "
                  f"[{min(err):+.1f}, {max(err):+.1f}] mm")
            continue
        for f in r["files"]:
            extra = ""
            if r["swd"]:
                row = r["swd"][0]
                extra = (f" [outcome {row['outcome']}, passed {row['passed']}, amplitude judged "
                         f"{row['amplitude_deg']}, responsiveness applies {row['responsiveness_applies']}]")
            if r["sis"]:
                extra = f" [steer rate {r['sis'][0]['steer_rate_deg_s']:.2f} deg/s]"
            print(f"- {name}: {f['status']}: {f['message'][:260]}{extra}")


if __name__ == "__main__":
    main()
