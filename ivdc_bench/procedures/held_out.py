"""Held-out validation: the FMVSS 126 procedure under conditions no tuning saw.

A controller setting tuned on the regulation's series (``scripts/tune_production_gains.py``: the
nominal car at 80 km/h on mu 0.9, counter-clockwise) is evidence only where it was not tuned.
Each held-out variant (``procedures.held_out.variants``; by default entry 78 and 82 km/h, the two
ends of S7.9's tolerance, road mu 0.8 and 1.0, and 150 kg of payload) is judged as the regulation
judges a vehicle: its own SIS with the controller on gives its A, then both controlled SwD series,
the verdict over every run. The controller keeps its nominal parameters, and the ECU keeps the
nominal road mu it assumes (it does not know the road), as in the robustness study, whose
simulation and judging this procedure shares (:func:`ivdc_bench.procedures.robustness.judge_samples`).
The double lane changes of the thesis and the ISO 3888-2 ladders are held out too; they are
procedures of their own (``configs/held_out.yaml`` runs all of them).
"""

from __future__ import annotations

from ..sim.executor import SerialExecutor
from .base import ProcedureBase, ProcedureResult, Stage
from .context import BenchContext
from .robustness import SAMPLES_PER_JOB, judge_samples, sample_procedures, sampled_work


def variant_samples(cfg, bench_cfg, road_mu: float) -> list[dict]:
    """The variants as the robustness study's samples: the nominal car, each variant's changes."""
    return [{"sample": v.name, "mu": road_mu if v.mu is None else float(v.mu), "payload_kg": float(v.payload_kg),
             "cornering_stiffness_scale": 1.0, "peak_friction_scale": 1.0, "cg_height_offset_m": 0.0,
             "speed_kph": None if v.speed_kph is None else float(v.speed_kph)} for v in cfg.variants]


def run_held_out(ctx: BenchContext, cfg, bench_cfg, progress=None):
    """Run the held-out variants. Returns ``(rows, result)``: one row per variant (its A, runs passed,
    worst ratios, smallest displacement, worst whole-window ratio and chatter) and the count passed."""
    sis_cfg, swd_cfg = sample_procedures(bench_cfg, cfg.sis_runs_per_direction, cfg.directions)
    samples = variant_samples(cfg, bench_cfg, ctx.road_mu)
    worker_ctx = ctx._replace(executor=SerialExecutor())
    jobs = [(worker_ctx, samples[j:j + SAMPLES_PER_JOB], bench_cfg, sis_cfg, swd_cfg)
            for j in range(0, len(samples), SAMPLES_PER_JOB)]
    rows = []
    for job_rows in ctx.executor.run_many(judge_samples, jobs, progress):
        rows.extend(job_rows)
    rows = [{"variant": r.pop("sample"), **r} for r in rows]
    n_pass = sum(bool(r["passed"]) for r in rows)
    return rows, {"variants": len(rows), "passed": n_pass,
                  "text": f"{n_pass} of {len(rows)} held-out variants pass FMVSS 126"}


class HeldOutProcedure(ProcedureBase):
    """The held-out validation as a procedure of the registry."""

    name = "held_out"
    title = "the held-out validation"

    def work(self, cfg) -> dict:
        c = self.config(cfg)
        return {} if c is None else sampled_work(cfg, "held_out", len(c.variants), c.sis_runs_per_direction,
                                                 c.directions)

    def run(self, stage: Stage, section) -> ProcedureResult:
        rows, result = run_held_out(stage.ctx, section, stage.cfg, stage.progress)
        return ProcedureResult("held_out", block=result, tables={"held_out": rows})

    def line(self, result: ProcedureResult) -> str:
        return str(result.block.get("text", ""))
