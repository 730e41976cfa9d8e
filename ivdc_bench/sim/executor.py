"""Where simulations run: in this process, on all local cores, or on a Dask cluster.

Runs of a batch are independent (every array operation is per run), so a batch can be split
into chunks of runs, simulated anywhere, and merged back in its original order with the same
numbers as one process (:mod:`ivdc_bench.sim.tasks`). An executor takes
:class:`~ivdc_bench.sim.tasks.Task` objects (plant, controller parameters, batch, settings) and
returns :class:`ivdc_bench.sim.response.Response` objects.

* :class:`SerialExecutor` -- this process (``--jobs 1``).
* :class:`LocalExecutor` -- the local cores (``--jobs N``, default all cores). Simulations of the
  compiled loop run in threads of this process: the loop releases the GIL (numba ``nogil``), so
  the chunks of a batch run side by side with no process to start, no numba to load again and
  no record to pickle back. Work that runs Python between steps (a Python or FMU controller, a
  plant FMU) and :meth:`run_many`'s simulate-and-judge jobs use a process pool.
* :class:`DaskExecutor` -- ``dask.distributed`` (``--executor dask [--scheduler ADDRESS]``; a
  LocalCluster when no address is given). A worker that dies mid-sweep loses nothing: finished
  chunks are kept by the client and the lost ones are recomputed (``retries``).

Failure policy: a run that spins, diverges or whose user FMU fails, crashes or hangs is an
outcome inside its Response (:mod:`ivdc_bench.sim.outcomes`; a user's FMU runs in a child
process of whichever worker simulates it, :mod:`ivdc_bench.sim.contained`); an exception in a
chunk (a bug, not an outcome) is raised after the other chunks finish.

Lifecycle: pool workers die with their parent -- each sets the parent-death signal (SIGKILL,
``prctl(PR_SET_PDEATHSIG)`` on Linux) when it starts and ignores Ctrl-C, which the parent
handles; :meth:`LocalExecutor.close` terminates the workers at once when the parent unwinds
from an interrupt or an error (the CLI turns SIGTERM into one). A LocalCluster binds loopback
only and starts no dashboard unless ``dashboard=True``.
"""

from __future__ import annotations

import os
import sys
import threading
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, as_completed, wait
from typing import Callable, Optional, Sequence

import numpy as np

from . import simulate as sim
from .cosimulation import simulate_here
from .response import Response
from .tasks import (
    Task,
    chunk_indices,
    compiled_only,
    in_place_parts,
    merge_responses,
    record_shape,
    run_task,
    split_task,
    splits_by_run,
    with_repeats,
    without_repeats,
)
from .worker_processes import worker_init

#: Below this many run-steps a task runs in the calling process (process start-up dominates).
MIN_PARALLEL_RUN_STEPS = 200_000
#: Below this many run-steps a task of the compiled loop is not split over threads.
MIN_THREADED_RUN_STEPS = 20_000
#: A task of at least this many run-steps per thread is split into this many chunks per thread,
#: which the threads take as they become free: runs differ in cost (controlled or not, spinning
#: or not), and with one chunk per thread the batch waits for the slower half (docs/developing.md,
#: "Where simulations run").
THREAD_CHUNKS_PER_JOB = 4
MIN_RUN_STEPS_PER_THREAD_CHUNK = 25_000


class _Stopped(Exception):
    """A threaded chunk stopped between two of its kernel calls (the run is being cancelled)."""


def _run_task_in_thread(task: Task, done: list, slot: int, stop: threading.Event) -> Response:
    """:func:`run_task` in a worker thread: the loop is called in chunks, after each the fraction
    done goes to ``done[slot]`` and a set ``stop`` ends the task (a cancelled run does not wait
    for the rest of a long batch)."""
    def step(fraction):
        done[slot] = fraction
        if stop.is_set():
            raise _Stopped

    return sim.simulate(task.vehicle, task.controller, task.batch, task.settings, step)


def _run_part_in_thread(task: Task, index, record, done: list, slot: int, stop: threading.Event) -> Response:
    """The runs ``index`` of ``task`` in a worker thread, into their rows of ``record`` (shared by
    the threads of the task: no copy to merge afterwards); progress and stop as
    :func:`_run_task_in_thread`. The Response's per-run fields are valid at ``index`` only."""
    def step(fraction):
        done[slot] = fraction
        if stop.is_set():
            raise _Stopped

    chunk = max(sim.MIN_CHUNK_STEPS, sim.CHUNK_WORK // max(len(index), 1))
    return simulate_here(task.vehicle, task.controller, task.batch, task.settings, step, record=record,
                         chunk_steps=chunk, only=index)


def _gather(pool, fn, jobs, progress=None) -> list:
    """``[fn(job) for job in jobs]`` on a pool, in order; ``progress(fraction)`` as jobs finish; an
    exception of a job is raised after the others finish."""
    futures = {pool.submit(fn, job): k for k, job in enumerate(jobs)}
    out, errors = [None] * len(jobs), []
    for done, fut in enumerate(as_completed(futures), start=1):
        try:
            out[futures[fut]] = fut.result()
        except Exception as exc:  # noqa: BLE001 - re-raised after the others finish
            errors.append(exc)
        if progress is not None:
            progress(done / len(jobs))
    if errors:
        raise errors[0]
    return out


#: Below this many items :meth:`map` runs in the calling process.
MIN_PARALLEL_ITEMS = 16


def announce_runs(executor, tasks) -> None:
    """Tell ``executor.runs_observer`` (a callable, or None) how many runs ``tasks`` hold, before
    they are simulated: the console's progress counts runs with it."""
    observer = getattr(executor, "runs_observer", None)
    if observer is not None:
        observer(sum(t.n_runs for t in tasks))


class _Executor:
    """What every executor shares: :meth:`simulate_many` over its own ``_simulate``."""

    jobs = 1
    runs_observer = None

    def simulate_many(self, tasks: Sequence[Task], progress: Optional[Callable[[float], None]] = None):
        """The responses of ``tasks``, in order; ``progress(fraction done)``. A run that repeats
        another of its task is not simulated again (:func:`repeated_runs`)."""
        announce_runs(self, tasks)
        tasks, repeats = without_repeats(tasks)
        return with_repeats(self._simulate(tasks, progress), repeats)


class SerialExecutor(_Executor):
    """Everything in this process."""

    name = "serial"

    def map(self, fn, items):
        """``[fn(item) for item in items]`` (the executors' generic parallel map)."""
        return [fn(item) for item in items]

    def run_many(self, fn, jobs, progress: Optional[Callable[[float], None]] = None) -> list:
        """``[fn(job) for job in jobs]`` where the simulations run (here: this process), in order;
        ``progress(fraction of jobs done)``. For work that simulates and judges on the worker and
        returns small results (rows), not records."""
        out = []
        for k, job in enumerate(jobs):
            out.append(fn(job))
            if progress is not None:
                progress((k + 1) / len(jobs))
        return out

    def _simulate(self, tasks, progress):
        out = []
        for k, task in enumerate(tasks):
            sub = None if progress is None else (lambda f, k=k: progress((k + f) / len(tasks)))
            out.append(sim.simulate(task.vehicle, task.controller, task.batch, task.settings, sub))
        return out

    def close(self):
        pass


class _ChunkingExecutor(_Executor):
    """Shared logic: split every task into chunks, submit them all, merge in order."""

    def _plan(self, tasks, min_run_steps=MIN_PARALLEL_RUN_STEPS, strided=False, chunks_per_job=1):
        plan = []  # (task index, chunk indices or None for "whole task in-process")
        for t_i, task in enumerate(tasks):
            splittable = splits_by_run(task.batch.handwheel)
            if not splittable:
                plan.append((t_i, None))
                continue
            n_chunks = self.jobs if task.run_steps >= min_run_steps else 1
            if chunks_per_job > 1 and task.run_steps >= self.jobs * chunks_per_job * MIN_RUN_STEPS_PER_THREAD_CHUNK:
                n_chunks = self.jobs * chunks_per_job
            for idx in chunk_indices(task.n_runs, n_chunks, strided):
                plan.append((t_i, idx))
        return plan

    def _assemble(self, tasks, plan, results):
        out = []
        for t_i, task in enumerate(tasks):
            mine = [(idx, r) for (ti, idx), r in zip(plan, results) if ti == t_i]
            if len(mine) == 1 and (mine[0][0] is None or len(mine[0][0]) == task.n_runs):
                out.append(mine[0][1])
            else:
                out.append(merge_responses([r for _, r in mine], [idx for idx, _ in mine], task.n_runs))
        return out

    def _subtask(self, tasks, t_i, idx):
        return tasks[t_i] if idx is None or len(idx) == tasks[t_i].n_runs else split_task(tasks[t_i], idx)


def one_blas_thread():
    """A context in which BLAS (OpenBLAS, MKL, ...) uses one thread of this process, as the console
    process sets for itself (:mod:`ivdc_bench.cli.entry`): the records' setup makes a few BLAS calls
    on 3 x 3 matrices (the AFS motor's matrix exponential, a chunk's records), after each of which
    OpenBLAS's idle worker thread spins about 0.1 s on another core, the core a simulation thread
    wants (docs/speed.md). Restores the counts on exit; the libraries' threads are found by
    threadpoolctl."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


class LocalExecutor(_ChunkingExecutor):
    """The local cores: threads for the compiled loop, a pool of worker processes for the rest
    (each created on first use, reused)."""

    name = "local"

    #: Seconds between two progress reports of threaded chunks.
    progress_interval_s = 0.1

    def __init__(self, jobs: Optional[int] = None, threads: bool = True):
        self.jobs = max(1, jobs or os.cpu_count() or 1)
        self.threads = threads     # False: the compiled loop's chunks go to the process pool too
        self._pool = None
        self._threads = None
        self._stop = threading.Event()

    def _ensure_pool(self):
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.jobs, initializer=worker_init,
                                             initargs=(os.getpid(),))
        return self._pool

    def map(self, fn, items):
        """``[fn(item) for item in items]`` over the local pool (``fn`` module-level, items picklable)."""
        items = list(items)
        if self.jobs == 1 or len(items) < MIN_PARALLEL_ITEMS:
            return [fn(item) for item in items]
        chunk = max(1, len(items) // (4 * self.jobs))
        return list(self._ensure_pool().map(fn, items, chunksize=chunk))

    def run_many(self, fn, jobs, progress=None) -> list:
        """:meth:`SerialExecutor.run_many` over the local pool (``fn`` module-level, jobs
        picklable); an exception of a job is raised after the others finish."""
        jobs = list(jobs)
        if self.jobs == 1 or len(jobs) < 2:
            return SerialExecutor().run_many(fn, jobs, progress)
        return _gather(self._ensure_pool(), fn, jobs, progress)

    def _simulate(self, tasks, progress):
        if self.jobs > 1 and self.threads and compiled_only(tasks):
            return self._simulate_threaded(tasks, progress)
        plan = self._plan(tasks)
        if self.jobs == 1 or len(plan) == 1 or sum(t.run_steps for t in tasks) < MIN_PARALLEL_RUN_STEPS:
            return SerialExecutor()._simulate(tasks, progress)
        results = _gather(self._ensure_pool(), run_task, [self._subtask(tasks, t_i, idx) for t_i, idx in plan],
                          progress)
        return self._assemble(tasks, plan, results)

    def _simulate_threaded(self, tasks, progress):
        """Every chunk of ``tasks`` on a thread of this process; ``progress`` gets the run-steps
        done so far (weighted by each chunk's share) from the calling thread every
        :attr:`progress_interval_s`. BLAS runs on one thread meanwhile (:func:`one_blas_thread`)."""
        with one_blas_thread():
            return self._simulate_in_threads(tasks, progress)

    def _simulate_in_threads(self, tasks, progress):
        plan = self._plan(tasks, MIN_THREADED_RUN_STEPS, strided=True, chunks_per_job=THREAD_CHUNKS_PER_JOB)
        if self._threads is None:
            self._threads = ThreadPoolExecutor(max_workers=self.jobs, thread_name_prefix="ivdc-sim")
        # A task split over threads records into one array, each thread into its runs' rows
        # (allocated, not filled: each part fills its own rows, on its own core).
        shared = {t_i: np.empty(record_shape(tasks[t_i])) for t_i, idx in plan
                  if idx is not None and len(idx) < tasks[t_i].n_runs}
        run_steps = [tasks[t_i].run_steps * (1.0 if idx is None else len(idx) / tasks[t_i].n_runs) for t_i, idx in plan]
        total = sum(run_steps) or 1.0
        weights = [r / total for r in run_steps]
        done = [0.0] * len(plan)
        self._stop.clear()
        futures = [self._threads.submit(_run_part_in_thread, tasks[t_i], idx, shared[t_i], done, k, self._stop)
                   if t_i in shared else self._threads.submit(_run_task_in_thread, tasks[t_i], done, k, self._stop)
                   for k, (t_i, idx) in enumerate(plan)]
        pending = set(futures)
        try:
            while pending:
                finished, pending = wait(pending, timeout=self.progress_interval_s, return_when=FIRST_COMPLETED)
                for fut in finished:
                    done[futures.index(fut)] = 1.0
                if progress is not None:
                    progress(min(1.0, sum(w * f for w, f in zip(weights, done))))
        except BaseException:
            self._stop.set()      # the chunks still running end at their next kernel call
            raise
        errors = [fut.exception() for fut in futures if fut.exception() is not None]
        if errors:
            raise errors[0]
        results = [fut.result() for fut in futures]
        out = []
        for t_i, task in enumerate(tasks):
            mine = [(idx, r) for (ti, idx), r in zip(plan, results) if ti == t_i]
            out.append(in_place_parts([r for _, r in mine], [idx for idx, _ in mine], task.n_runs) if t_i in shared
                       else mine[0][1])
        return out

    def close(self):
        """Shut the pools down; after an interrupt or an error (an exception is being handled)
        the threads stop at their next kernel call and the worker processes are terminated
        instead of finishing their chunks."""
        if self._threads is not None:
            threads, self._threads = self._threads, None
            if sys.exc_info()[0] is not None:
                self._stop.set()
            threads.shutdown(wait=True, cancel_futures=True)
        if self._pool is None:
            return
        pool, self._pool = self._pool, None
        if sys.exc_info()[0] is None:
            pool.shutdown()
            return
        processes = list((getattr(pool, "_processes", None) or {}).values())
        manager = getattr(pool, "_executor_manager_thread", None)   # (shutdown forgets it)
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            if proc.is_alive():
                proc.terminate()
        for proc in processes:
            proc.join(timeout=2.0)
            if proc.is_alive():
                proc.kill()
        # The pool's manager thread closes its wake-up pipe when it sees the workers gone. Left
        # running, it races the interpreter's exit, whose hook writes to that pipe without the
        # pool's lock (CPython 3.11 concurrent.futures.process._python_exit) and can print an
        # OSError traceback after the run was interrupted cleanly: wait for it here.
        if manager is not None and manager.is_alive():
            manager.join(timeout=5.0)


class DaskExecutor(_ChunkingExecutor):
    """A Dask distributed cluster: ``scheduler`` address, or a LocalCluster on loopback."""

    name = "dask"
    #: The function each chunk runs on a worker (a module-level, picklable callable).
    task_fn = staticmethod(run_task)

    #: Seconds to wait for a scheduler given by address.
    connect_timeout_s = 10

    def __init__(self, scheduler: Optional[str] = None, jobs: Optional[int] = None, retries: int = 3,
                 dashboard: bool = False):
        from dask.distributed import Client, LocalCluster

        self._cluster = None
        if scheduler:
            if "://" not in scheduler and ":" not in scheduler:
                raise ValueError(f"not a scheduler address (expected tcp://HOST:PORT): {scheduler!r}")
            self.client = Client(scheduler, timeout=self.connect_timeout_s)
        else:
            n = max(1, jobs or os.cpu_count() or 1)
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                         host="127.0.0.1", dashboard_address="127.0.0.1:0" if dashboard else None)
            self.client = Client(self._cluster)
        workers = len(self.client.scheduler_info().get("workers", {})) or 1
        self.jobs = max(1, jobs or workers)
        self.retries = retries

    def map(self, fn, items):
        """``[fn(item) for item in items]`` in this process: the bench maps file writes, whose
        files belong on this machine, not on a (possibly remote) worker's disk."""
        return [fn(item) for item in items]

    def run_many(self, fn, jobs, progress=None) -> list:
        """:meth:`SerialExecutor.run_many` on the cluster's workers (each job retried on a lost
        worker); only each job's result travels back to the client."""
        from dask.distributed import as_completed as dask_completed

        jobs = list(jobs)
        futures = self.client.map(fn, jobs, retries=self.retries, pure=False)
        order = {f.key: k for k, f in enumerate(futures)}
        out = [None] * len(jobs)
        for done, fut in enumerate(dask_completed(futures), start=1):
            out[order[fut.key]] = fut.result()
            if progress is not None:
                progress(done / len(jobs))
        return out

    def _simulate(self, tasks, progress):
        plan = self._plan(tasks)
        subtasks = [self._subtask(tasks, t_i, idx) for t_i, idx in plan]
        return self._assemble(tasks, plan, self.run_many(self.task_fn, subtasks, progress))

    def close(self):
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(kind: str = "local", jobs: Optional[int] = None, scheduler: Optional[str] = None):
    """The executor of the CLI's ``--executor`` / ``--jobs`` / ``--scheduler`` options. One job (or
    the serial executor) also keeps the loop's first compile on one core
    (:func:`ivdc_bench.sim.compile_ahead.limit_cores`)."""
    from .compile_ahead import limit_cores

    limit_cores(1 if kind == "serial" or jobs == 1 else jobs)
    if kind == "dask":
        return DaskExecutor(scheduler, jobs)
    if kind == "local":
        return SerialExecutor() if jobs == 1 else LocalExecutor(jobs)
    if kind == "serial":
        return SerialExecutor()
    raise ValueError(f"unknown executor {kind!r} (expected local, serial or dask)")
