"""Track logs of a "real car" the bench makes itself: a perturbed plant, recorded as a logger would.

Two halves, used by the tests and the docs alike:

* :class:`Logger` and :func:`logger_frame`: true signals (SI, ISO 8855, on a fine time base)
  written the way a test-track data logger records them: its own rate and clock (time in ms,
  not starting at 0), sensor offsets and white noise per channel, a body-fixed accelerometer
  (``ay cos(roll) + g sin(roll)``), jittered sample instants, dropouts (samples missing), and
  channels in whatever unit the logger writes (deg, deg/s, g, km/h, m); :func:`mapping_for` is
  the mapping that reads the columns back. Any source of true signals will do: the bench's own
  simulation, or a closed-form run.
* :func:`simulate_track_set` / :func:`write_track_set`: the "real car" of ``validate-model``: the
  configured plant with parameters the model does not know exactly (:class:`Perturbation`:
  mass, yaw inertia, the axles' cornering stiffness, ...), driven through the regulation's
  manoeuvres as a track does it (SIS ramps at 13.5 deg/s with the speed held, SwD coasting from
  80 km/h, each run at its own entry speed within the regulation's tolerance, several runs per
  manoeuvre and direction), recorded by a :class:`Logger`.

Command line (the sets of docs/validate_model.md)::

    python -m ivdc_bench.measured.synthetic OUT_DIR [--config configs/fmvss126.yaml]
        [--rear-cornering-stiffness 0.8] [--runs 3] [--seed 19365] [--rate-hz 200]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional

import numpy as np
import pandas as pd

from ..units import DEG, KPH, G

#: The channels a logger writes, in the order of its columns (a mapping channel name each).
LOGGED = ("handwheel", "yaw_rate", "lateral_acceleration", "roll", "speed", "lateral_position", "side_slip")
#: The column name of each channel (bracketed units are appended).
COLUMNS = {"handwheel": "SWA", "yaw_rate": "YawRate", "lateral_acceleration": "AccY", "roll": "Roll",
           "speed": "Speed", "lateral_position": "PosY", "side_slip": "Beta"}
#: SI value -> logged unit: the multiplier, per unit a logger writes.
_FROM_SI = {"deg": 1.0 / DEG, "rad": 1.0, "deg/s": 1.0 / DEG, "rad/s": 1.0, "g": 1.0 / G, "m/s^2": 1.0,
            "km/h": 1.0 / KPH, "m/s": 1.0, "m": 1.0}
#: The unit each channel is logged in by default.
DEFAULT_UNITS = {"handwheel": "deg", "yaw_rate": "deg/s", "lateral_acceleration": "g", "roll": "deg",
                 "speed": "km/h", "lateral_position": "m", "side_slip": "deg"}
#: Sensor offsets (SI) of a typical instrumented car: a handwheel sensor's zero, the gyro's and
#: accelerometer's bias, the roll sensor's and the optical side-slip sensor's mounting.
DEFAULT_OFFSETS = {"handwheel": 1.0 * DEG, "yaw_rate": 0.3 * DEG, "lateral_acceleration": 0.01 * G,
                   "roll": 0.2 * DEG, "side_slip": 0.2 * DEG}
#: White noise, 1 sigma (SI): a robot's angle encoder, a MEMS gyro and accelerometer, an RTK GPS.
DEFAULT_NOISE = {"handwheel": 0.1 * DEG, "yaw_rate": 0.1 * DEG, "lateral_acceleration": 0.005 * G,
                 "roll": 0.03 * DEG, "speed": 0.05 * KPH, "lateral_position": 0.01, "side_slip": 0.1 * DEG}


@dataclass(frozen=True)
class Logger:
    """How a data logger records a run. SI inside, except the written units (``units``).

    ``rate_hz`` nominal sampling rate; ``clock_s`` the logger's clock at the first sample (time is
    written in ``time_unit``, ms or s); ``offsets`` / ``noise`` per channel (SI; missing = none);
    ``units`` the unit each channel is written in; ``channels`` which are logged; ``jitter_pp_s``
    the peak-to-peak deviation of the sample instants from the nominal grid (uniform; the
    instants stay in order and are stamped exactly); ``dropouts`` ``(start_s, duration_s)`` spans
    without samples; ``body_fixed_ay`` the accelerometer rolls with the body (gravity leaks into
    it; the bench corrects it with the roll channel, S7.11.3); ``decimals`` written.
    """

    rate_hz: float = 200.0
    clock_s: float = 734.512
    time_unit: str = "ms"
    offsets: dict = field(default_factory=lambda: dict(DEFAULT_OFFSETS))
    noise: dict = field(default_factory=lambda: dict(DEFAULT_NOISE))
    units: dict = field(default_factory=lambda: dict(DEFAULT_UNITS))
    channels: tuple = ("handwheel", "yaw_rate", "lateral_acceleration", "roll", "speed")
    jitter_pp_s: float = 0.0
    dropouts: tuple = ()
    body_fixed_ay: bool = True
    decimals: int = 5

    def column(self, channel: str) -> str:
        return f"{COLUMNS[channel]}[{self.units[channel]}]"

    @property
    def time_column(self) -> str:
        return f"Time[{self.time_unit}]"


def sample_instants(t_end_s: float, logger: Logger, rng) -> np.ndarray:
    """The logger's sample instants [s] from 0 to ``t_end_s``: the nominal grid, jittered (sorted
    again, so the stamps stay increasing), less the dropouts' spans."""
    t = np.arange(0.0, t_end_s, 1.0 / logger.rate_hz)
    if logger.jitter_pp_s > 0.0:
        t = np.sort(np.clip(t + rng.uniform(-0.5, 0.5, t.size) * logger.jitter_pp_s, 0.0, t_end_s))
        t = t[np.concatenate([[True], np.diff(t) > 1e-9])]
    for start, duration in logger.dropouts:
        t = t[(t < start) | (t >= start + duration)]
    return t


def logger_frame(t_src, true, logger: Logger = Logger(), rng=None, t_end_s=None) -> pd.DataFrame:
    """The logged columns of one run.

    ``t_src`` (m,) the true signals' time base [s] (fine: the logger samples it by linear
    interpolation); ``true`` channel -> (m,) true values, SI, ISO 8855 (``lateral_acceleration``
    the CG's horizontal acceleration; the body-fixed reading is made here from ``roll``). Every
    channel of ``logger.channels`` that ``true`` has is written: true value + offset + noise, in
    the logger's unit. ``rng``: a numpy Generator (default seed 0).
    """
    rng = np.random.default_rng(0) if rng is None else rng
    t_src = np.asarray(t_src, dtype=float)
    t = sample_instants(float(t_src[-1] if t_end_s is None else t_end_s), logger, rng)
    at = {ch: np.interp(t, t_src, np.asarray(x, dtype=float)) for ch, x in true.items()}
    if logger.body_fixed_ay and "roll" in at:
        phi = at["roll"]
        at["lateral_acceleration"] = at["lateral_acceleration"] * np.cos(phi) + G * np.sin(phi)
    scale = 1e3 if logger.time_unit == "ms" else 1.0
    cols = {logger.time_column: np.round((logger.clock_s + t) * scale, 3 if scale == 1e3 else 6)}
    for ch in logger.channels:
        if ch not in at:
            continue
        x = at[ch] + logger.offsets.get(ch, 0.0) + logger.noise.get(ch, 0.0) * rng.standard_normal(t.size)
        cols[logger.column(ch)] = np.round(x * _FROM_SI[logger.units[ch]], logger.decimals)
    return pd.DataFrame(cols)


def mapping_for(logger: Logger, **top) -> dict:
    """The mapping (a dict for :func:`~ivdc_bench.measured.mapping.mapping_from_dict`, or YAML)
    that reads :func:`logger_frame`'s columns; ``top`` adds top-level keys (name, runs, ...)."""
    channels = {"time": {"column": logger.time_column, "unit": logger.time_unit}}
    for ch in LOGGED:
        if ch in logger.channels:
            channels[ch] = {"column": logger.column(ch), "unit": logger.units[ch]}
    return {**top, "channels": channels}


# --- the "real car": a perturbed plant driven through the manoeuvres ---------------------------
@dataclass(frozen=True)
class Perturbation:
    """What the real car has that the model does not know exactly: factors on the plant's
    parameters (1 = as configured). ``mass`` scales the total and the sprung mass (and the yaw
    and roll inertias with them), ``yaw_inertia`` the yaw inertia once more, ``front_cornering`` /
    ``rear_cornering`` the axles' cornering stiffness, ``cg_shift_m`` moves the CG rearwards
    (l_f longer, l_r shorter), ``roll_stiffness`` the total roll stiffness."""

    mass: float = 1.0
    yaw_inertia: float = 1.0
    front_cornering: float = 1.0
    rear_cornering: float = 1.0
    cg_shift_m: float = 0.0
    roll_stiffness: float = 1.0

    def apply(self, p):
        """The :class:`~ivdc_bench.plant.vehicle.VehicleParams` ``p`` so perturbed."""
        return p._replace(
            mass_kg=p.mass_kg * self.mass, sprung_mass_kg=p.sprung_mass_kg * self.mass,
            yaw_inertia_kgm2=p.yaw_inertia_kgm2 * self.mass * self.yaw_inertia,
            roll_inertia_kgm2=p.roll_inertia_kgm2 * self.mass,
            cornering_stiffness_scale_front=p.cornering_stiffness_scale_front * self.front_cornering,
            cornering_stiffness_scale_rear=p.cornering_stiffness_scale_rear * self.rear_cornering,
            lf_m=p.lf_m + self.cg_shift_m, lr_m=p.lr_m - self.cg_shift_m,
            roll_stiffness_nm_per_rad=p.roll_stiffness_nm_per_rad * self.roll_stiffness)


#: A car the model describes well but not exactly (a few per cent on each parameter, the spread
#: of a production car's measured parameters): the nominal model should validate against it.
CLOSE_CAR = Perturbation(mass=1.02, yaw_inertia=1.03, front_cornering=0.97, rear_cornering=1.03, cg_shift_m=0.01,
                         roll_stiffness=0.95)
#: The same car on rear tires 20 % softer in cornering: the model should be rejected.
SOFT_REAR_CAR = replace(CLOSE_CAR, rear_cornering=0.8 * CLOSE_CAR.rear_cornering)

#: SwD amplitudes of a validation set, in units of A, and fixed ones [deg]: seven manoeuvres.
VALIDATION_SWD_FACTORS = (2.0, 3.0, 4.0, 5.0, 6.0, 6.5)
VALIDATION_SWD_FIXED_DEG = (270.0,)
#: Straight driving before the steer [s], and recorded time after COS / after the SIS ramp [s].
SETTLE_S = 2.0
SWD_POST_STEER_S = 2.5
SIS_RAMP_S = 5.0
#: Run-to-run spread of the entry speed [km/h] (uniform, within the regulation's 80 +/- 2 km/h).
SPEED_SPREAD_KPH = 1.0


@dataclass(frozen=True)
class TrackRun:
    """One simulated track run: its file stem, kind, direction (+1 ccw), commanded amplitude [rad]
    (None: SIS), entry speed [m/s], and the true signals (``t_s``, channel -> SI array)."""

    stem: str
    kind: str
    direction: int
    amplitude_rad: Optional[float]
    speed_mps: float
    t_s: np.ndarray
    true: dict


def _true_signals(run) -> dict:
    return {"handwheel": run["handwheel_rad"], "yaw_rate": run["yaw_rate_rad_s"],
            "lateral_acceleration": run["ay_mps2"], "roll": run["roll_rad"], "speed": run["vx_mps"],
            "lateral_position": run["y_m"], "side_slip": run["side_slip_rad"]}


def simulate_track_set(config="configs/fmvss126.yaml", perturbation: Perturbation = CLOSE_CAR, runs_per_direction=3,
                       swd_factors=VALIDATION_SWD_FACTORS, swd_fixed_deg=VALIDATION_SWD_FIXED_DEG, seed=19365,
                       overrides=(), output_rate_hz=1000.0, controller="on"):
    """The runs of a validation set on the perturbed plant: ``runs_per_direction`` SIS ramps each
    way (13.5 deg/s, speed held), A from them (S7.6.1, as the track lab finds it), then each SwD
    amplitude (``swd_factors`` x A and ``swd_fixed_deg``) ``runs_per_direction`` times each way,
    coasting, each run at its own entry speed (80 km/h +/- :data:`SPEED_SPREAD_KPH`).

    ``controller`` "on" (as configured) or "off". Returns ``(runs, a_deg)``: :class:`TrackRun` s,
    SIS first, and the set's A [deg].
    """
    from ..config import load_config
    from ..procedures import maneuvers
    from ..procedures.context import context_from_config, make_batch, simulate
    from ..regulation.sis_amplitude import final_sis_amplitude, sis_amplitude_regression

    rng = np.random.default_rng(seed)
    cfg = load_config(config, [f"simulation.output_rate_hz={output_rate_hz:g}", *overrides]).config
    ctx = context_from_config(cfg)
    ctx = ctx._replace(vehicle=perturbation.apply(ctx.vehicle))
    on = controller == "on"
    n = runs_per_direction
    sis_dir = np.array([+1.0] * n + [-1.0] * n)
    sis_speed = (80.0 + rng.uniform(-SPEED_SPREAD_KPH, SPEED_SPREAD_KPH, sis_dir.size)) * KPH
    sis_labels = [f"sis_{'ccw' if d > 0 else 'cw'}_{i % n + 1}" for i, d in enumerate(sis_dir)]
    sis_hw = maneuvers.Profile(maneuvers.sis_handwheel, {"direction": sis_dir}, rate_rad_s=13.5 * DEG,
                               t_start_s=SETTLE_S)
    batch, params = make_batch(ctx, sis_hw, sis_labels, speed_mps=sis_speed, hold_speed=True, mu=ctx.road_mu,
                               afs=on, dyc=on, t_end_s=SETTLE_S + SIS_RAMP_S)
    sis = simulate(ctx, batch, params)
    regs = [sis_amplitude_regression(sis.run(i)["time_s"], sis.run(i)["handwheel_rad"], sis.run(i)["ay_mps2"])
            for i in range(sis_dir.size)]
    a_deg = final_sis_amplitude(regs) / DEG
    amps_deg = [k * a_deg for k in swd_factors] + list(swd_fixed_deg)
    plan = [(d, amp, k) for amp in amps_deg for d in (+1, -1) for k in range(n)]
    amp = np.array([a for _, a, _ in plan]) * DEG
    direction = np.array([d for d, _, _ in plan], float)
    speed = (80.0 + rng.uniform(-SPEED_SPREAD_KPH, SPEED_SPREAD_KPH, len(plan))) * KPH
    labels = [f"swd_{'ccw' if d > 0 else 'cw'}_{a:.1f}_{k + 1}" for d, a, k in plan]
    swd_hw = maneuvers.Profile(maneuvers.swd_handwheel, {"amplitude_rad": amp, "direction": direction},
                               t_start_s=SETTLE_S)
    t_end = float(maneuvers.swd_cos_time(SETTLE_S)) + SWD_POST_STEER_S
    batch, params = make_batch(ctx, swd_hw, labels, speed_mps=speed, hold_speed=False, mu=ctx.road_mu,
                               afs=on, dyc=on, t_end_s=t_end)
    swd = simulate(ctx, batch, params)
    runs = []
    for i, label in enumerate(sis_labels):
        r = sis.run(i)
        runs.append(TrackRun(label, "sis", int(sis_dir[i]), None, float(sis_speed[i]), r["time_s"], _true_signals(r)))
    for i, label in enumerate(labels):
        r = swd.run(i)
        runs.append(TrackRun(label.replace(".", "p"), "swd", int(direction[i]), float(amp[i]), float(speed[i]),
                             r["time_s"], _true_signals(r)))
    return runs, a_deg


def write_track_set(out_dir, runs, logger: Logger = Logger(), seed=19365, name="Synthetic track set",
                    commanded=True, vehicle_mass_kg=None):
    """Write each :class:`TrackRun` as ``<stem>.csv`` through ``logger`` and the ``mapping.yaml``
    that reads them (with a ``runs:`` entry per SwD file giving its commanded amplitude when
    ``commanded``). Returns the paths of the logs and of the mapping."""
    import yaml

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    paths = []
    for run in runs:
        path = out / f"{run.stem}.csv"
        logger_frame(run.t_s, run.true, logger, rng).to_csv(path, index=False)
        paths.append(path)
    specs = [{"file": f"{r.stem}.csv", "kind": "swd", "direction": "ccw" if r.direction > 0 else "cw",
              "amplitude_deg": round(r.amplitude_rad / DEG, 3)} for r in runs if r.kind == "swd" and commanded]
    top = {"name": name}
    if vehicle_mass_kg is not None:
        top["vehicle_mass_kg"] = float(vehicle_mass_kg)
    mapping = mapping_for(logger, **top, **({"runs": specs} if specs else {}))
    mpath = out / "mapping.yaml"
    mpath.write_text("# Written by ivdc_bench.measured.synthetic: a perturbed plant recorded by a logger.\n"
                     + yaml.safe_dump(mapping, sort_keys=False), encoding="utf-8")
    return paths, mpath


def _perturbation_from_args(args) -> Perturbation:
    base = CLOSE_CAR if args.car == "close" else Perturbation()
    return replace(base, rear_cornering=base.rear_cornering * args.rear_cornering_stiffness)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m ivdc_bench.measured.synthetic",
                                 description="Write a validation set of track logs of a perturbed plant.")
    ap.add_argument("out", type=Path)
    ap.add_argument("--config", default="configs/fmvss126.yaml")
    ap.add_argument("--car", choices=("close", "nominal"), default="close",
                    help="close: CLOSE_CAR's few-per-cent perturbation; nominal: the configured plant")
    ap.add_argument("--rear-cornering-stiffness", type=float, default=1.0,
                    help="a further factor on the rear axle's cornering stiffness (0.8: 20 %% softer)")
    ap.add_argument("--runs", type=int, default=3, help="runs per manoeuvre and direction")
    ap.add_argument("--rate-hz", type=float, default=200.0, help="the logger's sampling rate")
    ap.add_argument("--seed", type=int, default=19365)
    args = ap.parse_args(argv)
    runs, a_deg = simulate_track_set(args.config, _perturbation_from_args(args), args.runs, seed=args.seed)
    logger = Logger(rate_hz=args.rate_hz, channels=LOGGED)
    paths, mpath = write_track_set(args.out, runs, logger, seed=args.seed)
    print(f"A = {a_deg:.1f} deg; wrote {len(paths)} logs and {mpath}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
