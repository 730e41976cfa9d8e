"""Monte-Carlo robustness of the FMVSS 126 verdict over plant variants.

Each sample is a vehicle drawn (seeded, uniformly) from the configured ranges of road mu,
payload, plant tire cornering stiffness and peak friction, and CG height, while the controller
keeps its nominal parameters (its bicycle model, gains and the nominal road mu it assumes).
Every sample gets what the regulation gives a vehicle: its own SIS (A of the vehicle as
tested) and the whole controlled SwD series; it passes when every run passes. The samples are
split into small jobs that the bench's executor runs where its simulations run (this process,
the local cores, a Dask cluster): each job simulates its samples' SIS runs together, then their
SwD series, judges them and returns one row per sample, so only rows travel back and the
client's memory does not grow with the records of a block.

Payload sits at the CG: it adds to the total and the sprung mass and to the roll inertia
about the roll axis (m h_s^2); the yaw inertia about the CG is unchanged.
"""

from __future__ import annotations

import numpy as np

from ..config.schema_procedures import SisConfig, SwdConfig
from ..sim.executor import SerialExecutor
from ..vehicle import params_from_config as vehicle_params
from .context import BenchContext
from .sis import judge_sis, plan_sis
from .swd import judge_swd, plan_swd

#: Samples per block (per executor job; at least BLOCK_MIN_SAMPLES): results are kept per block.
BLOCK_SAMPLES_PER_JOB = 8
BLOCK_MIN_SAMPLES = 8
#: Samples one worker job simulates and judges (it returns their rows, never their records).
SAMPLES_PER_JOB = 2

#: Sampled quantities: (config key, column name in the samples table).
PARAMETERS = ("mu", "payload_kg", "cornering_stiffness_scale", "peak_friction_scale", "cg_height_offset_m")


def draw_samples(cfg) -> list[dict]:
    """The plant samples: uniform in each range, from ``numpy.random.default_rng(seed)``."""
    rng = np.random.default_rng(cfg.seed)
    draws = {k: rng.uniform(*getattr(cfg, k), size=cfg.samples) for k in PARAMETERS}
    return [{"sample": i, **{k: float(draws[k][i]) for k in PARAMETERS}} for i in range(cfg.samples)]


def sample_vehicle(vehicle_cfg, s: dict):
    """The vehicle config of one sample (a modified copy of the nominal one)."""
    v = vehicle_cfg
    hs = v.cg_height_m + s["cg_height_offset_m"] - v.roll_axis_height_m
    tire = v.tire.model_copy(update={
        "cornering_stiffness_per_load": v.tire.cornering_stiffness_per_load * s["cornering_stiffness_scale"],
        "peak_friction_scale": v.tire.peak_friction_scale * s["peak_friction_scale"]})
    return v.model_copy(update={
        "mass_kg": v.mass_kg + s["payload_kg"], "sprung_mass_kg": v.sprung_mass_kg + s["payload_kg"],
        "cg_height_m": v.cg_height_m + s["cg_height_offset_m"],
        "roll_inertia_kgm2": v.roll_inertia_kgm2 + s["payload_kg"] * hs ** 2, "tire": tire})


def clopper_pearson(k: int, n: int, level: float):
    """Exact (Clopper-Pearson) confidence interval of a binomial proportion k/n.

    The bounds are quantiles of beta distributions, ``B(a/2; k, n-k+1)`` and
    ``B(1-a/2; k+1, n-k)``, taken from the inverse regularised incomplete beta function
    (``scipy.special.betaincinv``, what ``scipy.stats.beta.ppf`` evaluates, bit for bit): importing
    ``scipy.stats`` costs a study about two seconds, ``scipy.special`` a quarter of that."""
    a = 1.0 - level
    from scipy.special import betaincinv  # here, not at import: only a study's interval needs it

    lo = 0.0 if k == 0 else float(betaincinv(k, n - k + 1, a / 2))
    hi = 1.0 if k == n else float(betaincinv(k + 1, n - k, 1 - a / 2))
    return lo, hi


def sample_procedures(bench_cfg, sis_runs_per_direction: int, directions) -> tuple:
    """The SIS and SwD settings each sample (or held-out variant) is judged with: the bench's, the
    controller on in the SIS, the controlled vehicle's regulation series in ``directions``."""
    sis_cfg = (bench_cfg.procedures.sis or SisConfig()).model_copy(
        update={"runs_per_direction": sis_runs_per_direction, "controller": "on"})
    swd_cfg = (bench_cfg.procedures.swd or SwdConfig()).model_copy(
        update={"vehicles": ["controlled"], "directions": list(directions),
                "amplitude_deg": None, "fixed_amplitudes_deg": None})
    return sis_cfg, swd_cfg


def run_robustness(ctx: BenchContext, cfg, bench_cfg, progress=None, on_partial=None):
    """Run the study. Returns ``(rows, result)``: one row per sample and the aggregate.

    Samples run in blocks (all of a block's runs on the executor at once); after each block
    ``on_partial(rows_so_far)`` is called, so a long study interrupted keeps its finished samples.
    """
    sis_cfg, swd_cfg = sample_procedures(bench_cfg, cfg.sis_runs_per_direction, cfg.directions)
    samples = draw_samples(cfg)
    block = max(BLOCK_MIN_SAMPLES, BLOCK_SAMPLES_PER_JOB * getattr(ctx.executor, "jobs", 1))
    executor = ctx.executor
    worker_ctx = ctx._replace(executor=SerialExecutor())   # inside a job everything runs where it is
    rows = []
    for b0 in range(0, len(samples), block):
        part = samples[b0:b0 + block]
        size = len(part)
        sub = None if progress is None else (
            lambda f, b0=b0, k=size: progress((b0 + f * k) / len(samples)))
        jobs = [(worker_ctx, part[j:j + SAMPLES_PER_JOB], bench_cfg, sis_cfg, swd_cfg)
                for j in range(0, size, SAMPLES_PER_JOB)]
        for job_rows in executor.run_many(judge_samples, jobs, sub):
            rows.extend(job_rows)
        if on_partial is not None:
            on_partial(rows)
    n_pass = sum(r["passed"] for r in rows)
    lo, hi = clopper_pearson(n_pass, len(rows), cfg.confidence)
    worst = sorted(rows, key=lambda r: -r["utilisation"])[:cfg.worst]
    result = {
        "samples": len(rows), "passed": n_pass, "pass_rate": n_pass / len(rows),
        "confidence": cfg.confidence, "pass_rate_ci": [lo, hi], "seed": cfg.seed,
        "ranges": {k: list(getattr(cfg, k)) for k in PARAMETERS},
        "worst_samples": [r["sample"] for r in worst],
        "text": (f"{n_pass} of {len(rows)} plant samples pass FMVSS 126 ({100 * n_pass / len(rows):.1f} %, "
                 f"{100 * cfg.confidence:.0f} % CI {100 * lo:.1f}-{100 * hi:.1f} %)"),
    }
    return rows, result


def judge_samples(job) -> list[dict]:
    """One worker job: simulate and judge its samples (``(ctx, samples, bench_cfg, sis_cfg,
    swd_cfg)``) and return their rows; the time series stay on the worker and are dropped, so
    a study's memory is that of a job, not of its sample count."""
    ctx, samples, bench_cfg, sis_cfg, swd_cfg = job
    return _run_block(ctx, samples, bench_cfg, sis_cfg, swd_cfg, None)


def _run_block(ctx, samples, bench_cfg, sis_cfg, swd_cfg, progress):
    """Simulate and judge a few samples: their SIS runs together, then their SwD series. A sample
    with a ``speed_kph`` runs its SIS and SwD at that entry speed (the held-out validation's)."""
    ctxs = [ctx._replace(vehicle=vehicle_params(sample_vehicle(bench_cfg.vehicle, s), bench_cfg.road),
                         road_mu=s["mu"],
                         gvwr_kg=max(bench_cfg.vehicle.gvwr_kg, bench_cfg.vehicle.mass_kg + s["payload_kg"]))
            for s in samples]
    sis_cfgs = [_at_speed(sis_cfg, s) for s in samples]
    swd_cfgs = [_at_speed(swd_cfg, s) for s in samples]
    half = (lambda f: progress(0.5 * f)) if progress else None
    # The ECU keeps the nominal road mu: only the plant's road changes.
    sis_tasks = [_nominal_ecu(plan_sis(c, sc), ctx.road_mu) for c, sc in zip(ctxs, sis_cfgs)]
    a_deg = [judge_sis(resp, sc)[1]["a_deg"]
             for resp, sc in zip(ctx.executor.simulate_many(sis_tasks, half), sis_cfgs)]
    planned = [plan_swd(c, wc, a, bench_cfg.simulation.spin_heading_deg) for c, wc, a in zip(ctxs, swd_cfgs, a_deg)]
    swd_tasks = [_nominal_ecu(t, ctx.road_mu) for t, _ in planned]
    rest = (lambda f: progress(0.5 + 0.5 * f)) if progress else None
    swd_resp = ctx.executor.simulate_many(swd_tasks, rest)
    rows = []
    for s, c, wc, a, (_, plan), resp in zip(samples, ctxs, swd_cfgs, a_deg, planned, swd_resp):
        runs, res = judge_swd(c, resp, plan, wc, a)
        v = res["verdicts"]["controlled"]
        r1 = [r.get("ratio_1_pct", np.nan) for r in runs]
        r175 = [r.get("ratio_175_pct", np.nan) for r in runs]
        disp = [r["displacement_m"] for r in runs if r.get("responsiveness_applies")]
        lim = [r["displacement_limit_m"] for r in runs if r.get("responsiveness_applies")]
        util = [np.nanmax(r1) / 35.0, np.nanmax(r175) / 20.0]
        if disp:
            util.append(max(li / max(d, 1e-9) for d, li in zip(disp, lim)))
        rows.append({**s, "a_deg": a, "runs": v["n_runs"], "runs_passed": v["n_passed"], "passed": v["passed"],
                     "spin_outs": v["spin_outs"], "max_ratio_1_pct": float(np.nanmax(r1)),
                     "max_ratio_175_pct": float(np.nanmax(r175)),
                     "min_displacement_m": float(min(disp)) if disp else None,
                     "utilisation": float(max(util)), "first_failing_run": v["first_failing_run_id"],
                     "max_window_ratio_to_bound": _worst(runs, "window_ratio_to_bound"),
                     "max_chatter_share": max(_worst(runs, "chatter_afs_share"),
                                              _worst(runs, "chatter_yaw_moment_share"))})
    return rows


def _worst(rows, key) -> float:
    """The largest finite ``key`` of the rows (0 when none has one)."""
    values = [r.get(key) for r in rows]
    values = [float(v) for v in values if v is not None and np.isfinite(v)]
    return max(values) if values else 0.0


def _at_speed(procedure_cfg, sample: dict):
    """The SIS or SwD settings of a sample: its entry speed when it has one."""
    speed = sample.get("speed_kph")
    return procedure_cfg if speed is None else procedure_cfg.model_copy(update={"speed_kph": float(speed)})


def _nominal_ecu(task, mu_nominal):
    """The task with the controller's friction assumption set back to the nominal road mu."""
    return task._replace(controller=task.controller._replace(
        mu_estimate=np.full_like(task.controller.mu_estimate, mu_nominal)))
