"""Search the IVDC's gains (or only the bench's regularisation of its laws) on the training set.

The thesis's gains (Appendix A) were tuned for its ideal steer-by-wire AFS. With a production
actuator (10 deg of road-wheel correction at 300 deg/s, ``configs/controllers/authority/
production.yaml``) they let the yaw rate overshoot the controller's own bound (eq. 4.6,
``0.85 mu g / v_x``). This script searches a setting on the regulation and on the intervention
only; no thesis number is a target.

**Training set** (the only runs a trial sees): the config's slowly increasing steer for A (the
controller on, as the regulation runs it), then the FMVSS 126 sine-with-dwell series at the
config's speed and road, counter-clockwise (the two series mirror each other), at the config's
step and at half of it; and the same series with the DYC alone (``afs.enabled: false``,
``rho_override: 0``: the brakes take the whole corrective moment), judged for chatter and
convergence only, so the DYC's law and regularisation are exercised too (in the integrated
setting the AFS does most of the work in a SwD); and a training double lane change that is not the
thesis's (:data:`TRAINING_DLC`: 400 deg at 100 km/h on the config's road, its DYC-only and AFS+DYC
cases), judged for chatter and convergence only. Everything else is held out: the clockwise series, the other entry
speeds, roads and loads, the double lane changes and ISO 3888 (``scripts/validate_held_out.py``).

A trial is **feasible** when, on the training set,

* every run passes S5.2 (both ratios, the responsiveness);
* the whole-window yaw rate stays within ``--max-window-ratio`` (1.05) of the eq. 4.6 bound at
  every amplitude (:attr:`ivdc_bench.results.tables.SwdRow.window_ratio_to_bound`);
* the commands do not chatter: the AFS command's and the DYC yaw moment's spectral energy above
  10 Hz stays below 5 % in every run (:func:`ivdc_bench.procedures.metrics.chatter_share`);
* halving the step moves no run's peak yaw rate by 1 % or more, no ratio by 0.1 percentage point
  or more and no displacement by 5 mm or more.

Among feasible trials the **objective**, smaller is better, is (``--objective performance``, the
default) the worst whole-window ratio plus ``EFFORT_WEIGHT`` times the intervention over the
series relative to the starting setting's (the AFS angle time [rad s] plus the brake torque time
of the four wheels [kN m s]); or (``--objective least-regularisation``, for the thesis's own
setting, whose gains are not ours to change) the least smoothing: the mean over the
regularisation keys of where each lies in its range on its scale (0 at the low end), so the laws
stay as close to the thesis's as the numerical requirements allow. Infeasible trials
are kept and printed with what they violated. The search is optuna's TPE sampler with its
constraint handling, seeded; the best setting goes into the config by hand, with the command and
the seed that found it.

    python scripts/tune_production_gains.py --space production [--trials 150] [--seed 7]
    python scripts/tune_production_gains.py --space regularisation --config configs/thesis_ideal.yaml
    python scripts/tune_production_gains.py --score-only [--config configs/fmvss126.yaml] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from ivdc_bench.config import load_config  # noqa: E402
from ivdc_bench.procedures.context import context_from_config  # noqa: E402
from ivdc_bench.procedures.dlc import run_dlc  # noqa: E402
from ivdc_bench.procedures.metrics import CHATTER_LIMIT  # noqa: E402
from ivdc_bench.procedures.sis import run_sis  # noqa: E402
from ivdc_bench.procedures.swd import run_swd  # noqa: E402

#: The bench's regularisation of the laws (boundary layers, fade-ins, the stability index's filter):
#: numerics and smoothness, not the thesis's gains. (low, high, "log" | "linear") or a list of choices.
REGULARISATION = {
    "controller.boundary_layer.yaw_rate_error_deg_s": (1.0, 60.0, "log"),
    "controller.boundary_layer.yaw_surface_deg": (0.1, 10.0, "log"),
    "controller.boundary_layer.side_slip_error_deg": (0.1, 5.0, "log"),
    "controller.boundary_layer.side_slip_surface_deg": (0.1, 5.0, "log"),
    "controller.boundary_layer.dyc_side_slip_rate_error_deg_s": (0.5, 30.0, "log"),
    "controller.boundary_layer.dyc_surface_deg": (0.1, 10.0, "log"),
    "controller.afs.engagement_ramp_deg_s": (0.5, 15.0, "log"),
    "controller.dyc.engagement_ramp_deg_s": (0.5, 10.0, "log"),
    "controller.stability_index_filter_s": (0.005, 0.1, "log"),
    "controller.yaw_rate_target_filter_s": (0.0, 0.15, "linear"),
    "controller.side_slip_target_filter_s": (0.0, 0.15, "linear"),
}
#: The production setting: the regularisation and the gains and keys tuned with them.
PRODUCTION = {
    "controller.gains.afs_yaw.alpha": (0.5, 6.0, "log"),
    "controller.gains.afs_yaw.beta": (0.002, 0.2, "log"),
    "controller.gains.afs_yaw.k1": (1e-4, 1e-2, "log"),
    "controller.gains.afs_yaw.k2": (0.3, 5.0, "log"),
    "controller.gains.dyc_side_slip.k1": (0.3, 5.0, "log"),
    "controller.gains.dyc_side_slip.k2": (0.3, 3.0, "log"),
    "controller.dyc.yaw_rate_threshold_deg_s": (2.0, 5.0, "linear"),
    "controller.target_side_slip": ["steady_state", "zero"],
    "controller.dyc.afs_residual": [True, False],
    # rho(chi)'s knee: the AFS alone up to it, blending to the DYC alone at chi = 1 (Fig. 4.5)
    "controller.rho.chi": (0.2, 0.9, "linear", "[0.0, {:.4f}, 1.0]"),
    **REGULARISATION,
}
SPACES = {"production": PRODUCTION, "regularisation": REGULARISATION}

#: Largest changes at half the step (the convergence requirement of docs/model.md).
MAX_PEAK_CHANGE_PCT, MAX_RATIO_CHANGE_PCT_POINTS, MAX_DISPLACEMENT_CHANGE_M = 1.0, 0.1, 0.005
EFFORT_WEIGHT = 0.05


def _override(key, value):
    if isinstance(value, bool):
        return f"{key}={str(value).lower()}"
    return f"{key}={value}" if isinstance(value, str) else f"{key}={float(value)!r}"


def suggest(trial, space):
    """One trial's {key: value} from ``space`` (optuna's suggest API); a range with a fourth entry,
    a format, gives the value that format makes of the number drawn (e.g. a list)."""
    out = {}
    for key, spec in space.items():
        if isinstance(spec, list):
            out[key] = trial.suggest_categorical(key, spec)
        else:
            low, high, scale, *template = spec
            value = trial.suggest_float(key, low, high, log=scale == "log")
            out[key] = template[0].format(value) if template else value
    return out


def steering_amplitude(config, overrides):
    """A [deg] by the config's SIS (the regulation's: controller on), or None if not reached."""
    cfg = load_config(config, list(overrides) + ["procedures.dlc.enabled=false"]).config
    return run_sis(context_from_config(cfg), cfg.procedures.sis)[2]["a_deg"]


def series(config, overrides, a_deg, dt_factor=1.0):
    """The controlled counter-clockwise series' rows and response at ``dt_factor`` times the step."""
    cfg = load_config(config, list(overrides)).config
    extra = ["procedures.sis.enabled=false", "procedures.dlc.enabled=false", "procedures.swd.vehicles=[controlled]",
             "procedures.swd.directions=[ccw]", f"simulation.dt_s={cfg.simulation.dt_s * dt_factor!r}"]
    cfg = load_config(config, list(overrides) + extra).config
    response, rows, _ = run_swd(context_from_config(cfg), cfg.procedures.swd, a_deg, cfg.simulation.spin_heading_deg)
    return rows, response


def _finite_max(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return max(values) if values else 0.0


def measures(rows, response) -> dict:
    """The series' verdict, worst whole-window ratio, chatter and intervention."""
    brake = afs = 0.0
    for i in range(len(rows)):
        run = response.run(i)
        dt = run["time_s"][1] - run["time_s"][0]
        brake += float(sum(np.nansum(run[f"brake_{w}_nm"]) for w in ("lf", "rf", "lr", "rr")) * dt)
        afs += float(np.nansum(np.abs(run["afs_correction_rad"])) * dt)
    return {"passed": all(bool(r["passed"]) for r in rows),
            "window": _finite_max(r.get("window_ratio_to_bound") for r in rows),
            "first_peak": _finite_max(r.get("first_peak_ratio_to_bound") for r in rows),
            "chatter": _finite_max([r.get("chatter_afs_share") for r in rows]
                                   + [r.get("chatter_yaw_moment_share") for r in rows]),
            "chatter_run": max(rows, key=lambda r: _finite_max([r.get("chatter_afs_share"),
                                                                r.get("chatter_yaw_moment_share")]))["run_id"],
            "effort": afs + brake / 1000.0, "brake_kNms": brake / 1000.0, "afs_rad_s": afs}


def step_changes(coarse, fine) -> dict:
    """Largest changes between two series' rows: peak [%], ratios [percentage points], displacement [m]."""
    peak = ratio = disp = 0.0
    for a, b in zip(coarse, fine):
        if a["outcome"] != b["outcome"] or a.get("peak_yaw_rate_deg_s") is None or b.get("peak_yaw_rate_deg_s") is None:
            peak = ratio = disp = math.inf
            continue
        peak = max(peak, 100 * abs(b["peak_yaw_rate_deg_s"] / a["peak_yaw_rate_deg_s"] - 1))
        ratio = max(ratio, abs(a["ratio_1_pct"] - b["ratio_1_pct"]), abs(a["ratio_175_pct"] - b["ratio_175_pct"]))
        disp = max(disp, abs(a["displacement_m"] - b["displacement_m"]))
    return {"peak_pct": peak, "ratio_pct_points": ratio, "displacement_m": disp}


#: The DYC-only variant of the training series (chatter and convergence only).
DYC_ONLY = ["controller.afs.enabled=false", "controller.rho_override=0.0"]
#: The training double lane change (chatter and convergence only): not the thesis's Table 5.3 case
#: (600 deg, 120 km/h, mu 0.85), which is held out.
TRAINING_DLC = ["procedures.dlc.enabled=true", "procedures.dlc.amplitude_deg=400.0", "procedures.dlc.speed_kph=100.0",
                "procedures.dlc.mu=null", "procedures.dlc.cases=[dyc, afs_dyc]"]


def training_dlc(config, overrides, dt_factor=1.0):
    """The training double lane change's rows at ``dt_factor`` times the step."""
    cfg = load_config(config, list(overrides)).config
    cfg = load_config(config, list(overrides) + TRAINING_DLC
                      + [f"simulation.dt_s={cfg.simulation.dt_s * dt_factor!r}"]).config
    return run_dlc(context_from_config(cfg), cfg.procedures.dlc)[1]


def dlc_numerics(rows, fine_rows, violations) -> dict:
    """The training DLC's chatter and half-step changes (RMSE and largest side slip, relative [%];
    the outcome), the violations appended."""
    chatter = _finite_max([r.get("chatter_afs_share") for r in rows]
                          + [r.get("chatter_yaw_moment_share") for r in rows])
    change = 0.0
    for a, b in zip(rows, fine_rows):
        if a["outcome"] != b["outcome"]:
            change = math.inf
            continue
        for key in ("rmse_yaw_rate_deg_s", "max_abs_side_slip_deg"):
            change = max(change, 100 * abs(b[key] / a[key] - 1))
    if chatter >= CHATTER_LIMIT:
        violations.append(f"DLC: chatter {chatter:.3f}")
    if change >= MAX_PEAK_CHANGE_PCT:
        violations.append(f"DLC: dt/2 change {change:.2f} %")
    return {"dlc_chatter": chatter, "dlc_change_pct": change}


def _numerics(config, overrides, a_deg, rows, tag, violations) -> dict:
    """The half-step changes of a series (the violations appended, prefixed by ``tag``)."""
    changes = step_changes(rows, series(config, overrides, a_deg, 0.5)[0])
    if changes["peak_pct"] >= MAX_PEAK_CHANGE_PCT:
        violations.append(f"{tag}dt/2 peak {changes['peak_pct']:.2f} %")
    if changes["ratio_pct_points"] >= MAX_RATIO_CHANGE_PCT_POINTS:
        violations.append(f"{tag}dt/2 ratio {changes['ratio_pct_points']:.3f} pt")
    if changes["displacement_m"] >= MAX_DISPLACEMENT_CHANGE_M:
        violations.append(f"{tag}dt/2 displacement {1000 * changes['displacement_m']:.1f} mm")
    return changes


def evaluate(config, overrides, max_window):
    """Everything one trial is judged by; the half-step series only for a trial feasible at the step."""
    a_deg = steering_amplitude(config, overrides)
    if a_deg is None:
        return {"a_deg": None, "violations": ["A not reached"]}
    rows, response = series(config, overrides, a_deg)
    m = {"a_deg": a_deg, **measures(rows, response)}
    violations = []
    if not m["passed"]:
        violations.append("a run fails S5.2")
    if m["window"] > max_window:
        violations.append(f"window ratio {m['window']:.3f}")
    if m["chatter"] >= CHATTER_LIMIT:
        violations.append(f"chatter {m['chatter']:.3f}")
    dyc_overrides = list(overrides) + DYC_ONLY
    if not violations:
        dyc_rows, dyc_response = series(config, dyc_overrides, a_deg)
        m["dyc_only_chatter"] = measures(dyc_rows, dyc_response)["chatter"]
        if m["dyc_only_chatter"] >= CHATTER_LIMIT:
            violations.append(f"DYC only: chatter {m['dyc_only_chatter']:.3f}")
    if not violations:
        m.update(_numerics(config, overrides, a_deg, rows, "", violations))
    if not violations:
        m.update({f"dyc_only_{k}": v for k, v in _numerics(config, dyc_overrides, a_deg, dyc_rows, "DYC only: ",
                                                           violations).items()})
    if not violations:
        m.update(dlc_numerics(training_dlc(config, overrides), training_dlc(config, overrides, 0.5), violations))
    m["violations"] = violations
    return m


def constraint_values(m: dict, max_window: float) -> list:
    """The trial's requirements as optuna's constraints (<= 0 met): each one's excess over its limit,
    relative to the limit, so the sampler learns how far a trial is from feasible. A requirement not
    evaluated (an earlier one failed) counts as unmet by one."""
    if m.get("a_deg") is None:
        return [1.0] * 7
    unknown = 1.0

    def excess(key, limit):
        return (m[key] - limit) / limit if key in m else unknown

    return [0.0 if m["passed"] else 1.0, (m["window"] - max_window) / max_window,
            max(excess("chatter", CHATTER_LIMIT), excess("dyc_only_chatter", CHATTER_LIMIT)),
            max(excess("peak_pct", MAX_PEAK_CHANGE_PCT), excess("dyc_only_peak_pct", MAX_PEAK_CHANGE_PCT)),
            max(excess("ratio_pct_points", MAX_RATIO_CHANGE_PCT_POINTS),
                excess("dyc_only_ratio_pct_points", MAX_RATIO_CHANGE_PCT_POINTS)),
            max(excess("displacement_m", MAX_DISPLACEMENT_CHANGE_M),
                excess("dyc_only_displacement_m", MAX_DISPLACEMENT_CHANGE_M)),
            max(excess("dlc_chatter", CHATTER_LIMIT), excess("dlc_change_pct", MAX_PEAK_CHANGE_PCT))]


def regularisation_measure(candidate: dict) -> float:
    """How much a candidate smooths the laws, in [0, 1]: the mean over the :data:`REGULARISATION`
    keys it sets of its position in the key's range on the key's scale (0 at the low end)."""
    parts = []
    for key, (low, high, scale, *_) in REGULARISATION.items():
        if key in candidate:
            v = candidate[key]
            parts.append(math.log(v / low) / math.log(high / low) if scale == "log" else (v - low) / (high - low))
    return float(np.mean(parts)) if parts else 0.0


def _short(value):
    """A trial's value as printed: three significant digits."""
    return value if isinstance(value, str) else float(f"{value:.3g}")


def _line(m) -> str:
    if m.get("a_deg") is None:
        return "A not reached"
    return (f"A={m['a_deg']:.2f} pass={m['passed']} window={m['window']:.3f} first={m['first_peak']:.3f} "
            f"chatter={m['chatter']:.3f} ({m['chatter_run'][-6:]}) effort={m['effort']:.2f}"
            + (f" dt/2: peak {m['peak_pct']:.2f}% ratio {m['ratio_pct_points']:.3f}pt disp "
               f"{1000 * m['displacement_m']:.1f}mm" if "peak_pct" in m else ""))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(REPO / "configs" / "fmvss126.yaml"))
    parser.add_argument("--space", choices=sorted(SPACES), default="production")
    parser.add_argument("--trials", type=int, default=150)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--max-window-ratio", type=float, default=1.05)
    parser.add_argument("--objective", choices=("performance", "least-regularisation"), default="performance")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="an override applied to every trial (e.g. the starting setting's keys)")
    parser.add_argument("--score-only", action="store_true", help="score the config as it is and stop")
    args = parser.parse_args(argv)
    np.seterr(all="ignore")
    base = evaluate(args.config, args.set, args.max_window_ratio)
    print(f"{Path(args.config).name} as it is: {_line(base)}; violates: {', '.join(base['violations']) or 'nothing'}",
          flush=True)
    if args.score_only:
        return base
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    effort0 = base.get("effort") or 1.0
    space = SPACES[args.space]

    def objective(trial):
        cand = suggest(trial, space)
        m = evaluate(args.config, list(args.set) + [_override(*kv) for kv in cand.items()], args.max_window_ratio)
        trial.set_user_attr("measures", {k: v for k, v in m.items() if k != "violations"})
        trial.set_user_attr("violations", m["violations"])
        # optuna's constraints: <= 0 is satisfied; one value per requirement, its relative excess.
        trial.set_user_attr("constraints", constraint_values(m, args.max_window_ratio))
        print(f"{trial.number:3d} {_line(m)}; violates: {', '.join(m['violations']) or 'nothing'}; "
              + " ".join(f"{k.split('.')[-1]}={_short(v)}" for k, v in cand.items()), flush=True)
        if m.get("a_deg") is None:
            return 10.0
        if args.objective == "least-regularisation":
            return regularisation_measure(cand)
        return m["window"] + EFFORT_WEIGHT * m["effort"] / effort0

    sampler = optuna.samplers.TPESampler(seed=args.seed, constraints_func=lambda t: t.user_attrs["constraints"])
    warnings.filterwarnings("ignore", message=".*constraints_func.*", category=FutureWarning)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    study.optimize(objective, n_trials=args.trials)
    feasible = [t for t in study.trials if not t.user_attrs.get("violations", ["not run"])]
    if not feasible:
        print("\nno feasible trial")
        return None
    best = min(feasible, key=lambda t: t.value)
    print(f"\nbest: trial {best.number} (seed {args.seed}, {args.trials} trials, space {args.space}), "
          f"J = {best.value:.4f}")
    print(f"  {_line(best.user_attrs['measures'])}")
    for key, value in best.params.items():
        print(f"  {key} = {_short(value)}")
    return best.params


if __name__ == "__main__":
    main()
