"""The loop's first compile on two cores (ivdc_bench.sim.compile_ahead): the helper's kernels are
loaded from the cache, nothing compiles twice, and the results are the serial compile's to the bit."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ivdc_bench._kernels import jit as _jit
from tests.sim import test_loop

HERE = Path(__file__).resolve().parent


@pytest.mark.slow
@pytest.mark.skipif(_jit.NO_JIT or (os.cpu_count() or 1) < 2, reason="compiled kernels on two cores or more")
def test_a_cold_cache_compiles_on_two_cores_to_the_same_results(tmp_path):
    """Run from a folder that holds another copy of the package (a checkout beside an installed
    one): the helper still compiles the copy the command imported, whose cache entry it needs."""
    import shutil

    path = tmp_path / "cold.npz"
    shadow = tmp_path / "shadow"
    shutil.copytree(HERE.parents[1] / "ivdc_bench", shadow / "ivdc_bench",
                    ignore=shutil.ignore_patterns("__pycache__"))
    code = (f"import sys; sys.path.insert(0, {str(HERE.parents[1])!r})\n"
            "import ivdc_bench\n"
            f"assert ivdc_bench.__file__.startswith({str(HERE.parents[1])!r}), ivdc_bench.__file__\n"
            f"from tests.sim import test_loop; test_loop._dump({str(path)!r})\n"
            "from ivdc_bench.sim import compile_ahead, loop\n"
            "from ivdc_bench.plant import vehicle, driver\n"
            "from ivdc_bench.controller import ivdc\n"
            "print(compile_ahead.last_outcome)\n"
            "print(sum(ivdc.controller_step._cache_hits.values()), sum(ivdc.controller_step._cache_misses.values()))\n"
            "print(*(len(f.signatures) for f in (vehicle.rhs, loop.record_step, loop.integrate, driver.path_nearest,\n"
            "                                    driver.path_arc_position, driver.preview_handwheel, loop.advance)))\n")
    env = dict(os.environ, IVDC_CACHE_DIR=os.path.relpath(tmp_path / "cache", shadow))   # relative, too
    env.pop("NUMBA_CACHE_DIR", None)
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900,
                          cwd=shadow)
    assert proc.returncode == 0, proc.stderr[-3000:]
    outcome, hits, sigs = proc.stdout.strip().splitlines()[-3:]
    assert outcome == "two cores"
    assert hits.split() == ["1", "0"]               # the ECU came from the helper's cache entry
    assert sigs.split() == ["1"] * 7                # each kernel compiled for one signature only

    ref = np.load(path)
    for key, resp in test_loop.cases().items():
        assert resp.n_valid.tolist() == ref[f"{key}/#n_valid"].tolist()
        for name, v in resp.signals.items():
            assert np.array_equal(v, ref[f"{key}/{name}"], equal_nan=True), (key, name)


def _state():
    """A loop state as :func:`ivdc_bench.sim.simulate.simulate` builds it, captured."""
    from ivdc_bench.sim import compile_ahead

    seen = []
    real = compile_ahead.before_first_loop
    compile_ahead.before_first_loop = seen.append
    try:
        test_loop.cases()
    finally:
        compile_ahead.before_first_loop = real
    return seen[0]


@pytest.mark.skipif(_jit.NO_JIT, reason="signatures of compiled kernels")
def test_a_failing_helper_leaves_the_compile_to_the_loop(monkeypatch):
    """A helper that fails is reported and changes nothing; this process still compiled its share."""
    from ivdc_bench.sim import compile_ahead

    state = _state()
    done = []
    monkeypatch.setattr(compile_ahead, "_compile", done.extend)
    monkeypatch.setattr(compile_ahead, "_helper_command",
                        lambda: [sys.executable, "-c", "import sys; sys.stdin.buffer.read(); sys.exit(3)"])
    outcome = compile_ahead._two_cores(state)
    assert outcome.startswith("helper failed (3)")
    assert [name for _, name, _ in done] == ["rhs", "record_step", "integrate", "path_nearest",
                                             "path_arc_position", "preview_handwheel"]


@pytest.mark.skipif(_jit.NO_JIT, reason="compiled kernels")
def test_a_warm_cache_needs_no_helper():
    """With the loop compiled (or its cache index present), nothing is started."""
    from ivdc_bench.sim import compile_ahead, loop

    test_loop.cases()
    assert compile_ahead._why_not(loop.advance) == "not needed (compiled or cached)"


@pytest.mark.skipif(_jit.NO_JIT or (os.cpu_count() or 1) < 2, reason="compiled kernels on two cores or more")
def test_one_job_keeps_the_first_compile_on_one_core(monkeypatch, tmp_path):
    """``-j 1`` (and the serial executor) compile serially; more jobs, or none given, use two cores."""
    from types import SimpleNamespace

    from ivdc_bench.sim import compile_ahead
    from ivdc_bench.sim.executor import make_executor

    monkeypatch.setattr(compile_ahead, "_CORES", None)
    cold = SimpleNamespace(overloads={}, _cache=SimpleNamespace(
        _cache_file=SimpleNamespace(_index_path=str(tmp_path / "advance.nbi"))))
    assert compile_ahead._why_not(cold) is None
    for kind, jobs, why in (("local", 1, "one core"), ("local", 2, None), ("serial", None, "one core"),
                            ("local", None, None)):
        make_executor(kind, jobs).close()
        assert compile_ahead._why_not(cold) == why, (kind, jobs)
    (tmp_path / "advance.nbi").write_bytes(b"index")       # the cache holds the loop: nothing to do
    assert compile_ahead._why_not(cold) == "not needed (compiled or cached)"
