"""Tune the IVDC's gain set for the production AFS actuator, and print the result.

The thesis's gains (Appendix A) were tuned for its ideal steer-by-wire AFS. With a production
actuator (10 deg of road-wheel correction at 300 deg/s, ``configs/controllers/authority/
production.yaml``) they let the yaw rate overshoot the controller's own bound (eq. 4.6,
``0.85 mu g / v_x``) by 40 % after the sine-with-dwell reversal. This script searches a gain
set for that actuator on the regulation and on the intervention only; no thesis number is a
target. For each candidate it runs the whole FMVSS 126 sine-with-dwell series of the default
config (counter-clockwise; the two series mirror each other) at the config's step and at half
of it, A measured first by the config's slowly increasing steer with the candidate on (as
the regulation does), and scores it:

* constraints: every run passes S5.2 (both ratios, the responsiveness), and halving the step
  changes no run's peak yaw rate, ratios (percentage points) or lateral displacement by more
  than 1 % (a controller whose verdict depends on the numerics is not robust);
* objective, smaller is better: the worst peak yaw rate over the eq. 4.6 bound (at the speed
  of the peak) plus 0.05 times the intervention over the series, the AFS angle time [rad s]
  plus the brake torque time of the four wheels [kN m s].

The search is a seeded random search (log-uniform over each gain's range) with the candidates
printed as they are scored; the best goes into ``configs/controllers/gains/production.yaml``
by hand, with the command and the seed that found it.

    python scripts/tune_production_gains.py [--samples 48] [--seed 7]
    python scripts/tune_production_gains.py --score-only [--config configs/fmvss126.yaml]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from ivdc_bench.config import load_config  # noqa: E402
from ivdc_bench.procedures.context import context_from_config  # noqa: E402
from ivdc_bench.procedures.sis import run_sis  # noqa: E402
from ivdc_bench.procedures.swd import run_swd  # noqa: E402
from ivdc_bench.units import DEG, G  # noqa: E402

#: The searched keys and their ranges (log-uniform unless a list of choices).
SPACE = {
    "controller.gains.afs_yaw.alpha": (0.5, 6.0),
    "controller.gains.afs_yaw.beta": (0.002, 0.05),
    "controller.gains.afs_yaw.k1": (1e-4, 1e-2),
    "controller.gains.afs_yaw.k2": (0.3, 5.0),
    "controller.gains.dyc_side_slip.k1": (0.3, 5.0),
    "controller.gains.dyc_side_slip.k2": (0.3, 3.0),
    "controller.dyc.yaw_rate_threshold_deg_s": (2.0, 5.0),
    "controller.yaw_rate_target_filter_s": [0.0, 0.01, 0.02, 0.03, 0.05],
    "controller.afs.engagement_ramp_deg_s": [0.0, 0.5, 1.0, 1.5],
    "controller.target_side_slip": ["steady_state", "zero"],
}
#: Largest change of a verdict quantity when the step is halved [%] (percentage points for ratios).
MAX_DT_CHANGE_PCT = 1.0
EFFORT_WEIGHT = 0.05


def _override(key, value):
    return f"{key}={value}" if isinstance(value, str) else f"{key}={float(value)!r}"


def sample(rng):
    """One candidate: {key: value} drawn from :data:`SPACE`."""
    out = {}
    for key, space in SPACE.items():
        if isinstance(space, list):
            out[key] = space[int(rng.integers(len(space)))]
        else:
            out[key] = float(np.exp(rng.uniform(np.log(space[0]), np.log(space[1]))))
    return out


def steering_amplitude(config, overrides):
    """A [deg] by the config's SIS (the regulation's: controller on), or None if not reached."""
    cfg = load_config(config, list(overrides) + ["procedures.dlc.enabled=false"]).config
    return run_sis(context_from_config(cfg), cfg.procedures.sis)[2]["a_deg"]


def series(config, overrides, a_deg, dt_s=None):
    """The controlled counter-clockwise series: (rows, response, mu, dt_s)."""
    extra = ["procedures.sis.enabled=false", "procedures.dlc.enabled=false", "procedures.swd.vehicles=[controlled]",
             "procedures.swd.directions=[ccw]"]
    if dt_s is not None:
        extra.append(f"simulation.dt_s={dt_s!r}")
    cfg = load_config(config, list(overrides) + extra).config
    ctx = context_from_config(cfg)
    response, rows, _ = run_swd(ctx, cfg.procedures.swd, a_deg, cfg.simulation.spin_heading_deg)
    return rows, response, cfg.road.mu, cfg.simulation.dt_s


def measures(rows, response, mu):
    """Per series: all passed, worst peak over the eq. 4.6 bound, brake torque time, AFS angle time."""
    worst, brake, afs = 0.0, 0.0, 0.0
    for i, row in enumerate(rows):
        run = response.run(i)
        t = run["time_s"]
        v_peak = float(np.interp(row["t_peak_s"], t, run["vx_mps"]))
        bound_deg_s = 0.85 * mu * G / v_peak / DEG
        worst = max(worst, abs(row["peak_yaw_rate_deg_s"]) / bound_deg_s)
        dt = t[1] - t[0]
        brake += float(np.nansum([np.nansum(run[f"brake_{w}_nm"]) for w in ("lf", "rf", "lr", "rr")]) * dt)
        afs += float(np.nansum(np.abs(run["afs_correction_rad"])) * dt)
    passed = all(bool(row["passed"]) for row in rows)
    return passed, worst, brake, afs


def dt_change_pct(coarse, fine):
    """Largest change of peak, ratios [pp] and displacement between two series' rows [%]."""
    worst = 0.0
    for a, b in zip(coarse, fine):
        if a["outcome"] != b["outcome"]:
            continue
        worst = max(worst, 100 * abs(a["peak_yaw_rate_deg_s"] / b["peak_yaw_rate_deg_s"] - 1),
                    abs(a["ratio_1_pct"] - b["ratio_1_pct"]), abs(a["ratio_175_pct"] - b["ratio_175_pct"]))
        if a["displacement_m"] and b["displacement_m"]:
            worst = max(worst, 100 * abs(a["displacement_m"] / b["displacement_m"] - 1))
    return worst


def score(config, overrides):
    """(objective, passed, worst peak/bound, dt change %, effort, (brake, afs), A) of one candidate."""
    a_deg = steering_amplitude(config, overrides)
    if a_deg is None:
        return np.inf, False, np.nan, np.nan, np.nan, (np.nan, np.nan), None
    rows, response, mu, dt = series(config, overrides, a_deg)
    passed, worst, brake, afs = measures(rows, response, mu)
    fine_rows, *_ = series(config, overrides, a_deg, dt_s=dt / 2)
    change = dt_change_pct(rows, fine_rows)
    effort = afs + brake / 1000.0
    ok = passed and change <= MAX_DT_CHANGE_PCT
    objective = worst + EFFORT_WEIGHT * effort if ok else np.inf
    return objective, passed, worst, change, effort, (brake, afs), a_deg


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(REPO / "configs" / "fmvss126.yaml"))
    parser.add_argument("--samples", type=int, default=48)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--score-only", action="store_true",
                        help="score the config as it is (its A, every run passed, worst peak over the eq. 4.6 "
                             "bound, the largest change at half the step, the intervention) and stop")
    args = parser.parse_args(argv)
    np.seterr(all="ignore")
    if args.score_only:
        objective, passed, worst, change, effort, _, a_deg = score(args.config, [])
        print(f"{Path(args.config).name}: J={objective:.4f} A={a_deg:.2f} deg, every run passes: {passed}, "
              f"worst peak / eq. 4.6 bound {worst:.3f}, largest change at dt/2 {change:.2f} %, effort {effort:.2f}")
        return None
    appendix_a = [f"controller.gains={REPO / 'configs' / 'controllers' / 'gains' / 'appendix_a.yaml'}"]
    objective, passed, worst, change, effort, _, a_deg = score(args.config, appendix_a)
    print(f"Appendix A gains: J={objective:.4f} A={a_deg:.2f} pass={passed} worst={worst:.3f} dt={change:.2f}% "
          f"effort={effort:.2f}", flush=True)
    rng = np.random.default_rng(args.seed)
    results = []
    for k in range(args.samples):
        cand = sample(rng)
        objective, passed, worst, change, effort, _, a_deg = score(
            args.config, [_override(*kv) for kv in cand.items()])
        results.append((objective, k, cand))
        print(f"{k:3d} J={objective:.4f} A={a_deg or float('nan'):.2f} pass={passed} worst={worst:.3f} "
              f"dt={change:.2f}% effort={effort:.2f} "
              + " ".join(f"{key.split('.')[-1]}={v if isinstance(v, str) else round(v, 4)}" for key, v in cand.items()),
              flush=True)
    results.sort(key=lambda r: r[0])
    objective, k, best = results[0]
    print(f"\nbest: candidate {k} (seed {args.seed}), J = {objective:.4f}")
    for key, value in best.items():
        print(f"  {key} = {value if isinstance(value, str) else round(value, 4)}")
    return best


if __name__ == "__main__":
    main()
