"""Runs in SIMD lanes, the measured prototype (issue 32): the plant's kernels over a batch, run after run
(today's layout) or run-innermost (structure of arrays), calling the same scalar kernels.

    python -m benchmarks.lanes_prototype [--runs 64] [--calls 200]        # timed in turns, and the asm
    python -m benchmarks.lanes_prototype --callgrind [--runs 64]          # instruction counts (valgrind)

Each work is one compiled function over a batch of ``--runs`` cornering states (every tire in its
nonlinear range, states spread over the batch), the same numbers either way:

* ``tires_runs``: :func:`ivdc_bench.plant.tire.tire_forces` of each run's four tires, run after run
  (what :func:`ivdc_bench.plant.vehicle.rhs` does today);
* ``tires_lanes``: the same kernel over all ``4 n`` tires of the batch in one call, the tires laid
  out run-innermost (the lanes' layout; the tire record and the road's mu shared by the batch, the
  best case for the lanes: a per-run record would be a gather);
* ``rhs_runs``: :func:`ivdc_bench.plant.vehicle.rhs` of each run on its row of a ``(n, N_STATES)``
  state (today's layout);
* ``rhs_lanes``: the same kernel on each run's column of ``(N_STATES, n)`` arrays, the loop over
  runs innermost (what a lanes step would compile, if LLVM vectorised across the runs).

Prints, per run (a run-step of the batch's plant), the median time over alternating turns and its
ratio to the run-after-run layout in the same turn, and how many packed double-precision vector
instructions the compiled function holds (``vmulpd``, ``vfmadd...pd``, ...: the vectorised work)
against scalar ones (``...sd``). ``--callgrind`` runs itself under valgrind and prints the
instructions a run of each work (valgrind's virtual CPU has no AVX-512: the code it counts is the
AVX2 form numba compiles for it). Nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import gc
import re
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.callgrind_step import _dump, _total, callgrind_dumps

REPO = Path(__file__).resolve().parents[1]
WORKS = ("tires_runs", "tires_lanes", "rhs_runs", "rhs_lanes")


class Prototype:
    """The four works compiled in this process over a batch of ``n`` runs."""

    def __init__(self, n: int):
        import numba

        from ivdc_bench._kernels.jit import OPTIONS
        from ivdc_bench.config import load_config
        from ivdc_bench.plant import tire
        from ivdc_bench.plant import vehicle as veh
        from ivdc_bench.procedures.context import context_from_config

        cfg = load_config(REPO / "configs" / "fmvss126.yaml").config
        vehicle = context_from_config(cfg).vehicle
        self.n = n
        rng = np.random.default_rng(0)
        plant = veh.record(vehicle, n, 1e-3).view(np.ndarray)
        tires = tire.record(vehicle.tire, n).view(np.ndarray)
        x = veh.initial_state(n, 22.0, vehicle)
        x[:, veh.VY] = rng.uniform(0.3, 1.2, n)
        x[:, veh.R] = rng.uniform(0.2, 0.6, n)
        x[:, veh.PHI] = rng.uniform(0.0, 0.05, n)
        lagged = np.zeros((n, veh.N_DERIVED))
        lagged[:, veh.D_AY] = rng.uniform(3.0, 8.0, n)
        lagged[:, veh.D_FY_FRONT] = rng.uniform(2000.0, 8000.0, n)
        brake = np.tile([0.0, 800.0, 0.0, 300.0], (n, 1))
        delta = rng.uniform(0.01, 0.08, n)
        mu = np.full(n, float(cfg.road.mu))
        kappa = rng.uniform(-0.03, 0.03, (n, 4))
        alpha = rng.uniform(0.02, 0.10, (n, 4))
        fz = rng.uniform(2500.0, 5000.0, (n, 4))
        ky = np.ones((n, 4))
        opts = dict(OPTIONS, cache=False)
        rhs, forces = veh.rhs, tire.tire_forces
        nstate, nder, nrows = veh.N_STATES, veh.N_DERIVED, veh.N_WHEEL_ROWS

        @numba.njit(**opts)
        def tires_runs(calls, kappa, alpha, fz, mu, tires, ky, fx, fy):
            s = 0.0
            for _ in range(calls):
                for i in range(kappa.shape[0]):
                    forces(kappa[i], alpha[i], fz[i], mu[i], tires[i], ky[i], fx[i], fy[i])
                s += fy[0, 1]
            return s

        @numba.njit(**opts)
        def tires_lanes(calls, kappa, alpha, fz, mu, tires, ky, fx, fy):
            s = 0.0
            for _ in range(calls):
                forces(kappa, alpha, fz, mu[0], tires[0], ky, fx, fy)
                s += fy[1]
            return s

        @numba.njit(**opts)
        def rhs_runs(calls, x, delta, brake, mu, lagged, plant, tires, dx, jac, der, ws):
            s = 0.0
            for _ in range(calls):
                for i in range(x.shape[0]):
                    rhs(x[i], delta[i], brake[i], 100.0, mu[i], lagged[i], plant[i], tires[i], dx[i], jac[i], der[i],
                        ws[i])
                s += dx[0, 1]
            return s

        @numba.njit(**opts)
        def rhs_lanes(calls, x, delta, brake, mu, lagged, plant, tires, dx, jac, der, ws):
            s = 0.0
            for _ in range(calls):
                for i in range(x.shape[1]):
                    rhs(x[:, i], delta[i], brake[:, i], 100.0, mu[i], lagged[:, i], plant[i], tires[i], dx[:, i],
                        jac[:, i], der[:, i], ws[:, :, i])
                s += dx[1, 0]
            return s

        def flat(a):        # (n, 4) -> the lanes' layout, wheel by wheel, the runs innermost
            return np.ascontiguousarray(a.T).ravel()

        t_runs = (kappa, alpha, fz, mu, tires, ky, np.empty((n, 4)), np.empty((n, 4)))
        t_lanes = (flat(kappa), flat(alpha), flat(fz), mu, tires, flat(ky), np.empty(4 * n), np.empty(4 * n))
        r_runs = (x, delta, brake, mu, lagged, plant, tires, np.empty((n, nstate)), np.empty((n, 4)),
                  np.empty((n, nder)), np.empty((n, nrows, 4)))
        r_lanes = (np.ascontiguousarray(x.T), delta, np.ascontiguousarray(brake.T), mu,
                   np.ascontiguousarray(lagged.T), plant, tires, np.empty((nstate, n)), np.empty((4, n)),
                   np.empty((nder, n)), np.empty((nrows, 4, n)))
        self.fns = {"tires_runs": tires_runs, "tires_lanes": tires_lanes, "rhs_runs": rhs_runs,
                    "rhs_lanes": rhs_lanes}
        self.args = {"tires_runs": t_runs, "tires_lanes": t_lanes, "rhs_runs": r_runs, "rhs_lanes": r_lanes}
        for w in WORKS:
            self.work(w, 1)
        # The same numbers either way (the kernels are the same; the layout only moves them).
        fx_runs, fy_runs = t_runs[6], t_runs[7]
        assert np.array_equal(flat(fx_runs), t_lanes[6]) and np.array_equal(flat(fy_runs), t_lanes[7])
        assert np.array_equal(r_runs[7], r_lanes[7].T) and np.array_equal(r_runs[9], r_lanes[9].T)

    def work(self, what: str, calls: int) -> float:
        return self.fns[what](calls, *self.args[what])

    def packed(self, what: str) -> tuple[int, int]:
        """(packed, scalar) double-precision arithmetic instructions in the compiled function's asm."""
        fn = self.fns[what]
        asm = fn.inspect_asm(fn.signatures[0])
        ops = r"(?:add|sub|mul|div|sqrt|max|min|fmadd\d*|fmsub\d*|fnmadd\d*|fnmsub\d*|cmp\w*|blendv|and|andn|or|xor)"
        packed = len(re.findall(rf"\bv{ops}pd\b", asm))
        scalar = len(re.findall(rf"\bv{ops}sd\b", asm))
        return packed, scalar


class Step:
    """The whole loop's run-step on a batch of ``n`` SwD runs (half controlled, 45-300 deg), as
    ``benchmarks.callgrind_step`` builds it: a simulation of 0.5 s and more (at least 32,000
    run-steps more, up to 4 s) less one of 0.5 s, per run-step."""

    def __init__(self, n: int):
        from benchmarks.bench import Swd

        self.swd, self.n = Swd(), n
        self.runs = []
        longer = max(0.5, min(4.0, 32.0 / n))
        for t in (0.5, 0.5 + longer):
            batch, params = self.swd.batch(n, controlled=np.arange(n) % 4 < 2,
                                           amplitudes_deg=np.linspace(45.0, 300.0, n), t_end=t)
            self.runs.append((batch, params))
        self.steps = round(longer / self.swd.settings().dt_s)

    def run(self, batch, params, lanes: bool):
        """The batch by the scalar loop (as ``benchmarks.bench`` runs it) or in lanes (:mod:`benchmarks.lanes_loop`)."""
        if not lanes:
            return self.swd.run(batch, params)
        from benchmarks import lanes_loop

        return lanes_loop.simulate(self.swd.ctx.vehicle, params, batch, self.swd.settings())

    def ns(self, lanes: bool = False) -> float:
        """CPU time of this thread [ns] a run-step (the machine's other work takes wall time, not this)."""
        t0 = time.thread_time()
        self.run(*self.runs[0], lanes)
        t1 = time.thread_time()
        self.run(*self.runs[1], lanes)
        return ((time.thread_time() - t1) - (t1 - t0)) / (self.n * self.steps) * 1e9


def loop_ab(sizes, turns: int) -> None:
    """The whole loop on batches of each size, in lanes (:mod:`benchmarks.lanes_loop`) and by the
    scalar loop, alternating in this process: CPU time per run-step (:class:`Step`), medians over
    the turns and of each turn's ratio; the two records compared first (equal to the bit)."""
    for n in sizes:
        step = Step(n)
        a, b = (step.run(*step.runs[0], on) for on in (True, False))
        assert all(np.array_equal(a.signals[k], b.signals[k], equal_nan=True) for k in a.signals)
        for on in (True, False):
            step.ns(on)
        load0 = Path("/proc/loadavg").read_text().split()[:3]
        res = {True: [], False: []}
        gc.disable()
        for turn in range(turns):
            for on in ((True, False) if turn % 2 == 0 else (False, True)):
                res[on].append(step.ns(on))
        gc.enable()
        r = np.array(res[True]) / np.array(res[False])
        load1 = Path("/proc/loadavg").read_text().split()[:3]
        print(f"{n:5d} runs: lanes {np.median(res[True]):7.1f} ns, scalar {np.median(res[False]):7.1f} ns a run-step; "
              f"lanes/scalar median {np.median(r):.3f} (p10 {np.percentile(r, 10):.3f}, "
              f"p90 {np.percentile(r, 90):.3f}); load {load0} -> {load1}", flush=True)


def timed(n: int, calls: int, turns: int) -> None:
    proto, step = Prototype(n), Step(n)
    print(f"batch of {n} runs; /proc/loadavg {Path('/proc/loadavg').read_text().split()[:3]}")
    times = {w: [] for w in (*WORKS, "step")}
    gc.disable()
    for turn in range(turns):
        order = WORKS if turn % 2 == 0 else WORKS[::-1]
        for w in order:
            t0 = time.thread_time()
            proto.work(w, calls)
            times[w].append((time.thread_time() - t0) / (calls * n) * 1e9)
        times["step"].append(step.ns())
    gc.enable()
    print(f"the whole loop (sim.loop.advance, the default config): {np.median(times['step']):.1f} ns a run-step; "
          f"each work's share of it in the same turn:")
    for w in WORKS:
        print(f"   {w:12s}{np.median(np.array(times[w]) / np.array(times['step'])):7.3f}")
    print(f"{'work':12s}{'ns a run':>10s}{'ratio to runs':>15s}{'packed pd':>11s}{'scalar sd':>11s}")
    for w in WORKS:
        base = "tires_runs" if w.startswith("tires") else "rhs_runs"
        ratio = np.median(np.array(times[w]) / np.array(times[base]))
        packed, scalar = proto.packed(w)
        print(f"{w:12s}{np.median(times[w]):10.1f}{ratio:15.3f}{packed:11d}{scalar:11d}")
    print(f"after: /proc/loadavg {Path('/proc/loadavg').read_text().split()[:3]}")


def callgrind_child(n: int, calls: int) -> None:
    proto = Prototype(n)
    _dump("start")
    _dump("null")
    for w in WORKS:
        proto.work(w, calls)
        _dump(w)


def callgrind(n: int, calls: int) -> None:
    with tempfile.TemporaryDirectory(prefix="ivdc-lanes-") as d:
        dumps = callgrind_dumps("benchmarks.lanes_prototype", ["--runs", str(n), "--calls", str(calls)], Path(d))
        null = _total(dumps["null"])
        print(f"callgrind: batch of {n} runs, {calls} calls a work (a dump costs {null} instructions)")
        per = {w: (_total(dumps[w]) - null) / (calls * n) for w in WORKS}
        for w in WORKS:
            base = "tires_runs" if w.startswith("tires") else "rhs_runs"
            print(f"{w:12s}{per[w]:10.0f} instructions a run   ({per[base] / per[w]:.2f}x fewer than {base})")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=64, help="runs in the batch (default 64)")
    parser.add_argument("--calls", type=int, default=200, help="batch calls a turn (default 200)")
    parser.add_argument("--turns", type=int, default=41, help="turns of each work (default 41)")
    parser.add_argument("--callgrind", action="store_true", help="instruction counts under valgrind's callgrind")
    parser.add_argument("--loop", default=None, metavar="N,N,...",
                        help="instead: the whole loop in lanes vs the scalar loop on batches of these sizes")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.loop:
        loop_ab([int(v) for v in args.loop.split(",")], args.turns)
    elif args.child:
        callgrind_child(args.runs, args.calls)
    elif args.callgrind:
        callgrind(args.runs, args.calls)
    else:
        timed(args.runs, args.calls, args.turns)


if __name__ == "__main__":
    main()
