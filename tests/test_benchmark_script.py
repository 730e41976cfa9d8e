"""The benchmark script runs (quick sizes), so it does not rot. It asserts no speed."""

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_benchmark_quick_runs_and_prints_its_sections():
    res = subprocess.run([sys.executable, "-m", "benchmarks.bench", "--quick"], cwd=REPO,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    for section in ("Machine", "real-time factor", "throughput", "Halving the time step", "under test", "End to end",
                    "in a fresh process (wall s"):
        assert section in res.stdout, section


@pytest.mark.slow
def test_phases_alternate_two_trees_and_print_medians_and_the_pair_ratio():
    res = subprocess.run([sys.executable, "-m", "benchmarks.bench", "--phases", "--quick", "--tree", str(REPO),
                          "--pairs", "2"], cwd=REPO, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.count("median of 2 alternating repeats") == 2
    ratios = [line.split()[-2:] for line in res.stdout.splitlines() if line.startswith("total / first tree")]
    assert len(ratios) == 2
    for first, second in ratios:
        assert float(first) == 1.0 and 0.2 < float(second) < 5.0


def test_kernel_ab_times_two_renamed_copies_of_a_tree_in_one_process(tmp_path):
    """``benchmarks.kernel_ab`` copies each tree's package under its own name (every
    ``ivdc_bench`` in its sources renamed), imports both into one process and times their
    kernels (the plant's right-hand side, the tire forces, the ECU, a short run) in turns: here
    a tree against itself, as plain Python (``IVDC_NO_JIT``, no compile), a few calls."""
    import os

    code = ("import json, sys\nfrom benchmarks.kernel_ab import compare\n"
            f"res = compare(({str(REPO)!r}, {str(REPO)!r}), calls=3, turns=4, root={str(tmp_path)!r}, run_s=0.02)\n"
            "mods = {m: sys.modules[m].__file__ for m in ('ivdc_bench_a.plant.vehicle', 'ivdc_bench_b.plant.tire')}\n"
            "print(json.dumps({'res': res, 'mods': mods}))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=600,
                         env=dict(os.environ, IVDC_NO_JIT="1"))
    assert out.returncode == 0, out.stderr[-2000:]
    import json

    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert set(got["res"]) == {"rhs", "tires", "ecu", "run"}
    for r in got["res"].values():
        assert r["turns"] == 4 and r["a_ns"] > 0 and r["b_ns"] > 0 and 0.1 < r["ratio"] < 10
    for name, path in got["mods"].items():
        assert Path(path).is_relative_to(tmp_path), (name, path)      # the copies' code, not the checkout's
    import re

    copied = list(tmp_path.glob("ivdc_bench_a-*/ivdc_bench_a/**/*.py"))
    assert len(copied) == len(list((REPO / "ivdc_bench").rglob("*.py")))
    assert not [p for p in copied if re.search(r"\bivdc_bench\b", p.read_text(encoding="utf-8"))]


def test_step_profile_attributes_samples_to_the_function_at_or_below_them():
    """``benchmarks.step_profile`` reads ``perf report -n --sort dso,sym``: a sample in numba's
    code goes to the compiled function that starts at or below its address, one in the C library
    to its symbol, anything else is left out (a synthetic report with known answers)."""
    from benchmarks.step_profile import attribute, kernel_name

    assert kernel_name("_ZN10ivdc_bench5plant4tire11tire_forcesB3v51B52c8tJTIeFIjx") == \
        "ivdc_bench.plant.tire.tire_forces"
    assert kernel_name("_ZN10ivdc_bench3sim4loop7advanceB2v1B52c8") == "ivdc_bench.sim.loop.advance"
    addresses = {"_ZN10ivdc_bench5plant7vehicle3rhsB3v47B52x": 0x1000,
                 "_ZN10ivdc_bench5plant4tire11tire_forcesB3v5B52x": 0x2000}
    report = "\n".join([
        "# Samples: 1K of event 'cpu-clock'",
        "#",
        "    10.00%           70  [JIT] tid 1   [.] 0x0000000000001010",
        "     5.00%           30  [JIT] tid 1   [.] 0x0000000000001fff",
        "     9.00%           55  [JIT] tid 1   [.] 0x0000000000002000",
        "     1.00%            5  [JIT] tid 1   [.] 0x0000000000000010",
        "     4.00%           25  libm.so.6     [.] __ieee754_pow_fma",
        "    40.00%          400  libpython3.11.so.1.0  [.] _PyEval_EvalFrameDefault",
        "",
    ])
    got = attribute(report, addresses)
    assert got == {"ivdc_bench.plant.vehicle.rhs": 100, "ivdc_bench.plant.tire.tire_forces": 55,
                   "numba code before the loop's": 5, "libm ieee754_pow_fma": 25}
