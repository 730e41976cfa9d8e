"""Executors: split + merge, local processes and a real Dask LocalCluster give the serial results."""

import os

import numpy as np
import pytest

from ivdc_bench.procedures import maneuvers
from ivdc_bench.procedures.context import context_from_config, make_batch, task
from ivdc_bench.sim import executor as ex
from ivdc_bench.sim import tasks
from ivdc_bench.units import DEG, KPH


@pytest.fixture(scope="module")
def swd_task(ideal_chain_config):
    ctx = context_from_config(ideal_chain_config)       # no sensor noise: repeated runs are equal
    amp = np.array([40.0, 120.0, 200.0, 270.0, 60.0]) * DEG
    direction = np.array([1.0, -1.0, 1.0, -1.0, 1.0])
    hw = maneuvers.Profile(maneuvers.swd_handwheel, {"amplitude_rad": amp, "direction": direction}, t_start_s=0.5)
    batch, params = make_batch(ctx, hw, [f"r{i}" for i in range(5)], speed_mps=80 * KPH, hold_speed=False,
                               mu=np.array([0.9, 0.9, 0.8, 0.9, 1.0]), afs=np.array([1, 1, 0, 0, 1], bool),
                               dyc=np.array([1, 0, 1, 0, 1], bool), t_end_s=3.5)
    return task(ctx, batch, params, spin_heading_rad=np.pi / 2)


@pytest.fixture(scope="module")
def serial(swd_task):
    return ex.SerialExecutor().simulate_many([swd_task])[0]


def _same(a, b):
    assert a.labels == b.labels and a.outcome == b.outcome
    assert np.array_equal(a.n_valid, b.n_valid)
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name], equal_nan=True), name


def test_split_and_merge_is_exact(swd_task, serial):
    parts = [np.array([3, 0]), np.array([4, 1, 2])]
    responses = [tasks.run_task(tasks.split_task(swd_task, idx)) for idx in parts]
    _same(tasks.merge_responses(responses, parts, 5), serial)


def test_chunk_indices():
    chunks = tasks.chunk_indices(7, 3)
    assert [c.tolist() for c in chunks] == [[0, 1, 2], [3, 4], [5, 6]]
    assert len(tasks.chunk_indices(2, 8)) == 2


def test_strided_chunks_interleave_the_runs():
    assert [c.tolist() for c in tasks.chunk_indices(7, 3, strided=True)] == [[0, 3, 6], [1, 4], [2, 5]]


def test_local_threads_equal_serial(swd_task, serial, monkeypatch):
    monkeypatch.setattr(ex, "MIN_THREADED_RUN_STEPS", 0)
    local = ex.LocalExecutor(jobs=2)
    try:
        fractions = []
        out = local.simulate_many([swd_task, swd_task], fractions.append)
        assert local._pool is None            # the compiled loop ran in threads, no process started
    finally:
        local.close()
    _same(out[0], serial)
    _same(out[1], serial)
    assert fractions[-1] == 1.0 and fractions == sorted(fractions)
    # the threads recorded into one array, each into its runs' rows: nothing was merged
    names = [n for n in out[0].signals if n != "time_s"]
    record = out[0].signals[names[0]].base
    assert record is not None and all(out[0].signals[n].base is record for n in names)
    assert out[1].signals[names[0]].base is not record


def _blas_threads():
    from threadpoolctl import threadpool_info

    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_the_threads_run_with_blas_on_one_thread_and_restore_it(swd_task, serial, monkeypatch):
    """While the executor's threads simulate, BLAS uses one thread (its idle workers would spin on
    the cores the simulation's threads want, docs/speed.md); afterwards its counts are back."""
    from threadpoolctl import threadpool_limits

    seen = []
    part = ex._run_part_in_thread

    def spy(*args, **kwargs):
        seen.append(_blas_threads())
        return part(*args, **kwargs)

    monkeypatch.setattr(ex, "_run_part_in_thread", spy)
    monkeypatch.setattr(ex, "MIN_THREADED_RUN_STEPS", 0)
    with threadpool_limits(limits=2, user_api="blas"):      # as a process that did not limit BLAS
        before = _blas_threads()
        local = ex.LocalExecutor(jobs=2)
        try:
            out = local.simulate_many([swd_task])
        finally:
            local.close()
        after = _blas_threads()
    _same(out[0], serial)
    assert seen and all(counts and set(counts) == {1} for counts in seen)
    assert after == before


def test_a_large_batch_goes_to_the_threads_in_more_chunks_than_threads(swd_task, serial, monkeypatch):
    """A batch worth it is cut into THREAD_CHUNKS_PER_JOB strided chunks per thread, taken by the
    threads as they become free; the merged response is the serial one."""
    monkeypatch.setattr(ex, "MIN_RUN_STEPS_PER_THREAD_CHUNK", 1)
    local = ex.LocalExecutor(jobs=2)
    plan = local._plan([swd_task], ex.MIN_THREADED_RUN_STEPS, strided=True, chunks_per_job=ex.THREAD_CHUNKS_PER_JOB)
    assert [idx.tolist() for _, idx in plan] == [[0], [1], [2], [3], [4]]     # 8 chunks asked, 5 runs
    try:
        out = local.simulate_many([swd_task])
    finally:
        local.close()
    _same(out[0], serial)
    monkeypatch.setattr(ex, "MIN_RUN_STEPS_PER_THREAD_CHUNK", 10 ** 9)     # too small to cut further
    assert len(local._plan([swd_task], 0, strided=True, chunks_per_job=ex.THREAD_CHUNKS_PER_JOB)) == 2


def test_a_stopped_threaded_run_ends_at_its_next_kernel_call(swd_task, monkeypatch):
    """Ctrl-C during a threaded batch: the chunks still running stop between two kernel calls
    instead of finishing the batch (what a cancelled long study needs)."""
    monkeypatch.setattr(ex, "MIN_THREADED_RUN_STEPS", 0)
    local = ex.LocalExecutor(jobs=2)
    calls = []

    def interrupt(fraction):
        calls.append(fraction)
        raise KeyboardInterrupt

    try:
        with pytest.raises(KeyboardInterrupt):
            local.simulate_many([swd_task], interrupt)
        assert local._stop.is_set()
    finally:
        local.close()
    assert len(calls) == 1


def test_local_processes_equal_serial(swd_task, serial, monkeypatch):
    monkeypatch.setattr(ex, "MIN_PARALLEL_RUN_STEPS", 0)
    pool = ex.LocalExecutor(jobs=2, threads=False)
    try:
        fractions = []
        out = pool.simulate_many([swd_task, swd_task], fractions.append)
    finally:
        pool.close()
    _same(out[0], serial)
    _same(out[1], serial)
    assert fractions[-1] == 1.0


def test_unsplittable_batch_runs_in_process(swd_task, serial, monkeypatch):
    monkeypatch.setattr(ex, "MIN_PARALLEL_RUN_STEPS", 0)
    plain = swd_task._replace(batch=swd_task.batch._replace(handwheel=lambda t: swd_task.batch.handwheel(t)))
    assert tasks.splits_by_run(swd_task.batch.handwheel) and not tasks.splits_by_run(plain.batch.handwheel)
    pool = ex.LocalExecutor(jobs=2)
    try:
        assert pool._plan([plain]) == [(0, None)]
    finally:
        pool.close()


def _flaky_run_task(task):
    """Kill this Dask worker process the first time chunk r0 runs anywhere (a marker file)."""
    marker = os.environ["IVDC_TEST_MARKER"]
    if "r0" in task.batch.labels and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(1)
    return tasks.run_task(task)


@pytest.mark.slow
def test_dask_local_cluster_equals_serial_and_survives_a_dead_worker(swd_task, serial, monkeypatch, tmp_path):
    pytest.importorskip("distributed")
    monkeypatch.setattr(ex, "MIN_PARALLEL_RUN_STEPS", 0)
    monkeypatch.setenv("IVDC_TEST_MARKER", str(tmp_path / "killed"))

    class Flaky(ex.DaskExecutor):
        task_fn = staticmethod(_flaky_run_task)

    dask = Flaky(jobs=2)
    try:
        out = dask.simulate_many([swd_task])
    finally:
        dask.close()
    assert (tmp_path / "killed").exists()   # a worker really died mid-sweep
    _same(out[0], serial)


@pytest.fixture(scope="module")
def repeating_task(swd_task):
    """Six runs, of which three repeat others (as the SIS's three runs each way do)."""
    t = tasks.split_task(swd_task, np.array([0, 1, 0, 2, 1, 0]))
    return t._replace(batch=t.batch._replace(labels=tuple(f"run{i}" for i in range(6))))


def _counting(monkeypatch):
    simulated = []
    real = ex.sim.simulate

    def counted(vehicle, controller, batch, settings, progress=None):
        simulated.append(len(batch.labels))
        return real(vehicle, controller, batch, settings, progress)

    monkeypatch.setattr(ex.sim, "simulate", counted)
    real_part = ex.simulate_here

    def counted_part(vehicle, controller, batch, settings, progress=None, only=None, **kw):
        simulated.append(len(batch.labels) if only is None else len(only))   # a thread's part of one record
        return real_part(vehicle, controller, batch, settings, progress, only=only, **kw)

    monkeypatch.setattr(ex, "simulate_here", counted_part)
    return simulated


def test_repeated_runs_are_found_by_their_inputs(swd_task, repeating_task):
    assert tasks.repeated_runs(repeating_task).tolist() == [0, 1, 0, 3, 1, 0]
    assert tasks.repeated_runs(swd_task) is None                     # all five differ (amplitude, mu, actuation)
    one_field = repeating_task.batch._replace(mu=np.array([0.9, 0.9, 0.9000000000000001, 0.8, 0.9, 0.9]))
    assert tasks.repeated_runs(repeating_task._replace(batch=one_field)).tolist() == [0, 1, 2, 3, 1, 0]
    external = repeating_task._replace(settings=repeating_task.settings._replace(external_controller=object()))
    assert tasks.repeated_runs(external) is None                      # another controller: every run is simulated


@pytest.mark.parametrize("executor", ["serial", "threads"])
def test_a_repeated_run_is_simulated_once_with_the_same_results(repeating_task, executor, monkeypatch):
    reference = tasks.run_task(repeating_task)                        # every run simulated
    simulated = _counting(monkeypatch)
    counted = []
    if executor == "serial":
        runner = ex.SerialExecutor()
    else:
        monkeypatch.setattr(ex, "MIN_THREADED_RUN_STEPS", 0)
        runner = ex.LocalExecutor(jobs=2)
    runner.runs_observer = counted.append
    try:
        out = runner.simulate_many([repeating_task])[0]
    finally:
        runner.close()
    assert sum(simulated) == 3                                     # runs 0, 1 and 3 of six
    assert counted == [6]                                          # the console still counts six runs
    _same(out, reference)
    assert out.labels == tuple(f"run{i}" for i in range(6))
    assert np.array_equal(out.event_time_s, reference.event_time_s, equal_nan=True)
