"""Speed and scale of the bench, printed: ``python -m benchmarks.bench [--quick]``.

What it measures (every timing is the median of
repeats, wall clock, one core unless said otherwise):

1. the machine: cores, CPU, numpy and its BLAS (threadpoolctl), numba;
2. compilation: the first call in this process (a load from numba's cache, or a compile), and
   in full mode a cold compile and a cache load in fresh processes;
3. the real-time factor of one sine-with-dwell run (270 deg, 80 km/h, coasting, dt 1 ms), with
   and without the controller acting, compiled; and the same kernels as plain Python
   (``IVDC_NO_JIT=1``, a fresh process, a short run), the debugging path;
4. throughput (runs/s) of batches of 1, 10, 100, 1000 SwD runs, and the 1000 runs on one core
   against the CLI's local executor (threads over every core);
5. how the cost grows with the simulated time and the batch size, the cost of the progress
   callback's chunked kernel calls, and the peak memory of the largest batch;
6. the default config end to end (``run_bench`` of ``configs/fmvss126.yaml``, without and with
   the HTML report) with where its time goes, and the same run as the CLI does it in a fresh
   process, by phase (imports, config, simulation, evaluation, writing, figures, template);
   ``--phases`` prints only that, ``--tree DIR`` measures another checkout's code (an A/B pair),
   ``--pairs N`` alternates the trees N times and prints medians and the pairs' median ratio;
7. the halving-dt check of a controlled 270 deg run (peak yaw rate, ratios at 1 ms vs 0.5 ms);
8. the same SwD maneuver on the multi-body model of ``commonroad-vehicle-models`` (optional:
   ``pip install ".[benchmark]"``), integrated with scipy's ``solve_ivp``, as a wall-time ratio;
9. the wall time of one controlled SwD run with each kind of controller and plant under test:
   the compiled IVDC, the example Python PI controller, the PI as a controller FMU, the IVDC on
   a plant FMU of the 8-DOF model (FMUs built with pythonfmu, ``pip install ".[test]"``);
10. the per-step cost of a controlled 270 deg SwD run with the ideal hardware chain and the
   production one (configs/hardware/), at its 10 ms ECU and at 1 ms (``--chains``: only this).

``--robustness N`` runs only the robustness study of N samples (CPU per sample, peak memory), and
``--dask N`` only that study on local worker processes beside an already-started Dask cluster.

``--quick`` makes every size small (CI runs it in well under a minute to keep it from rotting).
Nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DEFAULT_CONFIG = Path(os.environ.get("IVDC_BENCH_CONFIG", REPO / "configs" / "fmvss126.yaml"))   # another: an A/B
QUICK_CONFIG = REPO / "configs" / "quick.yaml"

SWD_AMPLITUDE_DEG = 270.0
SWD_SPEED_KPH = 80.0
SWD_T_START_S = 1.0          # as configs/fmvss126.yaml (settle_s)
SWD_POST_STEER_S = 2.5       # as configs/fmvss126.yaml (post_steer_s): 5.43 s per run


# ---------------------------------------------------------------------------------------------
# Helpers.

def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), float(np.min(times))


def _header(title):
    print()
    print(title)
    print("-" * len(title))


class Swd:
    """Sine-with-dwell batches on the shipped default plant and controller."""

    def __init__(self):
        from ivdc_bench.config import load_config
        from ivdc_bench.procedures import maneuvers
        from ivdc_bench.procedures.context import context_from_config

        self.maneuvers = maneuvers
        self.cfg = load_config(DEFAULT_CONFIG).config
        self.ctx = context_from_config(self.cfg)
        self.t_cos = float(maneuvers.swd_cos_time(SWD_T_START_S))

    def batch(self, n, controlled=True, t_end=None, amplitudes_deg=None):
        from ivdc_bench.procedures.context import make_batch
        from ivdc_bench.units import DEG, KPH

        amp = (np.full(n, SWD_AMPLITUDE_DEG) if amplitudes_deg is None else np.asarray(amplitudes_deg, float)) * DEG
        direction = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
        hw = self.maneuvers.Profile(self.maneuvers.swd_handwheel, {"amplitude_rad": amp, "direction": direction},
                                    t_start_s=SWD_T_START_S)
        t_end = self.t_cos + SWD_POST_STEER_S if t_end is None else t_end
        return make_batch(self.ctx, hw, [f"swd{i}" for i in range(n)], speed_mps=SWD_SPEED_KPH * KPH,
                          hold_speed=False, mu=self.ctx.road_mu, afs=controlled, dyc=controlled, t_end_s=t_end)

    def settings(self, **kw):
        return self.ctx.settings._replace(spin_heading_rad=np.pi / 2, **kw)

    def run(self, batch, params, progress=None, **kw):
        from ivdc_bench.sim.simulate import simulate

        return simulate(self.ctx.vehicle, params, batch, self.settings(**kw), progress)


# ---------------------------------------------------------------------------------------------
# Sections.

#: The hardware chains compared by :func:`hardware_chains`: (label, overrides of the default config).
CHAINS = (
    ("ideal (1 ms ECU, the truth)", ["controller.hardware=configs/hardware/ideal.yaml",
                                     "vehicle.tire.relaxation_length_lateral_m=null",
                                     "vehicle.tire.relaxation_length_longitudinal_m=null",
                                     "simulation.controller_period_s=0.001"]),
    ("production, its 10 ms ECU", ["controller.hardware=configs/hardware/production.yaml",
                                   "vehicle.tire.relaxation_length_lateral_m=0.3",
                                   "vehicle.tire.relaxation_length_longitudinal_m=0.15"]),
    ("production at a 1 ms ECU", ["controller.hardware=configs/hardware/production.yaml",
                                  "controller.hardware.ecu.period_s=0.001",
                                  "vehicle.tire.relaxation_length_lateral_m=0.3",
                                  "vehicle.tire.relaxation_length_longitudinal_m=0.15"]),
)


def hardware_chains(quick):
    """The per-step cost of one controlled 270 deg SwD run with each hardware chain of :data:`CHAINS`
    (a run of 5 s minus one of 0.05 s: the steps between, without a call's fixed costs), the chains
    taking turns (a busy machine slows them alike); the median over the turns of each, and of its
    turn's ratio to the ideal's."""
    from ivdc_bench.config import load_config
    from ivdc_bench.procedures import maneuvers
    from ivdc_bench.procedures.context import context_from_config, make_batch
    from ivdc_bench.sim.simulate import simulate
    from ivdc_bench.units import DEG, KPH

    _header("Hardware chains: per-step cost of a controlled 270 deg SwD run, ideal vs production")
    turns = 7 if quick else 31
    jobs = []
    for label, overrides in CHAINS:
        ctx = context_from_config(load_config(DEFAULT_CONFIG, overrides=overrides).config)
        hw = maneuvers.Profile(maneuvers.swd_handwheel, {"amplitude_rad": np.full(1, SWD_AMPLITUDE_DEG * DEG),
                                                         "direction": np.ones(1)}, t_start_s=SWD_T_START_S)
        settings = ctx.settings._replace(spin_heading_rad=np.pi / 2)
        calls = []
        for t_end in (5.0, 0.05):
            batch, params = make_batch(ctx, hw, ["swd"], speed_mps=SWD_SPEED_KPH * KPH, hold_speed=False,
                                       mu=ctx.road_mu, afs=True, dyc=True, t_end_s=t_end)
            calls.append(lambda c=ctx, b=batch, p=params, s=settings: simulate(c.vehicle, p, b, s))
            calls[-1]()
        jobs.append((label, calls, round((5.0 - 0.05) / settings.dt_s)))
    per_step = np.empty((turns, len(jobs)))
    for turn in range(turns):
        for j, (_, (long_run, short_run), steps) in enumerate(jobs):
            t0 = time.perf_counter()
            long_run()
            t1 = time.perf_counter()
            short_run()
            per_step[turn, j] = ((t1 - t0) - (time.perf_counter() - t1)) / steps
    ratio = np.median(per_step / per_step[:, :1], axis=0)
    for j, (label, _, _) in enumerate(jobs):
        print(f"{label:32s} {np.median(per_step[:, j]) * 1e9:7.0f} ns/step   {ratio[j]:5.2f}x the ideal "
              f"(median of {turns} turns' ratios)")


def machine():
    _header("Machine")
    import numpy

    cpu = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo") as f:
            names = [ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")]
        cpu = names[0] if names else cpu
    except OSError:
        pass
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "?"
    print(f"cores (os.cpu_count)   {os.cpu_count()}   usable: {usable}")
    print(f"CPU                    {cpu}")
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    print(f"load average           {load} (other work on the machine inflates timings)")
    print(f"python                 {platform.python_version()} ({platform.platform()})")
    if sys.dont_write_bytecode:
        print("  bytecode cache off   (PYTHONDONTWRITEBYTECODE or -B): every fresh process compiles each source "
              "it imports that has no .pyc\n                       (0.2-0.5 s of the default run from a fresh "
              "checkout here; pip installs write them)")
    print(f"numpy                  {numpy.__version__}")
    try:
        from threadpoolctl import threadpool_info

        for pool in threadpool_info():
            print(f"  BLAS/threads         {pool.get('internal_api')} {pool.get('version')} "
                  f"({pool.get('num_threads')} threads, {pool.get('threading_layer', '?')}, "
                  f"{pool.get('architecture', '?')})")
    except ImportError:
        print("  BLAS                 (threadpoolctl not installed: pip install threadpoolctl)")
    import llvmlite
    import numba

    from ivdc_bench._kernels import cache as _cache
    from ivdc_bench._kernels import jit as _jit

    print(f"numba                  {numba.__version__} (llvmlite {llvmlite.__version__})")
    print(f"kernels                {'plain Python (IVDC_NO_JIT set)' if _jit.NO_JIT else 'compiled'}; "
          f"cache {_cache.cache_dir()}")


def compilation(swd, quick):
    _header("Compilation (numba, cache=True)")
    batch, params = swd.batch(1, t_end=0.01)
    t0 = time.perf_counter()
    swd.run(batch, params)
    first = time.perf_counter() - t0
    steady, _ = _median_time(lambda: swd.run(batch, params), 20)
    print(f"first call in this process   {first:8.3f} s   (a load from numba's cache if one exists, else a compile)")
    print(f"steady state, same call      {steady * 1e3:8.3f} ms  (a 10-step run: the fixed cost of a call)")
    if quick:
        print("cold compile in a fresh process: skipped in --quick")
        return
    # The loop's first compile uses two cores where there are two (ivdc_bench.sim.compile_ahead),
    # one with -j 1; both are measured, each into an empty cache, then a load from a filled one.
    code = ("import sys, time, numpy as np; t0 = time.perf_counter();"
            "from ivdc_bench.sim import compile_ahead; compile_ahead.limit_cores(int(sys.argv[1]) or None);"
            "from benchmarks.bench import Swd; s = Swd(); b, p = s.batch(1, t_end=0.01); t1 = time.perf_counter();"
            "s.run(b, p); t2 = time.perf_counter(); print(t1 - t0, t2 - t1, compile_ahead.last_outcome.split(':')[0])")
    with tempfile.TemporaryDirectory() as one, tempfile.TemporaryDirectory() as cache:
        for label, folder, cores in (("cold (empty cache), one core", one, "1"),
                                     ("cold (empty cache), all cores", cache, "0"),
                                     ("warm (cache filled): load", cache, "0")):
            env = dict(os.environ, IVDC_CACHE_DIR=folder,
                       PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
            env.pop("NUMBA_CACHE_DIR", None)
            out = subprocess.run([sys.executable, "-c", code, cores], env=env, cwd=REPO, capture_output=True,
                                 text=True)
            if out.returncode != 0:
                print(f"{label}: failed: {out.stderr.strip().splitlines()[-1] if out.stderr else out.returncode}")
                continue
            imp, call, how = out.stdout.split(maxsplit=2)
            print(f"fresh process, {label:30s} first call {float(call):7.2f} s   (imports and config "
                  f"{float(imp):.2f} s; compile: {how.strip()})")


def single_run(swd, quick):
    _header("One sine-with-dwell run (270 deg, 80 km/h, coast, dt 1 ms): real-time factor")
    t_full = swd.t_cos + SWD_POST_STEER_S
    rows = []
    repeats = 9 if quick else 21
    for t_end in [t_full] if quick else [t_full, 7.0]:
        for controlled in (True, False):
            batch, params = swd.batch(1, controlled, t_end=t_end)
            swd.run(batch, params)
            med, best = _median_time(lambda: swd.run(batch, params), repeats)
            rows.append(("compiled", controlled, t_end, med, best))
            print(f"compiled {'controlled  ' if controlled else 'uncontrolled'} {t_end:5.2f} s simulated: "
                  f"{med * 1e3:9.2f} ms median ({best * 1e3:8.2f} best of {repeats})   "
                  f"RTF {t_end / med:7.0f}x   {med / round(t_end / 1e-3) * 1e9:6.0f} ns/step")
    # The same kernels as plain Python (the debugging path), in a fresh process.
    t_py = 0.2 if quick else 0.5
    code = ("import time; from benchmarks.bench import Swd; s = Swd(); b, p = s.batch(1, t_end=%r); s.run(b, p); "
            "t0 = time.perf_counter(); s.run(b, p); print(time.perf_counter() - t0)" % t_py)
    env = dict(os.environ, IVDC_NO_JIT="1", PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=REPO, capture_output=True, text=True)
    if out.returncode == 0:
        wall = float(out.stdout.split()[-1])
        print(f"python   controlled   {t_py:5.2f} s simulated: {wall * 1e3:9.2f} ms (IVDC_NO_JIT=1)   "
              f"RTF {t_py / wall:7.2f}x   {wall / round(t_py / 1e-3) * 1e9:6.0f} ns/step")
    else:
        why = out.stderr.strip().splitlines()[-1] if out.stderr else out.returncode
        print(f"python (IVDC_NO_JIT=1): failed: {why}")
    return rows


def throughput(swd, quick):
    _header("Batches of SwD runs (half of them controlled, amplitudes 1.5A..300 deg): throughput")
    peak = None
    for n in [1, 10, 50] if quick else [1, 10, 100, 1000]:
        amps = np.linspace(45.0, 300.0, n)
        batch, params = swd.batch(n, controlled=np.arange(n) % 4 < 2, amplitudes_deg=amps)
        repeats = 1 if (n >= 1000 or quick) else 3
        swd.run(batch, params)
        med, _ = _median_time(lambda: swd.run(batch, params), repeats)
        steps = round(batch.t_end_s / 1e-3)
        print(f"compiled {n:5d} runs x {batch.t_end_s:4.2f} s: {med:8.3f} s wall   {n / med:9.1f} runs/s   "
              f"{med / (n * steps) * 1e9:6.0f} ns per run-step")
        peak = (n, batch, params)
    threads_vs_one_core(swd, quick)
    return peak


def thread_ceiling(jobs, seconds=0.5, throughput=False):
    """The machine's ceiling for ``jobs`` threads: a trivial compute-bound ``nogil`` numba loop on
    one thread and the same loop on ``jobs`` threads at once, in this run: ``jobs x t_one / t_all``.

    The loop is one chain of dependent multiply-adds (bound by their latency: it leaves most of a
    core's execution units idle), or with ``throughput`` eight independent chains (bound by the
    units' throughput, as the simulation's code is, about 2.8 instructions a cycle): on a VM whose
    vCPUs share a physical core or its caches with other work the second scales worse."""
    import threading

    from numba import njit

    if throughput:
        @njit(nogil=True, cache=False)
        def spin(n):
            a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = 1.0
            for _ in range(n):
                a0 = a0 * 1.0000001 + 1e-9
                a1 = a1 * 1.0000002 + 1e-9
                a2 = a2 * 1.0000003 + 1e-9
                a3 = a3 * 1.0000004 + 1e-9
                a4 = a4 * 1.0000005 + 1e-9
                a5 = a5 * 1.0000006 + 1e-9
                a6 = a6 * 1.0000007 + 1e-9
                a7 = a7 * 1.0000008 + 1e-9
            return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7
    else:
        @njit(nogil=True, cache=False)
        def spin(n):
            x, s = 1.0, 0.0
            for _ in range(n):
                x = x * 1.0000001 + 1e-9
                s += x
            return s

    spin(10)
    t0 = time.perf_counter()
    spin(10_000_000)
    n = max(1_000_000, int(10_000_000 * seconds / max(time.perf_counter() - t0, 1e-6)))
    t0 = time.perf_counter()
    spin(n)
    one = time.perf_counter() - t0
    threads = [threading.Thread(target=spin, args=(n,)) for _ in range(jobs)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return jobs * one / (time.perf_counter() - t0)


def _wall_cpu(fn):
    """``(wall, cpu)`` seconds of ``fn()`` (the CPU of every thread of this process)."""
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def threads_vs_one_core(swd, quick, n=None):
    """The same batch of ``n`` SwD runs on one core (this thread) and on the CLI's local executor
    (threads of this process over every core, the loop releasing the GIL): wall and CPU time and
    ratio, beside the machine's two-thread ceiling measured in the same turns (:func:`thread_ceiling`)."""
    from ivdc_bench.sim.executor import LocalExecutor, SerialExecutor, Task

    jobs = os.cpu_count() or 1
    n = n or (50 if quick else 1000)     # 1000: the speed issue's "1000 SwD runs" on this machine
    amps = np.linspace(45.0, 300.0, n)
    batch, params = swd.batch(n, controlled=np.arange(n) % 4 < 2, amplitudes_deg=amps)
    task = Task(swd.ctx.vehicle, params, batch, swd.settings())
    local = LocalExecutor(jobs)
    turns = 1 if quick else 3
    rows = []
    try:
        local.simulate_many([task])
        for _ in range(turns):      # ceilings, one core, the threads: in turns, so the load hits all alike
            ceiling = thread_ceiling(jobs, 0.1 if quick else 0.5)
            wide = thread_ceiling(jobs, 0.1 if quick else 0.5, throughput=True)
            one = _wall_cpu(lambda: SerialExecutor().simulate_many([task]))
            many = _wall_cpu(lambda: local.simulate_many([task]))
            rows.append((ceiling, one, many, wide))
    finally:
        local.close()
    ceiling = float(np.median([r[0] for r in rows]))
    wide = float(np.median([r[3] for r in rows]))
    (one, one_cpu), (many, many_cpu) = (tuple(np.median([r[k] for r in rows], axis=0)) for k in (1, 2))
    print(f"the same {n} runs on one core {one:7.3f} s (CPU {one_cpu:.3f} s), on {jobs} threads (the CLI's local "
          f"executor) {many:7.3f} s (CPU {many_cpu:.3f} s): {one / many:4.2f}x")
    share = float(np.median([r[1][0] / r[2][0] / r[0] for r in rows]))
    share_wide = float(np.median([r[1][0] / r[2][0] / r[3] for r in rows]))
    print(f"the machine's {jobs}-thread ceiling (a nogil numba loop, same turns) {ceiling:4.2f}x: the executor gives "
          f"{100 * share:3.0f} % of it (median of {turns} turns' shares; load "
          f"{' '.join(open('/proc/loadavg').read().split()[:3]) if os.path.exists('/proc/loadavg') else '?'})")
    print(f"the same ceiling for a throughput-bound loop (eight independent chains, same turns) {wide:4.2f}x: the "
          f"executor gives {100 * share_wide:3.0f} % of it")


def scaling(swd, quick, peak):
    from ivdc_bench.sim import simulate as simulate_module
    from ivdc_bench.sim.signals import N_RECORDED

    _header("Cost against simulated time, chunked progress calls, memory")
    for t_end in ([1.0, 2.0] if quick else [2.0, 4.0, 8.0]):
        batch, params = swd.batch(1, t_end=t_end)
        swd.run(batch, params)
        med, _ = _median_time(lambda: swd.run(batch, params), 5 if quick else 11)
        per_step = med / round(t_end / 1e-3) * 1e9
        print(f"1 controlled run, {t_end:4.1f} s simulated: {med * 1e3:8.2f} ms   {per_step:6.0f} ns/step")
    for n in ([1, 10] if quick else [1, 100]):
        batch, params = swd.batch(n)
        plain, _ = _median_time(lambda: swd.run(batch, params), 3 if quick else 7)
        calls = []
        chunked, _ = _median_time(lambda: swd.run(batch, params, progress=calls.append), 3 if quick else 7)
        old = simulate_module.CHUNK_WORK
        simulate_module.CHUNK_WORK = 0   # every call MIN_CHUNK_STEPS steps
        try:
            small, _ = _median_time(lambda: swd.run(batch, params, progress=calls.append), 3 if quick else 7)
        finally:
            simulate_module.CHUNK_WORK = old
        print(f"{n:4d} runs: no progress {plain * 1e3:8.2f} ms; with progress {chunked * 1e3:8.2f} ms "
              f"({100 * (chunked / plain - 1):+5.1f} %); {simulate_module.MIN_CHUNK_STEPS}-step chunks "
              f"{small * 1e3:8.2f} ms ({100 * (small / plain - 1):+5.1f} %)")
    if peak is not None:
        n, batch, params = peak
        tracemalloc.start()
        swd.run(batch, params)
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        n_out = round(batch.t_end_s * 200) + 1
        print(f"peak traced memory of {n} runs x {batch.t_end_s:.2f} s: {top / 2**20:8.1f} MiB "
              f"(the record alone: {N_RECORDED} signals x {n} x {n_out} x 8 B = "
              f"{N_RECORDED * n * n_out * 8 / 2**20:.1f} MiB)")
    print(f"peak RSS of this process so far: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:8.1f} MiB")


def end_to_end(quick):
    from ivdc_bench.bench import run_bench
    from ivdc_bench.config import load_config
    config = QUICK_CONFIG if quick else DEFAULT_CONFIG
    _header(f"End to end: run_bench({config.relative_to(REPO)}) (compiled, this process, one core)")
    loaded = load_config(config)

    def once(render, profiler=None):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            if profiler is not None:
                profiler.enable()
            try:
                summary = run_bench(loaded, Path(d), render_report=render)
            finally:
                if profiler is not None:
                    profiler.disable()
            wall = time.perf_counter() - t0
            manifest = json.loads((Path(d) / "manifest.json").read_text())
            return wall, summary, manifest

    for render in (False, True):
        try:
            wall, summary, manifest = once(render)
        except Exception as exc:  # noqa: BLE001 - a benchmark reports, it does not stop
            print(f"render_report={render}: failed: {type(exc).__name__}: {exc}")
            continue
        procs = ", ".join(f"{k} {v['wall_time_s']:.2f} s" for k, v in manifest["procedures"].items())
        print(f"render_report={str(render):5s}: {wall:7.2f} s wall; procedures (simulate + judge): {procs}")
        print(f"   verdict: {summary.verdict['text']}")
    profiler = cProfile.Profile()
    try:
        wall, _, _ = once(False, profiler)
    except Exception as exc:  # noqa: BLE001
        print(f"profiled run failed: {type(exc).__name__}: {exc}")
        return
    groups = _time_groups(pstats.Stats(profiler, stream=io.StringIO()))
    total = sum(groups.values()) or 1.0
    print(f"where the time of render_report=False goes (cProfile, own time by area; {wall:.2f} s under the profiler):")
    for k, v in sorted(groups.items(), key=lambda kv: -kv[1]):
        print(f"   {k:48s} {v:7.2f} s  {100 * v / total:5.1f} %")


# A default run as the CLI runs it, in a fresh process, with each phase's wall time: the phase
# functions are wrapped where the code calls them (module attributes), so the same snippet
# measures an older checkout too (it wraps what exists there).
PHASES_CODE = r"""
import json, sys, tempfile, time
T0 = time.perf_counter()
acc = {}
def wrap(mod, name, phase):
    fn = getattr(mod, name, None)
    if fn is None:
        return
    def timed(*a, **k):
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            acc[phase] = acc.get(phase, 0.0) + time.perf_counter() - t
    setattr(mod, name, timed)
def first_call(mod, name, phase):
    fn = getattr(mod, name)
    def timed(*a, **k):
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            acc.setdefault(phase, time.perf_counter() - t)
    setattr(mod, name, timed)
import ivdc_bench.cli
render = sys.argv[2] == "1"
import inspect, os, re
_src = inspect.getsource(ivdc_bench.cli)
_call = re.search(r"^\s+_start_figure_server\(\)", _src, re.M)
_imports = _src.find('_import_for_command("ivdc_bench.bench"')
# where the tree's CLI starts the report's figure server: before importing the bench (as now),
# or after the config (older trees)
early = _call is not None and 0 <= _imports and _call.start() < _imports
start_server = getattr(ivdc_bench.cli, "_start_figure_server", None)
if render and early and start_server is not None and (os.cpu_count() or 1) > 1:
    start_server()
from ivdc_bench import bench, results
from ivdc_bench.config import load_config
from ivdc_bench.sim import executor as executor_module, simulate as sim_module
T1 = time.perf_counter()
loaded = load_config(sys.argv[1])
T2 = time.perf_counter()
# the simulation's wall time where the bench waits for it (threads or worker processes run it)
for cls in ("SerialExecutor", "LocalExecutor", "DaskExecutor"):
    if hasattr(executor_module, cls):
        wrap(getattr(executor_module, cls), "simulate_many", "simulation")
first_call(sim_module, "simulate", "first simulate call")
for name in ("write_procedure_timeseries", "write_timeseries", "write_table", "write_json", "export_csv"):
    wrap(results, name, "writing")
if render:
    import pkgutil, importlib, jinja2
    if not early and start_server is not None and (os.cpu_count() or 1) > 1:
        # as the tree's CLI: right after the config, before the simulation (newer trees: only
        # for a config whose report draws matplotlib figures, which the function decides)
        start_server(*([loaded.config] if inspect.signature(start_server).parameters else []))
    import ivdc_bench.report as rep
    for m in pkgutil.iter_modules(rep.__path__):
        if m.name == "figure_server":     # the figure server's preload, not the report's process
            continue
        mod = importlib.import_module(f"ivdc_bench.report.{m.name}")
        if hasattr(mod, "render_svg") and m.name != "plotting":
            wrap(mod, "render_svg", "figures")
    from ivdc_bench.report import render as render_mod
    wrap(jinja2.environment.Template, "render", "template")
    wrap(render_mod, "write_report", "report (all)")
try:            # where the CLI runs it by default (older trees: a process pool)
    from ivdc_bench.sim.executor import make_executor
    executor = make_executor("local")
except ImportError:
    executor = None
T3 = time.perf_counter()
with tempfile.TemporaryDirectory() as d:
    try:
        bench.run_bench(loaded, d + "/out", render_report=render, executor=executor)
    finally:
        if executor is not None:
            executor.close()
T4 = time.perf_counter()
out = {"imports": T1 - T0, "config": T2 - T1, "report imports": T3 - T2, "run_bench": T4 - T3, **acc}
# the other projects' modules the run loaded (for the import floor, :func:`import_floor`)
out["third-party modules"] = sorted(m for m in list(sys.modules) if m.split(".")[0] not in sys.stdlib_module_names
                                    and m.split(".")[0] not in ("ivdc_bench", "__main__") and not m.startswith("_"))
print(json.dumps(out))
"""

# The floor under a run's imports: a fresh process importing the other projects' modules a run loaded
# (numpy, numba, pydantic, pyarrow, ...), nothing of the bench's; names on stdin.
FLOOR_CODE = r"""
import importlib, json, sys, time
names = json.loads(sys.stdin.read())
t = time.perf_counter()
for name in names:
    try:
        importlib.import_module(name)
    except Exception:
        pass
print(json.dumps({"imports": time.perf_counter() - t}))
"""


def import_floor(modules: list) -> dict | None:
    """Wall time of a fresh Python process that starts and imports ``modules`` (the other projects'
    modules a default run loaded) and nothing of the bench's: ``{"start-up": s, "imports": s}``, the
    start-up from ``python -c pass`` in the same call. What no change of the bench's own imports can go
    under, short of loading less of those projects."""
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    start = time.perf_counter() - t
    out = subprocess.run([sys.executable, "-c", FLOOR_CODE], input=json.dumps(modules), capture_output=True,
                         text=True)
    if out.returncode != 0:
        return None
    return {"start-up": start, "imports": json.loads(out.stdout.strip().splitlines()[-1])["imports"]}


def phase_breakdown(config: Path, tree: Path, render: bool) -> dict | None:
    """Wall time of each phase of a default run in a fresh process, on the code of ``tree``."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    env.setdefault("OPENBLAS_NUM_THREADS", "1")     # as the console entry sets for its process (cli/entry.py)
    out = subprocess.run([sys.executable, "-c", PHASES_CODE, str(config), "1" if render else "0"], env=env,
                         cwd=tree, capture_output=True, text=True)
    if out.returncode != 0:
        print(f"phase breakdown of {tree} failed: {out.stderr.strip().splitlines()[-1] if out.stderr else ''}")
        return None
    p = json.loads(out.stdout.strip().splitlines()[-1])
    bench_other = p["run_bench"] - p.get("simulation", 0.0) - p.get("writing", 0.0) - p.get("report (all)", 0.0)
    report = p.get("report (all)", 0.0)
    return {"imports": p["imports"] + p["report imports"], "config": p["config"],
            "simulation": p.get("simulation", 0.0), "  of it the first call (numba cache load)":
            p.get("first simulate call", 0.0), "evaluation and the rest of run_bench": bench_other,
            "writing results": p.get("writing", 0.0), "report figures": p.get("figures", 0.0),
            "report template (and figures from workers)": p.get("template", 0.0),
            "report: reading results, tables": max(report - p.get("figures", 0.0) - p.get("template", 0.0), 0.0),
            "total (fresh process)": p["imports"] + p["report imports"] + p["config"] + p["run_bench"],
            "third-party modules": p.get("third-party modules", [])}


def _tree_rss_kib(pid: int) -> int:
    """Resident memory of process ``pid`` and all its descendants [KiB] (Linux /proc)."""
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            with open(f"/proc/{p}/status") as f:
                total += next((int(line.split()[1]) for line in f if line.startswith("VmRSS:")), 0)
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children") as f:
                    todo.extend(int(c) for c in f.read().split())
        except (OSError, ValueError):
            continue
    return total


def robustness_scale(samples: int, trees, jobs: int = 2):
    """A robustness study of ``samples`` samples as the CLI runs it (``-j jobs``, no report): wall
    and CPU time (this process's children: the CLI and its workers), CPU per sample, and the peak
    resident memory of the CLI and its workers together (sampled every 0.1 s)."""
    import threading

    _header(f"Robustness study, {samples} samples, -j {jobs}, no report (CPU of the CLI and its workers)")
    for tree in trees:
        config = Path(tree) / "configs" / "studies" / "robustness.yaml"   # each checkout's own config
        with tempfile.TemporaryDirectory() as d:
            cmd = [sys.executable, "-m", "ivdc_bench.cli", "run", str(config), "-o", f"{d}/out", "-q", "--no-report",
                   "-j", str(jobs), "--set", f"procedures.robustness.samples={samples}"]
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            proc = subprocess.Popen(cmd, cwd=tree, env=dict(os.environ, PYTHONPATH=str(tree)),
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            peak = [0]

            def watch():
                while proc.poll() is None:
                    peak[0] = max(peak[0], _tree_rss_kib(proc.pid))
                    time.sleep(0.1)

            watcher = threading.Thread(target=watch, daemon=True)
            watcher.start()
            out, err = proc.communicate()
            wall = time.perf_counter() - t0
            watcher.join()
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            line = out.strip().splitlines()[-1] if out.strip() else err.strip()[-200:]
            print(f"{Path(tree).name:10s} wall {wall:8.1f} s   CPU {cpu:8.1f} s   "
                  f"CPU per sample {cpu / samples:6.3f} s   peak memory (CLI + workers) {peak[0] / 1024:8.1f} MiB   "
                  f"exit {proc.returncode}")
            print(f"           {line}")


def dask_vs_local(samples: int, repeats: int = 3, jobs: int = 2):
    """The robustness study of ``samples`` samples as the CLI runs it (no report), on local worker
    processes (``-j jobs``) and on an already-started Dask cluster of ``jobs`` single-threaded
    worker processes (``--executor dask --scheduler ADDRESS``): the same work, each simulating
    and judging its chunk and returning rows. The cluster is started, and both are run once,
    before the timed runs, which alternate (local, dask, local, ...); medians of wall time."""
    from dask.distributed import LocalCluster

    _header(f"Dask on a started cluster vs local processes: robustness study, {samples} samples, "
            f"{jobs} workers, no report (wall s)")
    config = REPO / "configs" / "studies" / "robustness.yaml"
    cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None)
    try:
        address = cluster.scheduler_address
        kinds = {"local processes": ["-j", str(jobs)],
                 "Dask, started cluster": ["--executor", "dask", "--scheduler", address]}
        times = {k: [] for k in kinds}
        for rep in range(repeats + 1):
            for kind, extra in kinds.items():
                with tempfile.TemporaryDirectory() as d:
                    cmd = [sys.executable, "-m", "ivdc_bench.cli", "run", str(config), "-o", f"{d}/out", "-q",
                           "--no-report", "--set", f"procedures.robustness.samples={samples}", *extra]
                    t0 = time.perf_counter()
                    out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
                    wall = time.perf_counter() - t0
                if out.returncode not in (0, 1, 4):
                    print(f"{kind}: exit {out.returncode}: {out.stderr.strip()[-300:]}")
                    return
                if rep:                      # the first round warms both (caches, the cluster's workers)
                    times[kind].append(wall)
        base = float(np.median(times["local processes"]))
        for kind, ts in times.items():
            med = float(np.median(ts))
            print(f"{kind:24s} median {med:7.2f} s  (min {min(ts):.2f}, max {max(ts):.2f})   {med / base:5.3f}x local")
    finally:
        cluster.close()


def phases(quick, trees, pairs=1):
    """The phase breakdown of the default run in fresh processes, for each tree; with ``pairs`` > 1
    the trees take turns ``pairs`` times (A B A B ...: a busy machine's drift hits both alike) and
    each phase is the median over the repeats, with the total's median ratio to the first tree's in
    the same turn."""
    config = QUICK_CONFIG if quick else DEFAULT_CONFIG
    for render in (False, True):
        _header(f"Phases of `run {config.relative_to(REPO)}`{'' if render else ' --no-report'} in a fresh process "
                f"(wall s; warm numba cache{f'; median of {pairs} alternating repeats' if pairs > 1 else ''})")
        runs = [[] for _ in trees]                # per tree (a tree may be given twice: an A/A check)
        floors, modules = [], []                  # the first tree's import floor, in the same turns
        for _ in range(max(1, pairs)):
            for i, t in enumerate(trees):
                run = phase_breakdown(Path(t) / config.relative_to(REPO), t, render)     # None: failed
                names = run.pop("third-party modules") if run is not None else []
                if i == 0 and names:
                    modules = names
                    floors.append(import_floor(names))
                runs[i].append(run)
        cols = [(str(t), [r for r in rs if r is not None], rs) for t, rs in zip(trees, runs)]
        cols = [(t, {k: float(np.median([r[k] for r in ok])) for k in ok[0]}, rs) for t, ok, rs in cols if ok]
        if not cols:
            continue
        print(f"{'phase':44s}" + "".join(f"{Path(t).name:>14s}" for t, _, _ in cols))
        for key in cols[0][1]:
            print(f"{key:44s}" + "".join(f"{c.get(key, float('nan')):14.3f}" for _, c, _ in cols))
        floors = [f for f in floors if f is not None]
        if floors:
            start = float(np.median([f["start-up"] for f in floors]))
            floor = float(np.median([f["imports"] for f in floors]))
            print(f"the floor under the first tree's imports, in the same turns: Python's start-up {start:.3f} s, and "
                  f"importing the {len(modules)} modules of other projects the run loaded (numpy, numba, pydantic, "
                  f"pyarrow, ...), nothing of the bench's, {floor:.3f} s")
        if pairs > 1 and len(cols) > 1:
            total, first = "total (fresh process)", cols[0][2]
            print(f"{'total / first tree, median of the pairs':44s}" + f"{1.0:14.3f}" + "".join(
                f"{float(np.median([b[total] / a[total] for a, b in zip(first, rs) if a and b] or [np.nan])):14.3f}"
                for _, _, rs in cols[1:]))


def _time_groups(stats):
    """Own time of a cProfile run grouped into the bench's areas."""
    groups = {}
    sim_area = "simulation (compiled kernel + its python side)"
    areas = (("sim/", sim_area), ("maneuvers.py", "handwheel profiles"),
             ("_npyio_impl", "time-series CSV writing (numpy savetxt)"),
             ("pandas/io/formats", "CSV writing (pandas to_csv)"), ("pandas", "pandas (frames, other)"),
             ("results.py", "results on disk (json, atomic writes)"), ("regulation/", "S7.11 evaluation"),
             ("signal_processing.py", "S7.11 evaluation"), ("scipy", "S7.11 evaluation"),
             ("matplotlib", "report figures"), ("report", "report figures"), ("numba", "numba (cache load)"),
             ("llvmlite", "numba (cache load)"), ("numpy", "numpy (other)"))
    for (filename, _, name), (_, _, tottime, _, _) in stats.stats.items():
        area = next((label for key, label in areas if key in filename), None)
        if area is None:
            area = "results on disk (json, atomic writes)" if "fsync" in name else "other"
        groups[area] = groups.get(area, 0.0) + tottime
    return groups


def halving_dt(swd):
    _header("Halving the time step: controlled 270 deg SwD, 1 ms vs 0.5 ms (target: < 1 %)")
    from ivdc_bench.regulation.swd_criteria import evaluate_swd
    from ivdc_bench.units import DEG

    out = {}
    for dt in (1e-3, 5e-4):
        batch, params = swd.batch(1)
        run = swd.run(batch, params, dt_s=dt).run(0)
        out[dt] = evaluate_swd(run["time_s"], run["handwheel_rad"], run["yaw_rate_rad_s"], run["ay_mps2"],
                               a_rad=22.5 * DEG, amplitude_rad=SWD_AMPLITUDE_DEG * DEG,
                               vehicle_mass_kg=swd.cfg.vehicle.gvwr_kg, direction=1)
    a, b = out[1e-3], out[5e-4]
    for label, x, y, pct in (("peak yaw rate [deg/s]", a.peak_yaw_rate_rad_s / DEG, b.peak_yaw_rate_rad_s / DEG, True),
                             ("ratio at COS + 1 s [%]", 100 * a.ratio_1, 100 * b.ratio_1, False),
                             ("ratio at COS + 1.75 s [%]", 100 * a.ratio_175, 100 * b.ratio_175, False),
                             ("lateral displacement [m]", a.lateral_displacement_m, b.lateral_displacement_m, True)):
        change = f"{100 * (x / y - 1):+.3f} %" if pct else f"{x - y:+.3f} points"
        print(f"{label:28s} dt 1 ms {x:9.4f}   dt 0.5 ms {y:9.4f}   change {change}")
    print(f"verdict: {'pass' if a.passed else 'fail'} at 1 ms, {'pass' if b.passed else 'fail'} at 0.5 ms")


def commonroad(swd, quick, single_rows):
    _header("The same SwD on commonroad-vehicle-models' multi-body model (scipy solve_ivp)")
    try:
        from scipy.integrate import solve_ivp
        from vehiclemodels.init_mb import init_mb
        from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
        from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb
    except ImportError:
        print('skipped: vehiclemodels is not installed; install the optional extra: pip install ".[benchmark]"')
        return
    from ivdc_bench.procedures import maneuvers
    from ivdc_bench.units import DEG, KPH

    p = parameters_vehicle2()
    ratio = swd.ctx.vehicle.steering_ratio
    amp = SWD_AMPLITUDE_DEG * DEG

    def handwheel(t):
        return float(maneuvers.swd_handwheel(t, amp, 1.0, t_start_s=SWD_T_START_S))

    def rhs(t, x, h=1e-4):
        # Input 1: steering-angle velocity of the front wheels (handwheel / steering ratio, by a
        # central difference); input 2: longitudinal acceleration 0 (coasting).
        return vehicle_dynamics_mb(x, [(handwheel(t + h) - handwheel(t - h)) / (2 * h) / ratio, 0.0], p)

    t_end = 1.5 if quick else swd.t_cos + SWD_POST_STEER_S
    x0 = init_mb([0.0, 0.0, 0.0, SWD_SPEED_KPH * KPH, 0.0, 0.0, 0.0], p)
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, t_end), x0, t_eval=np.arange(0.0, t_end, 0.005))
    wall = time.perf_counter() - t0
    print(f"vehicle_dynamics_mb (parameters_vehicle2, 29 states), solve_ivp RK45 (defaults), {t_end:.2f} s simulated: "
          f"{wall:.2f} s wall, RTF {t_end / wall:.1f}x, {sol.nfev} right-hand-side calls, status {sol.status}; "
          f"peak yaw rate {np.degrees(np.abs(sol.y[5]).max()):.1f} deg/s (its steering-rate limit "
          f"{p.steering.v_max} rad/s clips this input)")
    ours = [r for r in single_rows if not r[1]]
    if ours:
        engine, _, t_ours, med, _ = ours[0]
        ours_rtf = t_ours / med
        print(f"ivdc-bench 8-DOF, {engine}, uncontrolled (as the multi-body model): RTF {ours_rtf:.0f}x "
              f"-> wall-time ratio {ours_rtf / (t_end / wall):.0f} : 1 for the same simulated time")


def under_test(swd, quick):
    _header("Controllers and plants under test: wall time of one controlled SwD run (270 deg, dt 1 ms)")
    from ivdc_bench.controller.fmu import fmu_spec_from_config
    from ivdc_bench.controller.interface import PythonControllerSpec
    from ivdc_bench.sim.fmu_plant import plant_spec_from_config

    t_end = 2.0 if quick else swd.t_cos + SWD_POST_STEER_S
    batch, params = swd.batch(1, True, t_end=t_end)
    pi_file = REPO / "examples" / "controllers" / "pi_yaw_rate.py"
    cases = [("compiled IVDC, ECU every step", {}, None),
             ("compiled IVDC, ECU 10 ms", {"controller_period_s": 0.01}, None),
             ("Python PI controller, ECU 10 ms", {"controller_period_s": 0.01,
                                                  "external_controller": PythonControllerSpec(
                                                      f"{pi_file}:PiYawRateController", ())}, None)]
    try:
        from pythonfmu.builder import FmuBuilder

        from ivdc_bench.config import load_config
        from tests.sim.test_fmu_plant import MAPPING, PLANT_FMU

        build = Path(tempfile.mkdtemp(prefix="ivdc-bench-fmus-"))
        pi_fmu = FmuBuilder.build_FMU(REPO / "examples" / "controllers" / "pi_yaw_rate_fmu.py", dest=build,
                                      project_files={pi_file})
        # the example's mapping, its FMU path (build/, made by the README's command) pointed at the one built here
        pi_map = load_config(REPO / "examples" / "controllers" / "pi_yaw_rate_fmu.yaml",
                             [f"controller.fmu.path={pi_fmu}"]).config.controller.fmu
        cases.append(("PI controller FMU, ECU 10 ms", {"controller_period_s": 0.01, "external_controller":
                                                       fmu_spec_from_config({**pi_map, "path": str(pi_fmu)})}, None))
        script = build / "plant_8dof.py"
        script.write_text(PLANT_FMU.format(repo=str(REPO),
                                           vehicle=str(REPO / "configs" / "vehicles" / "thesis_table31.yaml")))
        plant_fmu = FmuBuilder.build_FMU(script, dest=build)

        class _Plant:
            type, fmu = "fmu", {"path": str(plant_fmu), **MAPPING}

        cases.append(("compiled IVDC on the 8-DOF plant FMU, ECU every step",
                      {"plant": plant_spec_from_config(_Plant)}, None))
        from tests import c_fmus

        if c_fmus.compiler() is not None:     # a C-coded plant: its FMI calls from compiled code, and from Python
            class _CPlant:
                type, fmu = "fmu", {"path": str(c_fmus.build(build / "c_plant")), **c_fmus.MAPPING}

            c_spec = plant_spec_from_config(_CPlant)
            cases.append(("compiled IVDC on a C plant FMU, compiled FMI calls", {"plant": c_spec}, True))
            cases.append(("compiled IVDC on a C plant FMU, FMPy's Python calls", {"plant": c_spec}, False))
    except ImportError as exc:
        print(f"(FMU cases skipped: {exc}; pip install \".[test]\")")
    from ivdc_bench.sim import fmu_plant

    repeats = 3 if quick else 5
    base = None
    for name, kw, compiled_fmi in cases:
        fmu_plant.COMPILED_FMI = compiled_fmi is not False
        swd.run(batch, params, **kw)
        med, best = _median_time(lambda: swd.run(batch, params, **kw),
                                 repeats if compiled_fmi is not None else 1 if "FMU" in name else repeats)
        base = base or med
        print(f"{name:55s} {med * 1e3:10.1f} ms   {t_end / med:8.1f}x real time   {med / base:7.1f}x the first")
    fmu_plant.COMPILED_FMI = True


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (CI: well under a minute)")
    parser.add_argument("--under-test", action="store_true",
                        help="only the machine and section 9 (controllers and plants under test)")
    parser.add_argument("--phases", action="store_true",
                        help="only the phase breakdown of the default run (fresh processes)")
    parser.add_argument("--tree", action="append", type=Path, default=None, metavar="DIR",
                        help="measure the phases on this checkout's code too (repeatable; an A/B pair)")
    parser.add_argument("--pairs", type=int, default=1, metavar="N",
                        help="phase breakdowns: the trees take turns N times, each phase the median (noisy machines)")
    parser.add_argument("--threads", action="store_true",
                        help="only the machine and the 1,000 SwD runs on one core and on the threads, beside the "
                             "machine's thread ceiling")
    parser.add_argument("--chains", action="store_true",
                        help="only the machine and the hardware chains' per-step cost (ideal vs production)")
    parser.add_argument("--robustness", type=int, default=None, metavar="N",
                        help="only a robustness study of N samples: CPU per sample, peak memory")
    parser.add_argument("--dask", type=int, default=None, metavar="N",
                        help="only the robustness study of N samples on local processes and on a started Dask "
                             "cluster (pip install \".[dask]\")")
    args = parser.parse_args(argv)
    trees = [REPO] + [t.resolve() for t in (args.tree or [])]
    if args.dask:
        dask_vs_local(args.dask)
        return
    if args.robustness:
        robustness_scale(args.robustness, trees)
        return
    if args.phases:
        phases(args.quick, trees, args.pairs)
        return
    t_start = time.perf_counter()
    print(f"ivdc-bench benchmarks{' (--quick)' if args.quick else ''}")
    machine()
    swd = Swd()
    if args.under_test:
        under_test(swd, args.quick)
        return
    if args.threads:
        _header("1,000 SwD runs: one core, the CLI's threads, the machine's ceiling")
        threads_vs_one_core(swd, args.quick)
    if args.chains:
        hardware_chains(args.quick)
        return
    compilation(swd, args.quick)
    single = single_run(swd, args.quick)
    peak = throughput(swd, args.quick)
    scaling(swd, args.quick, peak)
    halving_dt(swd)
    commonroad(swd, args.quick, single)
    under_test(swd, args.quick)
    hardware_chains(args.quick)
    end_to_end(args.quick)
    phases(args.quick, trees, args.pairs)
    print(f"\nbenchmark wall time {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    main()
