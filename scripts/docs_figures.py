"""Regenerate docs/figures.md: every controller and validation figure the docs quote, measured.

    python scripts/docs_figures.py [--out docs/figures.md]

For each shipped controller setting (the default config, the thesis's setting and its Table 4.1
study) it runs the SIS, both SwD series of the controlled vehicle and the double lane changes at
the config's step dt and at dt/2 and dt/4, and writes:

* the convergence table: per setting and procedure, the largest change of the peak yaw rate [%],
  the ratios [percentage points] and the lateral displacement [mm] from dt to dt/2 and from dt/2
  to dt/4 (the requirement of docs/model.md: below 1 %, 0.1 point and 5 mm, the second change no
  larger than the first where the first reaches a tenth of its limit);
* the chatter: the largest share of the AFS command's and the DYC yaw moment's energy above 10 Hz
  over the runs (below 5 %);
* the default setting's first-peak and whole-window ratios to the eq. 4.6 bound per amplitude;
* the thesis's setting's 270 deg controlled row at dt/4 beside the thesis's Table 5.1 row (a
  distance, not a target);
* the held-out validation (``configs/held_out.yaml``): the FMVSS 126 variants, the thesis's double
  lane changes and the ISO 3888-2 ladders;
* the production chain's whole-window ratio with one element of the chain taken back to its ideal
  at a time;
* the thesis's discontinuous law (``sliding_law: thesis``, sgn) on every shipped setting: its
  changes at dt/2 and its chatter;
* the AFS loop's reaction at the steering reversal of the 270 deg counter-clockwise run on each chain:
  how long after the oversteer |r| - |r_des| passes 1 deg/s the AFS's counter-steer passes half its
  authority, the yaw acceleration then, and the largest oversteer.

The page says the commit and the machine load it was measured at. Nothing here is tuned.
"""

from __future__ import annotations

import argparse
import datetime
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from ivdc_bench.config import load_config  # noqa: E402
from ivdc_bench.procedures.context import context_from_config  # noqa: E402
from ivdc_bench.procedures.dlc import run_dlc  # noqa: E402
from ivdc_bench.procedures.held_out import run_held_out  # noqa: E402
from ivdc_bench.procedures.lane_change import run_lane_change  # noqa: E402
from ivdc_bench.procedures.sis import run_sis  # noqa: E402
from ivdc_bench.procedures.swd import run_swd  # noqa: E402
from ivdc_bench.thesis.values import TABLE_5_1, TABLE_5_3  # noqa: E402

#: The shipped controller settings, by the config that runs each.
SETTINGS = (("default (production chain)", "configs/fmvss126.yaml"),
            ("production, ideal chain", "configs/fmvss126_ideal_chain.yaml"),
            ("thesis", "configs/thesis_ideal.yaml"),
            ("thesis, Table 4.1 gains", "configs/studies/table_4_1_gains.yaml"))
LEVELS = (1.0, 0.5, 0.25)
#: The convergence requirement (docs/model.md): the largest change from dt to dt/2 and from dt/2 to dt/4.
LIMITS = {"peak": 1.0, "ratio": 0.1, "disp": 5.0}
#: The ordering "second change no larger than the first" is asked of a metric whose first change is at least
#: this share of its limit; below it the two changes are the check's own resolution (the peak's and the
#: displacement's interpolation between 200 Hz samples, a quantized sensor), where their order says nothing.
ORDER_FLOOR = 0.1
#: The DLC's: the verification's tolerance, the larger of 1 % and 0.01 deg/s of the yaw-rate RMSE, 1 % of
#: the largest side slip, no outcome changed.
DLC_RMSE_PCT, DLC_RMSE_ABS, DLC_BETA_PCT = 1.0, 0.01, 1.0


def _finite_max(values):
    values = [float(v) for v in values if v is not None and np.isfinite(v)]
    return max(values) if values else float("nan")


def _worst_chatter(rows) -> float:
    """The largest chatter share, AFS command or yaw moment, over ``rows``."""
    return _finite_max([r.get("chatter_afs_share") for r in rows] + [r.get("chatter_yaw_moment_share") for r in rows])


def runs_at(config: str, dt_factor: float, a_deg: float, extra=()):
    """The controlled SwD rows of both series and the DLC rows at ``dt_factor`` times the step
    (``extra``: more ``--set`` overrides)."""
    cfg = load_config(config, list(extra)).config
    cfg = load_config(config, [*extra, f"simulation.dt_s={cfg.simulation.dt_s * dt_factor!r}",
                               "procedures.swd.vehicles=[controlled]"]).config
    ctx = context_from_config(cfg)
    _, swd, _ = run_swd(ctx, cfg.procedures.swd, a_deg, cfg.simulation.spin_heading_deg)
    _, dlc = run_dlc(ctx, cfg.procedures.dlc)
    return swd, dlc


def changes(a_rows, b_rows) -> dict:
    """Largest changes between two levels' rows: peak [%], ratios [points], displacement [mm]."""
    peak = ratio = disp = 0.0
    for a, b in zip(a_rows, b_rows):
        if a.get("peak_yaw_rate_deg_s") is None or b.get("peak_yaw_rate_deg_s") is None:
            continue
        peak = max(peak, 100 * abs(b["peak_yaw_rate_deg_s"] / a["peak_yaw_rate_deg_s"] - 1))
        ratio = max(ratio, abs(a["ratio_1_pct"] - b["ratio_1_pct"]), abs(a["ratio_175_pct"] - b["ratio_175_pct"]))
        disp = max(disp, 1000 * abs(a["displacement_m"] - b["displacement_m"]))
    return {"peak": peak, "ratio": ratio, "disp": disp}


def dlc_changes(a_rows, b_rows) -> dict:
    """Largest changes of the DLC's judged metrics over the cases that act (relative [%], and the
    yaw-rate RMSE's in deg/s, with its case) and whether any outcome changed."""
    out = {"rmse": 0.0, "rmse_abs": 0.0, "rmse_case": "-", "beta": 0.0, "outcome": False}
    for a, b in zip(a_rows, b_rows):
        rel = 100 * abs(b["rmse_yaw_rate_deg_s"] / a["rmse_yaw_rate_deg_s"] - 1)
        if rel > out["rmse"]:
            out.update(rmse=rel, rmse_abs=abs(b["rmse_yaw_rate_deg_s"] - a["rmse_yaw_rate_deg_s"]), rmse_case=a["case"])
        out["beta"] = max(out["beta"], 100 * abs(b["max_abs_side_slip_deg"] / a["max_abs_side_slip_deg"] - 1))
        out["outcome"] = out["outcome"] or a["outcome"] != b["outcome"]
    return out


def out_of_order(c1: dict, c2: dict) -> list:
    """The metrics whose second change exceeds the first, each marked ``(floor)`` where the first is
    below :data:`ORDER_FLOOR` of its limit."""
    return [k if c1[k] >= ORDER_FLOOR * lim else f"{k} (floor)" for k, lim in LIMITS.items() if c2[k] > c1[k]]


def swd_meets(c1: dict, c2: dict) -> bool:
    """Both changes below :data:`LIMITS`, and the second no larger than the first for every metric whose
    first change reaches :data:`ORDER_FLOOR` of its limit."""
    return all(c1[k] < lim and c2[k] < lim and (c2[k] <= c1[k] or c1[k] < ORDER_FLOOR * lim)
               for k, lim in LIMITS.items())


def dlc_meets(d1: dict, d2: dict) -> bool:
    """Both changes within the DLC's tolerances and no outcome changed."""
    return all((d["rmse"] < DLC_RMSE_PCT or d["rmse_abs"] < DLC_RMSE_ABS) and d["beta"] < DLC_BETA_PCT
               and not d["outcome"] for d in (d1, d2))


def setting_figures(config: str) -> dict:
    cfg = load_config(config, ["procedures.dlc.enabled=false"]).config
    a_deg = run_sis(context_from_config(cfg), cfg.procedures.sis)[2]["a_deg"]
    levels = [runs_at(config, f, a_deg) for f in LEVELS]
    out = {"config": config, "a_deg": a_deg, "levels": levels, "swd": {}, "dlc": []}
    for series in ("ccw", "cw"):
        rows = [[r for r in swd if r["series"] == series] for swd, _ in levels]
        out["swd"][series] = [changes(rows[k], rows[k + 1]) for k in range(len(LEVELS) - 1)]
    out["dlc"] = [dlc_changes(levels[k][1], levels[k + 1][1]) for k in range(len(LEVELS) - 1)]
    swd0, dlc0 = levels[0]
    out["chatter_swd"] = _worst_chatter(swd0)
    out["chatter_dlc"] = _worst_chatter(dlc0)
    out["passed"] = sum(bool(r["passed"]) for r in swd0), len(swd0)
    return out


def _fmt(x, digits=3):
    return "-" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.{digits}f}"


def write_page(path: Path, figures: dict, held: dict, meta: dict):
    lines = ["# Figures the docs quote", "",
             f"Generated by `python scripts/docs_figures.py` at commit {meta['commit']} on {meta['date']} "
             f"(load average {meta['load']}). Do not edit by hand: rerun the script.", "",
             "## Convergence with the time step", "",
             "The largest change of a run's judged quantity when the step is halved (dt -> dt/2, then "
             "dt/2 -> dt/4), over every controlled run of the series (SwD) or every case (DLC). "
             "Requirement (docs/model.md): peak < 1 %, ratio < 0.1 point, displacement < 5 mm, the second "
             "change no larger than the first where the first reaches a tenth of its limit (0.1 %, 0.01 point, "
             "0.5 mm; below that the two are the check's resolution). \"second > first\" names every metric "
             "whose second change is the larger, \"(floor)\" where its first is below that tenth.", "",
             "| setting (config) | procedure | peak dt->dt/2 [%] | peak dt/2->dt/4 [%] | ratio [pt] | ratio [pt] | "
             "displacement [mm] | displacement [mm] | second > first | meets it |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, f in figures.items():
        for series in ("ccw", "cw"):
            c1, c2 = f["swd"][series]
            lines.append(f"| {name} (`{f['config']}`) | SwD {series} | {_fmt(c1['peak'])} | {_fmt(c2['peak'])} | "
                         f"{_fmt(c1['ratio'])} | {_fmt(c2['ratio'])} | {_fmt(c1['disp'], 2)} | {_fmt(c2['disp'], 2)} | "
                         f"{', '.join(out_of_order(c1, c2)) or '-'} | {'yes' if swd_meets(c1, c2) else 'no'} |")
    lines += ["", "The DLC cases (Table 5.3): the largest change of the yaw-rate RMSE (relative, and in deg/s, "
              "with its case; the verification's tolerance is the larger of 1 % and 0.01 deg/s) and of the "
              "largest side slip (within 1 %), and whether an outcome changed; a case that spins is judged up to "
              "its spin. The cases' outcomes at dt are listed.", "",
              "| setting | DLC yaw-rate RMSE dt->dt/2 | dt/2->dt/4 | max side slip dt->dt/2 [%] | dt/2->dt/4 [%] | "
              "an outcome changed | outcomes | meets it |", "|---|---|---|---|---|---|---|---|"]
    for name, f in figures.items():
        d1, d2 = f["dlc"]
        outcomes = ", ".join(f"{r['case']} {r['outcome']}" for r in f["levels"][0][1])
        lines.append(f"| {name} | {_fmt(d1['rmse'])} % ({_fmt(d1['rmse_abs'])} deg/s, {d1['rmse_case']}) | "
                     f"{_fmt(d2['rmse'])} % ({_fmt(d2['rmse_abs'])} deg/s, {d2['rmse_case']}) | {_fmt(d1['beta'])} | "
                     f"{_fmt(d2['beta'])} | {'yes' if d1['outcome'] or d2['outcome'] else 'no'} | {outcomes} | "
                     f"{'yes' if dlc_meets(d1, d2) else 'no'} |")
    lines += ["", "## Chatter", "",
              "The largest share of the AFS command's and the DYC yaw moment's spectral energy above 10 Hz over "
              "the controlled runs at dt (`ivdc_bench.procedures.metrics.chatter_share`; limit 5 %).", "",
              "| setting | A [deg] | SwD runs passed | chatter, SwD | chatter, DLC |", "|---|---|---|---|---|"]
    for name, f in figures.items():
        lines.append(f"| {name} | {f['a_deg']:.1f} | {f['passed'][0]} of {f['passed'][1]} | "
                     f"{100 * f['chatter_swd']:.1f} % | {100 * f['chatter_dlc']:.1f} % |")
    default = next(iter(figures.values()))
    lines += ["", "## The default setting's yaw rate against the eq. 4.6 bound", "",
              "Per amplitude, both series: the first peak (the regulation's) and the whole window's largest "
              "|yaw rate| from that peak to COS + 1.75 s, over the controller's bound 0.85 mu g / v_x at that "
              "instant (`SwdRow.first_peak_ratio_to_bound`, `window_ratio_to_bound`; the production search's "
              "requirement: whole window <= 1.05).", "",
              "| amplitude [deg] | first peak ccw | whole window ccw | first peak cw | whole window cw |",
              "|---|---|---|---|---|"]
    swd0 = default["levels"][0][0]
    by = {(r["series"], round(r["amplitude_deg"], 6)): r for r in swd0}
    for amp in sorted({round(r["amplitude_deg"], 6) for r in swd0}):
        ccw, cw = by.get(("ccw", amp), {}), by.get(("cw", amp), {})
        lines.append(f"| {amp:.1f} | {_fmt(ccw.get('first_peak_ratio_to_bound'))} | "
                     f"{_fmt(ccw.get('window_ratio_to_bound'))} | {_fmt(cw.get('first_peak_ratio_to_bound'))} | "
                     f"{_fmt(cw.get('window_ratio_to_bound'))} |")
    thesis = figures.get("thesis")
    if thesis is not None:
        fine = thesis["levels"][-1][0]
        top = max((r for r in fine if r["series"] == "ccw"), key=lambda r: r["amplitude_deg"])
        t = TABLE_5_1[3]
        lines += ["", "## The thesis's setting at 270 deg, beside Table 5.1", "",
                  "The thesis's setting's counter-clockwise top-amplitude row at dt/4 beside the thesis's "
                  "controlled 270 deg row: a distance reported, not a target (our plant is not CarSim's car).",
                  "", "| | peak yaw rate [deg/s] | ratio COS+1.00 [%] | ratio COS+1.75 [%] | Y(BOS+1.07) [m] |",
                  "|---|---|---|---|---|",
                  f"| ours, {top['amplitude_deg']:.1f} deg, dt/4 | {top['peak_yaw_rate_deg_s']:.2f} | "
                  f"{top['ratio_1_pct']:.2f} | {top['ratio_175_pct']:.2f} | {top['displacement_m']:.3f} |",
                  f"| thesis, 270 deg | {t['peak_yaw_rate_deg_s']:.2f} | {t['ratio_1_pct']:.2f} | "
                  f"{t['ratio_175_pct']:.2f} | {t['displacement_m']:.3f} |",
                  f"| distance | {100 * (top['peak_yaw_rate_deg_s'] / t['peak_yaw_rate_deg_s'] - 1):+.1f} % | | | "
                  f"{100 * (top['displacement_m'] / t['displacement_m'] - 1):+.1f} % |"]
    lines += ["", "## Held-out validation (`configs/held_out.yaml`)", "",
              "The default setting where no tuning ran (its training set, from its `tuning` record: "
              + "; ".join(held["training_set"]) + ").", "",
              "| variant | A [deg] | runs passed | max ratio COS+1.00 [%] | max ratio COS+1.75 [%] | "
              "min Y [m] | max whole-window ratio | max chatter |", "|---|---|---|---|---|---|---|---|"]
    for r in held["variants"]:
        lines.append(f"| {r['variant']} | {r['a_deg']:.1f} | {r['runs_passed']} of {r['runs']} | "
                     f"{r['max_ratio_1_pct']:.2f} | {r['max_ratio_175_pct']:.2f} | {_fmt(r['min_displacement_m'])} | "
                     f"{r['max_window_ratio_to_bound']:.3f} | {100 * r['max_chatter_share']:.1f} % |")
    t53 = {r["case"]: r for r in TABLE_5_3}
    lines += ["", "| DLC case (Table 5.3, 600 deg, 120 km/h, mu 0.85) | outcome | yaw-rate RMSE [deg/s] | "
              "thesis [deg/s] | acceptance |", "|---|---|---|---|---|"]
    for r in held["dlc"]:
        accept = {"afs": "< 2.5, no spin", "afs_dyc": "< 2.5"}.get(r["case"], "")
        lines.append(f"| {r['case']} | {r['outcome']} | {r['rmse_yaw_rate_deg_s']:.2f} | "
                     f"{t53[r['case']]['rmse_yaw_rate_deg_s']:.2f} | {accept} |")
    lines += ["", "| ISO 3888-2 case | road mu | highest entry speed passed [km/h] |", "|---|---|---|"]
    for r in held["lane_change"]:
        lines.append(f"| {r['case']} | {r['mu']:g} | {_fmt(r['highest_passed_kph'], 0)} |")
    a_default = next(iter(figures.values()))["a_deg"]
    lines += ["", "## The production chain's whole window, element by element", "",
              "The counter-clockwise controlled series of the default config at its A "
              f"({a_default:.1f} deg), one element of the production hardware chain taken back to its ideal "
              "at a time (docs/tuning.md, \"Why no search reaches the 1.05 bound on this chain\"): the worst "
              "whole-window ratio to the eq. 4.6 bound and the worst chatter share.", "",
              "| controller setting | chain | whole-window ratio | chatter |", "|---|---|---|---|"]
    for setting, change, ratio, chat in held["attribution"]:
        lines.append(f"| {setting} | {change} | {ratio:.3f} | {100 * chat:.1f} % |")
    lines += ["", "## The AFS loop's reaction at the reversal", "",
              "The 270 deg counter-clockwise controlled run of each chain (the default config's A, recorded at "
              f"1 kHz): from the instant the oversteer |r| - |r_des| passes {LAG_ERROR_DEG_S:g} deg/s (while the yaw "
              "rate has the lobe's sign) to the instant "
              "the AFS's counter-steer passes half its authority, the yaw acceleration at the first instant, and "
              "the largest oversteer in the lobe (docs/tuning.md, \"Why no search reaches the "
              "1.05 bound on this chain\"). A dash: the error never passed the threshold, or the AFS never "
              "passed half its authority after it.", "",
              "| controller setting | chain | lobe | reaction [ms] | yaw acceleration [deg/s^2] | "
              "largest oversteer [deg/s] | whole-window ratio |", "|---|---|---|---|---|---|---|"]
    for row in held["loop_lag"]:
        for name, lag_ms, acc, worst in row["lobes"]:
            lines.append(f"| {row['setting']} | {row['chain']} | {name} | {_fmt(lag_ms, 0)} | {_fmt(acc, 0)} | "
                         f"{worst:.1f} | {row['window_ratio']:.3f} |")
    lines += ["", "## The thesis's discontinuous law", "",
              "Each shipped setting with `controller.sliding_law=thesis` and `controller.sign_function=sgn` "
              "(docs/model.md): the largest change from dt to dt/2 over both SwD series and the DLC cases, and "
              "the chatter at dt.", "",
              "| setting | peak [%] | ratio [pt] | displacement [mm] | DLC RMSE [%] | chatter, SwD | chatter, DLC |",
              "|---|---|---|---|---|---|---|"]
    for name, f in held["thesis_law"].items():
        lines.append(f"| {name} | {_fmt(f['swd']['peak'])} | {_fmt(f['swd']['ratio'])} | {_fmt(f['swd']['disp'], 2)} | "
                     f"{_fmt(f['dlc']['rmse'])} | {100 * f['chatter_swd']:.1f} % | {100 * f['chatter_dlc']:.1f} % |")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


#: The thesis's discontinuous law with the sgn substitute (docs/model.md, "sliding_law: thesis").
THESIS_LAW = ("controller.sliding_law=thesis", "controller.sign_function=sgn")


def thesis_law_figures(figures: dict) -> dict:
    """Per shipped setting, with :data:`THESIS_LAW`: the dt -> dt/2 changes of both SwD series and the
    DLC (at the setting's own A) and the chatter at dt."""
    out = {}
    for name, config in SETTINGS:
        levels = [runs_at(config, f, figures[name]["a_deg"], THESIS_LAW) for f in LEVELS[:2]]
        swd0, dlc0 = levels[0]
        out[name] = {"swd": changes(levels[0][0], levels[1][0]), "dlc": dlc_changes(levels[0][1], levels[1][1]),
                     "chatter_swd": _worst_chatter(swd0),
                     "chatter_dlc": _worst_chatter(dlc0)}
    return out


#: The production chain's elements taken back to ideal one at a time: (controller setting, what changes,
#: the overrides). The counter-clockwise series at the default setting's A.
_RELAX_OFF = ("vehicle.tire.relaxation_length_lateral_m=null", "vehicle.tire.relaxation_length_longitudinal_m=null")
_NO_LATENCY = tuple(f"controller.hardware.ecu.latency_periods.{s}=0"
                    for s in ("handwheel", "yaw_rate", "lateral_acceleration", "longitudinal_acceleration"))
_IDEAL_SETTING = ("controller=configs/controllers/ivdc.yaml",)
ATTRIBUTION = (
    ("the ideal chain's (`ivdc.yaml`)", "the production chain", _IDEAL_SETTING),
    ("the ideal chain's", "the ECU told the road's mu", _IDEAL_SETTING + ("controller.hardware.estimation.mu=road",)),
    ("the ideal chain's", "no tire relaxation", _IDEAL_SETTING + _RELAX_OFF),
    ("the ideal chain's", "a 1 ms ECU", _IDEAL_SETTING + ("controller.hardware.ecu.period_s=0.001",)),
    ("the ideal chain's", "no bus latency", _IDEAL_SETTING + _NO_LATENCY),
    ("the ideal chain's", "no hydraulics, no ABS",
     _IDEAL_SETTING + ("controller.hardware.abs=null", "controller.hardware.brake_hydraulics=null")),
    ("the ideal chain's", "no AFS motor", _IDEAL_SETTING + ("controller.hardware.steering_actuator=null",)),
    ("the ideal chain's", "the whole chain ideal, the tires relaxing",
     _IDEAL_SETTING + ("controller.hardware=configs/hardware/ideal.yaml",)),
    ("the ideal chain's", "the whole chain ideal, no relaxation",
     _IDEAL_SETTING + ("controller.hardware=configs/hardware/ideal.yaml",) + _RELAX_OFF),
    ("the default (`ivdc_production_chain.yaml`)", "the production chain", ()),
    ("the default", "the whole chain ideal, the tires relaxing", ("controller.hardware=configs/hardware/ideal.yaml",)),
)


def attribution_figures(a_deg: float) -> list:
    """``(setting, change, worst whole-window ratio, worst chatter)`` of :data:`ATTRIBUTION` on the default
    config's counter-clockwise controlled series at ``a_deg``."""
    rows = []
    for setting, change, extra in ATTRIBUTION:
        cfg = load_config("configs/fmvss126.yaml", [*extra, "procedures.swd.vehicles=[controlled]",
                                                    "procedures.swd.directions=[ccw]"]).config
        _, swd, _ = run_swd(context_from_config(cfg), cfg.procedures.swd, a_deg, cfg.simulation.spin_heading_deg)
        rows.append((setting, change, _finite_max(r.get("window_ratio_to_bound") for r in swd),
                     _worst_chatter(swd)))
    return rows


#: The loop-lag rows: (controller setting, chain, config, overrides).
LOOP_LAG = (
    ("the default", "the production chain", "configs/fmvss126.yaml", ()),
    ("the ideal chain's", "the production chain", "configs/fmvss126.yaml", _IDEAL_SETTING),
    ("the ideal chain's", "the ideal chain", "configs/fmvss126_ideal_chain.yaml", ()),
)
#: The oversteer ``|r| - |r_des|`` [deg/s] past which the loop is asked to react, and the lobes: their
#: windows from the start of the steer [s] and the sign of their yaw rate (counter-clockwise: left first).
#: A lobe's oversteer counts while the yaw rate has the lobe's sign: near a zero crossing ``|r_des|`` leads
#: ``|r|`` down, an "oversteer" of the old lobe that no law is asked to stop.
LAG_ERROR_DEG_S = 1.0
LAG_LOBES = (("first lobe", 0.0, 0.6, 1.0), ("the reversal", 0.6, 1.3, -1.0))


def loop_lag_figures(a_deg: float, amplitude_deg: float = 270.0) -> list:
    """Per :data:`LOOP_LAG` row: the whole-window ratio of the ``amplitude_deg`` counter-clockwise
    controlled run, and per lobe (:data:`LAG_LOBES`, while the yaw rate has the lobe's sign) the time
    from the oversteer ``|r| - |r_des|`` passing :data:`LAG_ERROR_DEG_S` to the AFS's counter-steer
    (against the yaw rate's sign) passing half its authority [ms] (None where either never happens),
    the yaw acceleration's magnitude at the first instant [deg/s^2] and the largest oversteer [deg/s].
    Recorded at 1 kHz."""
    rows = []
    for setting, chain, config, extra in LOOP_LAG:
        cfg = load_config(config, [*extra, "procedures.swd.vehicles=[controlled]", "procedures.swd.directions=[ccw]",
                                   f"procedures.swd.fixed_amplitudes_deg=[{amplitude_deg!r}]",
                                   "simulation.output_rate_hz=1000"]).config
        resp, swd, _ = run_swd(context_from_config(cfg), cfg.procedures.swd, a_deg, cfg.simulation.spin_heading_deg)
        run = resp.run(0)
        t = run["time_s"] - cfg.procedures.swd.settle_s
        over = np.degrees(np.abs(run["yaw_rate_rad_s"]) - np.abs(run["yaw_rate_des_rad_s"]))
        counter = -np.sign(run["yaw_rate_rad_s"]) * np.degrees(run["afs_correction_rad"])
        yaw_acc = np.gradient(np.degrees(run["yaw_rate_rad_s"]), run["time_s"])
        half = 0.5 * cfg.controller.afs.max_angle_deg
        lobes = []
        for name, t0, t1, sign in LAG_LOBES:
            inside = (t >= t0) & (t < t1) & (sign * run["yaw_rate_rad_s"] > 0.0)
            late = np.flatnonzero(inside & (over > LAG_ERROR_DEG_S))
            worst = float(np.max(over[inside]))
            if len(late) == 0:
                lobes.append((name, None, None, worst))
                continue
            i0 = late[0]
            acted = np.flatnonzero(inside & (t >= t[i0]) & (counter > half))
            lag_ms = float(1000.0 * (t[acted[0]] - t[i0])) if len(acted) else None
            lobes.append((name, lag_ms, float(abs(yaw_acc[i0])), worst))
        rows.append({"setting": setting, "chain": chain, "window_ratio": swd[0]["window_ratio_to_bound"],
                     "lobes": lobes})
    return rows


def held_out_figures() -> dict:
    cfg = load_config("configs/held_out.yaml").config
    ctx = context_from_config(cfg)
    variants, _ = run_held_out(ctx, cfg.procedures.held_out, cfg)
    _, dlc = run_dlc(ctx, cfg.procedures.dlc)
    _, _, ladders, _ = run_lane_change(ctx, cfg.procedures.lane_change, cfg.vehicle.body)
    tuning = cfg.controller.tuning
    return {"variants": variants, "dlc": dlc, "lane_change": ladders,
            "training_set": list(tuning.training_set) if tuning is not None else ["not recorded"]}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "docs" / "figures.md"))
    args = parser.parse_args(argv)
    os.chdir(REPO)
    np.seterr(all="ignore")
    figures = {name: setting_figures(config) for name, config in SETTINGS}
    held = held_out_figures()
    held["thesis_law"] = thesis_law_figures(figures)
    held["attribution"] = attribution_figures(next(iter(figures.values()))["a_deg"])
    held["loop_lag"] = loop_lag_figures(next(iter(figures.values()))["a_deg"])
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    meta = {"commit": commit or "unknown", "date": datetime.date.today().isoformat(),
            "load": " ".join(Path("/proc/loadavg").read_text().split()[:3]) if Path("/proc/loadavg").exists()
            else "unknown"}
    write_page(Path(args.out), figures, held, meta)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
