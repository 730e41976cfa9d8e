"""Where a step of the compiled loop spends its time, by function: ``python -m benchmarks.step_profile``.

Samples controlled 270 deg SwD runs with ``perf`` (Linux; ``apt-get install linux-perf``) and
attributes the samples to the loop's compiled functions and the C library's, in nanoseconds a
step. numba gives ``perf`` no symbols for its code, so the workload (a child process) compiles
the loop into an empty cache folder (compiled code, unlike cached code, tells where each of its
functions starts: ``library.get_pointer_to_function``) and writes those addresses; a sample in
numba's code belongs to the function that starts at or below it. The kernels numba inlines
(``elementary.atan``, ``tire.peak_friction``, ...) count to their caller. The first run, and
the compile, fall outside the samples' window only in time, not in ``perf``'s record: the
compile's samples are in ``libllvmlite`` and ``libpython``, which are not counted here.

Nothing here asserts a speed; ``--runs`` sets the work (400 controlled runs by default, about
4 s on the 2-core machine).
"""

from __future__ import annotations

import argparse
import bisect
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: Sampling frequency [Hz].
FREQUENCY_HZ = 4000


def _workload(runs: int, out: str) -> None:
    """The child: compile the loop (an empty cache), run ``runs`` controlled SwD runs, write the
    addresses of the loop's functions and the steps simulated to ``out`` (JSON)."""
    from ivdc_bench.sim import compile_ahead

    compile_ahead.limit_cores(1)          # compile here: the helper's cached code has no addresses
    from benchmarks.bench import Swd
    from ivdc_bench.sim.loop import advance

    swd = Swd()
    batch, params = swd.batch(1, True, t_end=swd.t_cos + 1.0)
    swd.run(batch, params)
    for _ in range(runs):
        swd.run(batch, params)
    sig = advance.signatures[0]
    library = advance.overloads[sig].library
    names = re.findall(r"define [^@]*@(\S+)\(", advance.inspect_llvm(sig))
    addresses = {}
    for name in names:
        try:
            addresses[name] = library.get_pointer_to_function(name)
        except Exception:  # noqa: BLE001 - a wrapper without an address is not a kernel
            pass
    steps = (runs + 1) * round(batch.t_end_s / swd.ctx.settings.dt_s)
    Path(out).write_text(json.dumps({"addresses": addresses, "steps": steps}))


def kernel_name(symbol: str) -> str:
    """``ivdc_bench.plant.tire.tire_forces`` from numba's mangled
    ``_ZN10ivdc_bench5plant4tire11tire_forcesB3v51B52...``."""
    parts, rest = [], symbol[3:] if symbol.startswith("_ZN") else symbol
    while rest and rest[0].isdigit():
        n = re.match(r"\d+", rest).group()
        parts.append(rest[len(n):len(n) + int(n)])
        rest = rest[len(n) + int(n):]
    return ".".join(parts) if parts else symbol


def attribute(report: str, addresses: dict) -> Counter:
    """Samples per function from ``perf report -n --sort dso,sym`` text: a sample in numba's
    code ("[JIT]") goes to the compiled function at or below its address (``addresses``: mangled
    name -> start), a sample in the C library (``libm``) to its symbol; others are not counted."""
    starts = sorted((a, kernel_name(n)) for n, a in addresses.items())
    keys = [a for a, _ in starts]
    out = Counter()
    for line in report.splitlines():
        fields = line.split()
        if len(fields) < 4 or line.lstrip().startswith("#"):
            continue
        try:
            samples = int(fields[1])
        except ValueError:
            continue
        if "[JIT]" in line:
            try:
                address = int(fields[-1], 16)
            except ValueError:
                continue
            i = bisect.bisect_right(keys, address) - 1
            out[starts[i][1] if i >= 0 else "numba code before the loop's"] += samples
        elif "libm" in line:
            out["libm " + fields[-1].lstrip("_")] += samples
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=400, help="controlled SwD runs sampled")
    parser.add_argument("--workload", metavar="OUT", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.workload:
        _workload(args.runs, args.workload)
        return 0
    if shutil.which("perf") is None:
        print("step_profile: perf is not installed (apt-get install linux-perf)")
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        data, out = os.path.join(tmp, "perf.data"), os.path.join(tmp, "addresses.json")
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "cache"),
                   PYTHONPATH=os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p))
        rec = subprocess.run(["perf", "record", "-q", "-F", str(FREQUENCY_HZ), "-o", data, sys.executable, "-m",
                              "benchmarks.step_profile", "--runs", str(args.runs), "--workload", out],
                             cwd=REPO, env=env, capture_output=True, text=True)
        if rec.returncode != 0 or not os.path.exists(out):
            print(f"step_profile: the sampled run failed: {(rec.stderr or '').strip()[-300:]}")
            return 2
        report = subprocess.run(["perf", "report", "-n", "-i", data, "--no-children", "--sort", "dso,sym"],
                                capture_output=True, text=True).stdout
        meta = json.loads(Path(out).read_text())
    counts = attribute(report, meta["addresses"])
    total = sum(counts.values())
    per_step = 1e9 / FREQUENCY_HZ / meta["steps"]
    print(f"{args.runs + 1} controlled 270 deg SwD runs, {meta['steps']} steps, {total} samples in the loop's "
          f"code and the C library: {total * per_step:.0f} ns a step")
    for name, n in counts.most_common():
        print(f"{n * per_step:8.0f} ns a step {100.0 * n / total:6.1f} %  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
