"""One trial of ``ivdc-bench tune``: the training set simulated and judged, the intervention and
the constraints.

**The training set** (the only runs a trial sees; ``training`` of the space file). For every plant
(the nominal car first, then the space's Monte-Carlo samples and named variants): its own slowly
increasing steer with the controller on (A of the vehicle as tested), then the controlled car's
sine-with-dwell series at the config's amplitudes, in the training directions (the nominal car) or
the samples' directions. On the nominal car only, as the numerical checks: the same series with the
DYC alone (``afs.enabled: false``, ``rho_override: 0``: the brakes take the whole corrective
moment), the series again at dt/2 (and the DYC-only one), and the training double lane change
(400 deg at 100 km/h by default, not the thesis's Table 5.3 case) at dt and dt/2. A plant other
than the nominal keeps the controller's nominal parameters and the nominal road mu the ECU assumes,
as in the robustness study (:mod:`ivdc_bench.procedures.robustness`, whose :func:`sample_vehicle`
makes its vehicle).

**Feasible** when, on every plant and run: S5.2 passes with the space's margins (both ratios at
most their limits less the margin, the displacement at least its limit plus the margin), the
whole-window yaw rate stays within ``max_window_ratio`` of the eq. 4.6 bound (on the nominal car at
dt/2 as well), no command chatters (at dt/2 neither)
(``max_chatter_share``), halving the step moves no peak, ratio, displacement or DLC figure beyond
``convergence``, no run is marginal (its margin to a limit within its dt -> dt/2 uncertainty:
:func:`ivdc_bench.procedures.uncertainty.marginal`, the verification's rule), and the training DLC's
``must_settle`` cases end settled at dt and dt/2. The checks run in that order and
a trial stops at the first that fails (the rest is not simulated); what it violated is recorded.

**The intervention** of a series (:func:`effort_terms`): the brake energy (the brake torques at the
rolling speed, as ``ivdc-bench compare`` measures it, :func:`ivdc_bench.results.regression_gate.effort`), the AFS
angle's integral and its travel (the integral of its rate), and the mean speed lost, summed over
the runs of the series. :func:`score` weighs each term relative to the starting set's value and
takes the worst plant or a quantile over the plants.

:func:`evaluate` is module-level and takes one picklable job, so trials run in worker processes or on
a Dask cluster as well as here.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ivdc_bench.errors import ConfigError
from ivdc_bench.results.regression_gate import effort as run_effort
from ivdc_bench.tuning.space import EFFORT_TERMS, SearchSpace
from ivdc_bench.units import DEG, KPH

#: The constraints in the order optuna gets them (each <= 0 when met).
CONSTRAINTS = ("S5.2 with margins", "whole-window ratio", "chatter", "dt/2 peak", "dt/2 ratio",
               "dt/2 displacement", "dt/2 DLC", "marginal runs", "DLC settles")
#: A constraint not evaluated (an earlier one failed, the trial stopped) counts as unmet by this; a
#: measured excess counts as less (:func:`_unmet`).
UNKNOWN = 1.0
#: The objective value of a trial whose effort could not be measured (A not reached, an invalid config).
NO_SCORE = 1e3


class TrialJob(NamedTuple):
    """What one trial's evaluation needs (picklable): the config file, every ``--set`` override (the
    command's, then the trial's), the space, and ``allow_outside``."""

    config: str
    overrides: tuple
    space: SearchSpace
    allow_outside: bool = False


def evaluate(job: TrialJob) -> dict:
    """Judge one trial on the training set. Returns ``{"violations", "constraints", "plants", "nominal",
    "smallest_margin"}``: what it violated (empty: feasible), optuna's constraint values
    (:data:`CONSTRAINTS`), one entry per plant judged (its A, runs passed, worst ratios, whole-window
    ratio, chatter, effort terms, smallest margin) and the nominal car's numerical checks."""
    import warnings

    from ivdc_bench.config import load_config

    np.seterr(all="ignore")
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    try:
        cfg = load_config(job.config, list(job.overrides), allow_outside=job.allow_outside).config
    except ConfigError as exc:
        why = "; ".join(f"{k}: {m}" if k else m for _, k, m in exc.problems)[:300]
        return _result([f"invalid config: {why}"], {}, [], {})
    return _Trial(cfg, job.space).run()


def _result(violations, checks, plants, nominal) -> dict:
    constraints = [_unmet(checks[name]) if name in checks else UNKNOWN for name in CONSTRAINTS]
    margins = [p["smallest_margin"] for p in plants if p.get("smallest_margin") is not None]
    return {"violations": violations, "constraints": [float(c) for c in constraints], "plants": plants,
            "nominal": nominal, "smallest_margin": min(margins) if margins else None}


def effort_score(result: dict, space: SearchSpace, normalisers: dict) -> float | None:
    """The weighted intervention of a judged trial: per plant the weighted sum of its effort terms,
    each over the starting set's (``normalisers``), then the worst plant or the plants' quantile
    (``plants.score``); None when a plant's effort was not measured (it was not judged)."""
    obj = space.objective
    plants = result.get("plants") or []
    if not plants or any(p.get("effort") is None for p in plants):
        return None
    per_plant = [sum(getattr(obj.weights, k) * p["effort"][k] / (normalisers.get(k) or 1.0) for k in EFFORT_TERMS)
                 for p in plants]
    if space.plants.score == "worst" or len(per_plant) == 1:
        return float(max(per_plant))
    return float(np.quantile(per_plant, space.plants.quantile, method="higher"))


def _unmet(excess: float) -> float:
    """A measured constraint as optuna gets it: met (<= 0) as it is, an excess ``e`` over the limit as
    ``e / (1 + e)``, below :data:`UNKNOWN`: a trial that got further always ranks above one that
    stopped earlier (the sampler orders infeasible trials by the sum of their violations)."""
    if not math.isfinite(excess):
        return UNKNOWN if excess > 0 else -1.0
    return excess if excess <= 0 else excess / (1.0 + excess)


def score(result: dict, space: SearchSpace, normalisers: dict) -> float | None:
    """The objective of a judged trial (smaller is better), or None when no effort was measured:
    :func:`effort_score` plus ``window_ratio`` times the worst whole-window ratio of the plants."""
    value = effort_score(result, space, normalisers)
    if value is None:
        return None
    windows = [p["window_ratio"] for p in result["plants"] if p.get("window_ratio") is not None]
    return float(value + space.objective.window_ratio * (max(windows) if windows else 0.0))


def least_regularisation(values: dict, space: SearchSpace) -> float:
    """The mean position of the numeric parameters in their ranges on their scales (0 at ``low``)."""
    parts = [space.parameters[k].position(v) for k, v in values.items()
             if k in space.parameters and space.parameters[k].numeric]
    return float(np.mean(parts)) if parts else 0.0


def normalisers_of(result: dict) -> dict:
    """The starting set's effort terms on the nominal car (each term's scale in :func:`score`); a term
    that is 0 (or not measured) scales by 1."""
    plants = result.get("plants") or []
    eff = plants[0].get("effort") if plants else None
    return {k: (eff[k] if eff and eff.get(k) else 1.0) for k in EFFORT_TERMS}


# --- the trial ---------------------------------------------------------------------------------------


def effort_terms(response, indices, wheel_radius_m: float) -> dict:
    """The intervention of the runs ``indices`` of a response, summed over them (speed lost: their mean)."""
    out = dict.fromkeys(EFFORT_TERMS, 0.0)
    lost = []
    for i in indices:
        run = response.run(i)
        e = run_effort(run, wheel_radius_m)
        out["brake_energy_kj"] += e["brake_energy_kj"]
        out["afs_angle_deg_s"] += e["afs_integral_deg_s"]
        afs = np.asarray(run["afs_correction_rad"], float)
        out["afs_rate_deg"] += float(np.nansum(np.abs(np.diff(afs)))) / DEG if afs.size > 1 else 0.0
        vx = np.asarray(run["vx_mps"], float)
        lost.append(float(vx[0] - vx[-1]) / KPH)
    out["speed_lost_kph"] = float(np.mean(lost)) if lost else 0.0
    return out


def _finite_max(values, default=0.0) -> float:
    values = [float(v) for v in values if v is not None and not isinstance(v, bool) and math.isfinite(float(v))]
    return max(values) if values else default


def _chatter(rows) -> float:
    return _finite_max([r.get("chatter_afs_share") for r in rows] + [r.get("chatter_yaw_moment_share") for r in rows])


def _nominal_ecu(task, mu_nominal: float):
    """The task with the controller's friction assumption set back to the nominal road mu."""
    return task._replace(controller=task.controller._replace(
        mu_estimate=np.full_like(task.controller.mu_estimate, mu_nominal)))


class _Plant(NamedTuple):
    name: str
    ctx: object
    sis_cfg: object
    swd_cfg: object
    nominal: bool


class _Trial:
    """The checks of one trial, in order; :meth:`run` stops at the first violated."""

    def __init__(self, cfg, space: SearchSpace):
        from ivdc_bench.procedures.context import context_from_config

        self.cfg, self.space, self.c = cfg, space, space.constraints
        self.ctx = context_from_config(cfg)
        self.checks: dict = {}
        self.violations: list = []
        self.plants: list = []
        self.nominal: dict = {}

    # -- the plants ----------------------------------------------------------------------------------

    def _plants(self) -> list:
        from ivdc_bench.config.schema_procedures import SisConfig, SwdConfig
        from ivdc_bench.plant.vehicle import params_from_config as vehicle_params
        from ivdc_bench.procedures.robustness import draw_samples, sample_vehicle

        cfg, tr, pl = self.cfg, self.space.training, self.space.plants
        sis0 = (cfg.procedures.sis or SisConfig()).model_copy(update={"controller": "on"})
        swd0 = (cfg.procedures.swd or SwdConfig()).model_copy(update={"vehicles": ["controlled"],
                                                                      "amplitude_deg": None})
        out = [_Plant("nominal", self.ctx, sis0, swd0.model_copy(update={"directions": list(tr.directions)}), True)]
        extra = []
        if pl.samples is not None:
            s_cfg = pl.samples
            for s in draw_samples(s_cfg):
                extra.append((f"sample {s['sample']}", {**s, "speed_kph": None}, s_cfg.directions,
                              s_cfg.sis_runs_per_direction))
        for v in pl.variants:
            s = {"mu": self.ctx.road_mu if v.mu is None else float(v.mu), "payload_kg": float(v.payload_kg),
                 "cornering_stiffness_scale": 1.0, "peak_friction_scale": 1.0, "cg_height_offset_m": 0.0,
                 "speed_kph": v.speed_kph}
            extra.append((v.name, s, tr.directions, sis0.runs_per_direction))
        for name, s, directions, sis_runs in extra:
            ctx = self.ctx._replace(vehicle=vehicle_params(sample_vehicle(cfg.vehicle, s), cfg.road), road_mu=s["mu"],
                                    gvwr_kg=max(cfg.vehicle.gvwr_kg, cfg.vehicle.mass_kg + s["payload_kg"]))
            speed = {} if s.get("speed_kph") is None else {"speed_kph": float(s["speed_kph"])}
            out.append(_Plant(name, ctx, sis0.model_copy(update={"runs_per_direction": sis_runs, **speed}),
                              swd0.model_copy(update={"directions": list(directions), **speed}), False))
        return out

    def _ecu(self, plant: _Plant, task):
        return task if plant.nominal else _nominal_ecu(task, self.ctx.road_mu)

    # -- simulation ----------------------------------------------------------------------------------

    def _amplitude(self, plant: _Plant):
        """A [deg] of the plant's SIS, or (None, why)."""
        from ivdc_bench.procedures.sis import ANotReached, SisIncomplete, judge_sis, plan_sis

        resp = plant.ctx.executor.simulate_many([self._ecu(plant, plan_sis(plant.ctx, plant.sis_cfg))])[0]
        try:
            return judge_sis(resp, plant.sis_cfg)[1]["a_deg"], None
        except ANotReached as exc:
            return None, f"A not reached ({exc.reason[:120]})"
        except SisIncomplete as exc:
            return None, f"SIS could not be completed ({exc.reason[:120]})"

    def _series(self, plant: _Plant, a_deg: float, ctx=None, dyc_only=False):
        """The plant's controlled SwD series: ``(rows, response)`` (``ctx``: another step)."""
        from ivdc_bench.procedures.swd import judge_swd, plan_swd

        ctx = plant.ctx if ctx is None else ctx
        if dyc_only:
            c = ctx.controller_config
            c = c.model_copy(update={"afs": c.afs.model_copy(update={"enabled": False}), "rho_override": 0.0})
            ctx = ctx._replace(controller_config=c)   # the same settings (AFS authority): only the law's switches
        task, plan = plan_swd(ctx, plant.swd_cfg, a_deg, self.cfg.simulation.spin_heading_deg)
        resp = ctx.executor.simulate_many([self._ecu(plant, task)])[0]
        rows, _ = judge_swd(ctx, resp, plan, plant.swd_cfg, a_deg)
        return rows, resp

    def _dlc(self, ctx):
        from ivdc_bench.config.schema_procedures import DlcConfig
        from ivdc_bench.procedures.dlc import judge_dlc, plan_dlc

        d = self.space.training.dlc
        dlc_cfg = (self.cfg.procedures.dlc or DlcConfig()).model_copy(update={
            "enabled": True, "amplitude_deg": d.amplitude_deg, "speed_kph": d.speed_kph, "mu": d.mu,
            "cases": list(d.cases)})
        task = plan_dlc(ctx, dlc_cfg)
        return judge_dlc(dlc_cfg, task, ctx.executor.simulate_many([task])[0], ctx.road_mu)

    # -- judging -------------------------------------------------------------------------------------

    def _judge_plant(self, plant: _Plant) -> dict:
        from ivdc_bench.procedures import uncertainty as unc

        a_deg, why = self._amplitude(plant)
        entry = {"plant": plant.name, "a_deg": a_deg}
        if a_deg is None:
            self.violations.append(f"{plant.name}: {why}")
            entry.update(passed=None, effort=None, smallest_margin=None)
            return entry
        rows, resp = self._series(plant, a_deg)
        lim = unc.swd_limits(self.ctx.regulation)
        c = self.c
        shortfall, margin, n_fail, incomplete = -math.inf, math.inf, 0, []
        for r in rows:
            if r.get("passed") is None:
                incomplete.append(r["run_id"])
                continue
            n_fail += not r["passed"]
            r1, r175 = r.get("ratio_1_pct"), r.get("ratio_175_pct")
            parts, own = [], []
            if r1 is None or r175 is None or not (math.isfinite(r1) and math.isfinite(r175)):
                parts.append(UNKNOWN)
            else:
                parts += [(r1 - (lim.ratio_1_pct - c.ratio_1_margin_pct)) / lim.ratio_1_pct,
                          (r175 - (lim.ratio_175_pct - c.ratio_175_margin_pct)) / lim.ratio_175_pct]
                own += [(lim.ratio_1_pct - r1) / lim.ratio_1_pct, (lim.ratio_175_pct - r175) / lim.ratio_175_pct]
            if r.get("responsiveness_applies"):
                y, ylim = r.get("displacement_m"), r.get("displacement_limit_m")
                parts.append(((ylim + c.displacement_margin_m) - y) / ylim)
                own.append((y - ylim) / ylim)
            if not r["passed"] and max(parts) <= 0:
                parts.append(UNKNOWN)        # failed for a reason the numbers do not show (not evaluable)
            shortfall = max(shortfall, *parts)
            if own:
                margin = min(margin, *own)
        window = _finite_max([r.get("window_ratio_to_bound") for r in rows], None)
        if c.max_window_ratio is not None and window is not None:
            margin = min(margin, (c.max_window_ratio - window) / c.max_window_ratio)
        done = [i for i, r in enumerate(rows) if r.get("passed") is not None]
        entry.update(runs=len(rows), runs_passed=sum(bool(r.get("passed")) for r in rows), passed=n_fail == 0
                     and not incomplete, max_ratio_1_pct=_finite_max([r.get("ratio_1_pct") for r in rows], None),
                     max_ratio_175_pct=_finite_max([r.get("ratio_175_pct") for r in rows], None),
                     min_displacement_m=min([r["displacement_m"] for r in rows if r.get("responsiveness_applies")
                                             and r.get("displacement_m") is not None] or [None], key=_none_last),
                     window_ratio=window, chatter=_chatter(rows),
                     effort=effort_terms(resp, done, self.cfg.vehicle.wheel_radius_m),
                     smallest_margin=None if margin == math.inf else float(margin))
        if incomplete:
            first = next(r for r in rows if r["run_id"] == incomplete[0])
            self.violations.append(f"{plant.name}: {len(incomplete)} run(s) could not be completed "
                                   f"({incomplete[0]}: {first.get('failure')})")
            shortfall = max(shortfall, UNKNOWN)
        elif n_fail:
            self.violations.append(f"{plant.name}: {n_fail} of {len(rows)} runs fail S5.2")
        elif shortfall > 0:
            self.violations.append(f"{plant.name}: a run within the margins of S5.2's limits")
        if c.max_window_ratio is not None and window is not None and window > c.max_window_ratio:
            self.violations.append(f"{plant.name}: whole-window ratio {window:.3f}")
        if entry["chatter"] >= c.max_chatter_share:
            self.violations.append(f"{plant.name}: chatter {entry['chatter']:.3f}")
        self._worst("S5.2 with margins", shortfall)
        self._worst("whole-window ratio", -1.0 if c.max_window_ratio is None or window is None
                    else (window - c.max_window_ratio) / c.max_window_ratio)
        self._worst("chatter", (entry["chatter"] - c.max_chatter_share) / c.max_chatter_share)
        if plant.nominal:
            self._rows, self._a_deg = rows, a_deg
        return entry

    def _worst(self, name, value):
        self.checks[name] = max(self.checks.get(name, -math.inf), float(value))

    def _convergence(self, plant: _Plant, rows, a_deg, tag: str, dyc_only=False):
        """The series at dt/2: its changes (peak %, ratio points, displacement m) and marginal runs."""
        from ivdc_bench.procedures import uncertainty as unc
        from ivdc_bench.procedures.verification import at_step

        fine, _ = self._series(plant, a_deg, ctx=at_step(plant.ctx, 2), dyc_only=dyc_only)
        conv = self.c.convergence
        peak = ratio = disp = 0.0
        n_marginal, marginal_runs = 0, []
        limits = unc.swd_limits(self.ctx.regulation)
        for a, b in zip(rows, fine):
            if a["outcome"] != b["outcome"] or a.get("peak_yaw_rate_deg_s") is None or b.get("peak_yaw_rate_deg_s") \
                    is None:
                peak = ratio = disp = math.inf
            else:
                peak = max(peak, 100 * abs(b["peak_yaw_rate_deg_s"] / a["peak_yaw_rate_deg_s"] - 1))
                ratio = max(ratio, abs(a["ratio_1_pct"] - b["ratio_1_pct"]),
                            abs(a["ratio_175_pct"] - b["ratio_175_pct"]))
                disp = max(disp, abs(a["displacement_m"] - b["displacement_m"]))
            if not dyc_only:
                col = unc.annotation(unc.run_lines("swd", [a, b]), 2)
                is_marginal, reason = unc.marginal({**a, **col}, limits, [a.get("passed"), b.get("passed")])
                if is_marginal:
                    n_marginal += 1
                    marginal_runs.append(f"{a['run_id']}: {reason}")
        out = {f"{tag}peak_change_pct": peak, f"{tag}ratio_change_pct_points": ratio,
               f"{tag}displacement_change_m": disp}
        self._worst("dt/2 peak", (peak - conv.peak_pct) / conv.peak_pct)
        self._worst("dt/2 ratio", (ratio - conv.ratio_pct_points) / conv.ratio_pct_points)
        self._worst("dt/2 displacement", (disp - conv.displacement_m) / conv.displacement_m)
        label = tag.replace("_", " ").strip()
        label = f"{label}: " if label else ""
        if peak >= conv.peak_pct:
            self.violations.append(f"{label}dt/2 peak {peak:.2f} %")
        if ratio >= conv.ratio_pct_points:
            self.violations.append(f"{label}dt/2 ratio {ratio:.3f} pt")
        if disp >= conv.displacement_m:
            self.violations.append(f"{label}dt/2 displacement {1000 * disp:.1f} mm")
        # no chatter at dt/2 either
        fine_chatter = _chatter(fine)
        out[f"{tag}chatter_dt2"] = fine_chatter
        self._worst("chatter", (fine_chatter - self.c.max_chatter_share) / self.c.max_chatter_share)
        if fine_chatter >= self.c.max_chatter_share:
            self.violations.append(f"{label}dt/2 chatter {fine_chatter:.3f}")
        if not dyc_only:
            # the whole-window bound holds at dt/2 too (a figure of the set must hold at half the step)
            bound = self.c.max_window_ratio
            window = _finite_max([r.get("window_ratio_to_bound") for r in fine], None)
            out["window_ratio_dt2"] = window
            if bound is not None and window is not None:
                self._worst("whole-window ratio", (window - bound) / bound)
                if window > bound:
                    self.violations.append(f"dt/2: whole-window ratio {window:.4f}")
            out["marginal_runs"] = marginal_runs
            if self.c.not_marginal:
                self.checks["marginal runs"] = float(n_marginal)
                if n_marginal:
                    self.violations.append(f"{n_marginal} marginal run(s) ({marginal_runs[0]})")
            else:
                self.checks["marginal runs"] = -1.0
        return out

    def _dlc_checks(self):
        from ivdc_bench.procedures.verification import at_step

        rows, fine = self._dlc(self.ctx), self._dlc(at_step(self.ctx, 2))
        chatter = max(_chatter(rows), _chatter(fine))       # at dt and at dt/2
        change = 0.0
        for a, b in zip(rows, fine):
            if a["outcome"] != b["outcome"]:
                change = math.inf
                continue
            for key in ("rmse_yaw_rate_deg_s", "max_abs_side_slip_deg"):
                if a.get(key) and b.get(key) is not None:
                    change = max(change, 100 * abs(b[key] / a[key] - 1))
        conv = self.c.convergence
        self._worst("chatter", (chatter - self.c.max_chatter_share) / self.c.max_chatter_share)
        self._worst("dt/2 DLC", -1.0 if conv is None else (change - conv.dlc_pct) / conv.dlc_pct)
        if chatter >= self.c.max_chatter_share:
            self.violations.append(f"DLC: chatter {chatter:.3f}")
        if conv is not None and change >= conv.dlc_pct:
            self.violations.append(f"DLC: dt/2 change {change:.2f} %")
        unsettled = [f"{r['case']} {r['outcome']}" + (" at dt/2" if k else "")
                     for k, rs in enumerate((rows, fine)) for r in rs
                     if r["case"] in self.space.training.dlc.must_settle and r["outcome"] != "ok"]
        n_judged = 2 * len(self.space.training.dlc.must_settle)            # at dt and at dt/2
        self._worst("DLC settles", len(unsettled) / n_judged if unsettled else -1.0)
        if unsettled:
            self.violations.append(f"DLC: {', '.join(unsettled)}")
        return {"dlc_chatter": chatter, "dlc_change_pct": change,
                "dlc_outcomes": {r["case"]: r["outcome"] for r in rows}}

    def run(self) -> dict:
        plants = self._plants()
        nominal = plants[0]
        self.plants.append(self._judge_plant(nominal))
        for p in plants[1:]:
            if self.violations:
                break
            self.plants.append(self._judge_plant(p))
        dyc_rows = None
        if not self.violations and self.space.training.dyc_only:
            dyc_rows, _ = self._series(nominal, self._a_deg, dyc_only=True)
            self.nominal["dyc_only_chatter"] = ch = _chatter(dyc_rows)
            self._worst("chatter", (ch - self.c.max_chatter_share) / self.c.max_chatter_share)
            if ch >= self.c.max_chatter_share:
                self.violations.append(f"DYC only: chatter {ch:.3f}")
        conv = self.c.convergence
        if conv is None:
            for name in ("dt/2 peak", "dt/2 ratio", "dt/2 displacement", "dt/2 DLC", "marginal runs"):
                self.checks[name] = -1.0
        if not self.violations and conv is not None:
            self.nominal.update(self._convergence(nominal, self._rows, self._a_deg, ""))
        if not self.violations and conv is not None and dyc_rows is not None:
            self.nominal.update(self._convergence(nominal, dyc_rows, self._a_deg, "dyc_only_", dyc_only=True))
        if self.space.training.dlc is None:
            self.checks.setdefault("dt/2 DLC", -1.0)
            self.checks.setdefault("DLC settles", -1.0)
        elif not self.violations:
            self.nominal.update(self._dlc_checks())
        if not self.violations and self.space.training.dlc is not None and conv is None:
            self.checks["dt/2 DLC"] = -1.0
        return _result(self.violations, self.checks, self.plants, self.nominal)


def _none_last(v):
    return math.inf if v is None else v
