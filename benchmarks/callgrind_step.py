"""Instruction counts of a batch's run-step and of its kernels, from valgrind's callgrind.

    python -m benchmarks.callgrind_step [--calls N]       # needs valgrind (Debian: apt-get install valgrind)

Counts do not drift with the machine's load, so two versions of a kernel compare on a busy
machine. This script runs itself under ``valgrind --tool=callgrind`` and dumps the counts
(``callgrind_control -d``) around each measured section: a section of no work (what a dump
costs), ``N`` calls of the plant's right-hand side, of the tire forces and of the ECU's period
(``benchmarks/kernel_ab.py``'s loops, the current tree), and a batch of 64 SwD runs (``--runs``) of
0.5 s and of 1.0 s (their difference per run-step: a simulation's fixed costs cancel), by the
scalar loop and in lanes (the prototype of :mod:`benchmarks.lanes_loop`). It prints the
instructions a call and a run-step, and the C library's functions of the batch a run-step
(numba's compiled code has no names for callgrind: its blocks are shown by address). Takes
5-15 minutes (valgrind runs the interpreter about 50 times slower).
"""

from __future__ import annotations

import argparse
import gc
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BATCH_RUNS = 64


def _dump(label: str) -> None:
    """Dump the counts so far as ``label`` and wait until the dump is written (on a loaded machine
    valgrind takes the request late; a section measured before it lands would count in the last)."""
    folder = os.environ.get("IVDC_CALLGRIND_DIR")
    before = len(os.listdir(folder)) if folder else 0
    subprocess.run(["callgrind_control", "-d", label, str(os.getpid())], capture_output=True)
    deadline = time.monotonic() + 300.0
    while folder and len(os.listdir(folder)) <= before and time.monotonic() < deadline:
        time.sleep(0.05)        # a few thousand instructions a look, counted in the section just ended
    time.sleep(0.5)


def child(calls: int, n_runs: int) -> None:
    """The measured process (under callgrind)."""
    import numpy as np

    from benchmarks import lanes_loop
    from benchmarks.bench import Swd
    from benchmarks.kernel_ab import Kernels

    k = Kernels("ivdc_bench", REPO, calls)
    swd = Swd()
    runs = {}
    for t in (0.5, 1.0):
        batch, params = swd.batch(n_runs, controlled=np.arange(n_runs) % 4 < 2,
                                  amplitudes_deg=np.linspace(45.0, 300.0, n_runs), t_end=t)
        runs[t] = (batch, params)
    _dump("start")
    _dump("null")
    for what in ("rhs", "tires", "ecu"):
        k.work[what](calls)
        _dump(what)
    in_lanes = lambda batch, params: lanes_loop.simulate(swd.ctx.vehicle, params, batch, swd.settings())  # noqa: E731
    for run in (swd.run, in_lanes):
        run(*runs[0.5])     # compiled (or loaded) outside the measured sections
    gc.collect()
    gc.disable()            # a collection of the whole heap in a section would count in it
    for run, name in ((swd.run, "batch"), (in_lanes, "lanes")):
        for rep in ("warm", ""):    # the first pair after other work counts more (measured): the second is kept
            for t in (0.5, 1.0):
                run(*runs[t])
                _dump(f"{name}{rep}_{t}")


def _functions(path: Path) -> dict:
    out = subprocess.run(["callgrind_annotate", "--threshold=100", str(path)], capture_output=True, text=True).stdout
    found = {}
    for line in out.splitlines():
        m = re.match(r"\s*([\d,]+) \([\d. %]+\)\s+(.*)$", line)
        if m:
            found[m[2][:100]] = int(m[1].replace(",", ""))
    return found


def _total(path: Path) -> int:
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith(("summary:", "totals:")):
            return int(line.split()[1])
    return 0


def callgrind_dumps(module: str, child_args: list, folder: Path) -> dict:
    """Run ``python -m module --child *child_args`` under callgrind, its dumps written into
    ``folder``; returns each dump's path by its section's label (the ``desc: Trigger`` line). A failed
    valgrind ends the benchmark with its error."""
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={folder / 'cg'}.%p", "--dump-instr=no",
           sys.executable, "-m", module, "--child", *child_args]
    res = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True,
                         env=dict(os.environ, IVDC_CALLGRIND_DIR=str(folder)))
    if res.returncode != 0:
        sys.exit(f"valgrind failed ({res.returncode}): {res.stderr.strip()[-800:]}")
    dumps = {}
    for p in folder.glob("cg.*.*"):
        desc = next((ln for ln in p.read_text(errors="replace").splitlines() if ln.startswith("desc: Trigger")), "")
        dumps[desc.rsplit(" ", 1)[-1]] = p
    return dumps


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--calls", type=int, default=20_000, help="kernel calls a section (default 20,000)")
    parser.add_argument("--runs", type=int, default=BATCH_RUNS, help=f"runs in the batch (default {BATCH_RUNS})")
    parser.add_argument("--keep", type=Path, default=None, metavar="DIR", help="copy the dumps into DIR")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        child(args.calls, args.runs)
        return
    with tempfile.TemporaryDirectory(prefix="ivdc-callgrind-") as d:
        dumps = callgrind_dumps("benchmarks.callgrind_step", ["--calls", str(args.calls), "--runs", str(args.runs)],
                                Path(d))
        null = _total(dumps["null"])
        print(f"callgrind instruction counts (a dump costs {null} instructions); each section's total: "
              + ", ".join(f"{k} {_total(p)}" for k, p in sorted(dumps.items())))
        if args.keep:
            for p in dumps.values():
                shutil.copy(p, args.keep)
        for what in ("rhs", "tires", "ecu"):
            print(f"{what:6s} {(_total(dumps[what]) - null) / args.calls:8.0f} instructions a call")
        steps = args.runs * 500
        for name, what in (("batch", "the scalar loop"), ("lanes", "in lanes")):
            a, b = _functions(dumps[f"{name}_0.5"]), _functions(dumps[f"{name}_1.0"])
            per_step = (_total(dumps[f"{name}_1.0"]) - _total(dumps[f"{name}_0.5"])) / steps
            print(f"batch of {args.runs} SwD runs, {what}: {per_step:8.0f} instructions a run-step; "
                  "by function (a run-step):")
            rows = sorted(((b.get(k, 0) - a.get(k, 0)) / steps, k) for k in set(a) | set(b))
            for v, fn in rows[::-1]:
                if v >= 5.0 and ("???:0x" in fn and "[???]" in fn or "libm" in fn or "/math/" in fn):
                    print(f"   {v:8.1f}  {fn}")


if __name__ == "__main__":
    main()
