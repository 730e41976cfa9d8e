"""``ivdc-bench tune CONFIG --space SPACE.yaml --trials N``: the click command and what it runs.

:func:`run_tune` is the library call behind it (``scripts/tune_production_gains.py`` is a call of
the command). Exit codes: 0 a feasible best set was found (its files written), 1 no trial was
feasible, 2 a bad space file, config, option or storage (file, key, what is wrong), 3 internal,
130 interrupted (every finished trial is in the storage; the same command resumes the study).
"""

from __future__ import annotations

import math
import shlex
import sys
import time
from pathlib import Path
from typing import Optional

import click

from ivdc_bench.tuning.space import EFFORT_TERMS

#: Exit code when no trial of the study is feasible.
EXIT_NO_FEASIBLE = 1


def _echo(quiet: bool, text: str) -> None:
    if not quiet:
        click.echo(text, err=True)


def _short(v) -> str:
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def _trial_line(t) -> str:
    ua = t.user_attrs
    if t.state.name == "FAIL":
        return f"trial {t.number}: failed ({ua.get('error') or ('interrupted' if ua.get('interrupted') else '?')})"
    viol = ua.get("violations") or []
    what = "feasible" if not viol else "infeasible: " + "; ".join(viol[:2])
    replay = f" (replay of {ua['replay_of']})" if ua.get("replay_of") is not None else ""
    return f"trial {t.number}{replay}: value {t.value:.4g}, {what} [{ua.get('eval_s', 0):.2f} s]"


def _range_text(p) -> str:
    if not p.numeric:
        return "one of " + ", ".join(map(str, p.choices))
    kind = ", int" if p.type == "int" else ""
    step = f", step {p.step:g}" if p.step else ""
    return f"{p.low:g} .. {p.high:g} ({p.scale}{kind}{step})"


def _training_table(start: dict, best: Optional[dict]) -> list:
    """The training measures of the start and the best trial (their evaluations), row by row."""
    def nominal(r, key):
        plants = (r or {}).get("plants") or []
        return plants[0].get(key) if plants else None

    def worst(r, key):
        vals = [p.get(key) for p in (r or {}).get("plants") or [] if p.get(key) is not None]
        return max(vals) if vals else None

    def eff(r, key):
        e = nominal(r, "effort")
        return e.get(key) if e else None

    rows = [("A [deg] (nominal)", lambda r: nominal(r, "a_deg")),
            ("runs passed (nominal)", lambda r: f"{nominal(r, 'runs_passed')} of {nominal(r, 'runs')}"
             if nominal(r, "runs") is not None else None),
            ("worst ratio at COS + 1.00 s [%]", lambda r: worst(r, "max_ratio_1_pct")),
            ("worst ratio at COS + 1.75 s [%]", lambda r: worst(r, "max_ratio_175_pct")),
            ("smallest displacement [m]", lambda r: min([p["min_displacement_m"] for p in (r or {}).get("plants") or []
                                                         if p.get("min_displacement_m") is not None] or [None],
                                                        key=lambda v: math.inf if v is None else v)),
            ("worst whole-window ratio to the eq. 4.6 bound", lambda r: worst(r, "window_ratio")),
            ("dt/2: worst whole-window ratio (nominal)", lambda r: ((r or {}).get("nominal") or {}).get(
                "window_ratio_dt2")),
            ("worst chatter share", lambda r: worst(r, "chatter")),
            ("smallest margin to a limit", lambda r: (r or {}).get("smallest_margin")),
            ("brake energy, nominal series [kJ]", lambda r: eff(r, "brake_energy_kj")),
            ("AFS angle integral, nominal series [deg s]", lambda r: eff(r, "afs_angle_deg_s")),
            ("AFS travel, nominal series [deg]", lambda r: eff(r, "afs_rate_deg")),
            ("mean speed lost, nominal series [km/h]", lambda r: eff(r, "speed_lost_kph")),
            ("DYC-only chatter share", lambda r: ((r or {}).get("nominal") or {}).get("dyc_only_chatter")),
            ("dt/2: largest peak change [%]", lambda r: ((r or {}).get("nominal") or {}).get("peak_change_pct")),
            ("dt/2: largest ratio change [points]", lambda r: ((r or {}).get("nominal") or {}).get(
                "ratio_change_pct_points")),
            ("dt/2: largest displacement change [m]", lambda r: ((r or {}).get("nominal") or {}).get(
                "displacement_change_m")),
            ("training DLC chatter share", lambda r: ((r or {}).get("nominal") or {}).get("dlc_chatter")),
            ("training DLC dt/2 change [%]", lambda r: ((r or {}).get("nominal") or {}).get("dlc_change_pct")),
            ("marginal runs", lambda r: len(((r or {}).get("nominal") or {}).get("marginal_runs") or [])
             if "marginal_runs" in ((r or {}).get("nominal") or {}) else None)]
    return [{"measure": name, "start": fn(start), "best": fn(best) if best else None} for name, fn in rows]


def _importances(trials, space, seed) -> dict:
    """optuna's parameter importances (PED-ANOVA: no further package) for the objective over the
    feasible trials and for the smallest margin over every judged trial."""
    import optuna
    from optuna.importance import PedAnovaImportanceEvaluator, get_param_importances

    out = {"text": "optuna's PED-ANOVA importances (optuna.importance.PedAnovaImportanceEvaluator): how much "
                   "each key's distribution among the best 10 % of the trials differs from its distribution over all."}
    for key, pick, target in (("objective", lambda t: t.user_attrs.get("feasible") and t.value is not None,
                               lambda t: t.value),
                              ("smallest_margin", lambda t: t.user_attrs.get("smallest_margin") is not None,
                               lambda t: -t.user_attrs["smallest_margin"])):
        chosen = [t for t in trials if t.state.name == "COMPLETE" and pick(t)]
        if len(chosen) < 10:
            out[key] = {"values": {}, "note": f"{len(chosen)} trials: too few for importances (10 or more)"}
            continue
        study = optuna.create_study(direction="minimize")
        for t in chosen:
            study.add_trial(optuna.trial.create_trial(params=t.params, distributions=t.distributions, value=target(t)))
        try:
            values = get_param_importances(study, evaluator=PedAnovaImportanceEvaluator())
            out[key] = {"values": {k: float(v) for k, v in values.items()}}
        except Exception as exc:  # noqa: BLE001 - importances are a figure, not the result
            out[key] = {"values": {}, "note": f"not computed ({type(exc).__name__}: {exc})"}
    return out


def _gather(runner, fn, jobs) -> list:
    futures = {runner.submit(fn, job): k for k, job in enumerate(jobs)}
    out = [None] * len(jobs)
    while futures:
        for fut in runner.wait(futures):
            out[futures.pop(fut)] = fut.result()
    return out


def run_tune(config: Path, space_path: Path, trials: int, *, jobs: int = 1, executor: str = "local",
             scheduler: Optional[str] = None, storage: Optional[str] = None, study_name: Optional[str] = None,
             seed: int = 0, sampler: str = "tpe", overrides=(), out_dir: Optional[Path] = None,
             held_out: Optional[Path] = None, held_out_top: int = 3, report: bool = True, quiet: bool = False,
             allow_outside: bool = False, command: str = "") -> dict:
    """Run (or resume) a study and write its outputs; returns the summary (``tune.json``)."""
    import optuna

    from ivdc_bench import __version__
    from ivdc_bench.tuning import outputs
    from ivdc_bench.tuning import study as st
    from ivdc_bench.tuning.objective import TrialJob, effort_score
    from ivdc_bench.tuning.report import write_report
    from ivdc_bench.tuning.space import check_against_config, load_space, space_digest, start_values
    from ivdc_bench.tuning.space import overrides as to_overrides

    t_start = time.perf_counter()
    space = load_space(space_path)
    loaded = check_against_config(space, space_path, config, overrides, allow_outside)
    base = loaded.config.model_dump(mode="json", by_alias=True)
    name = study_name or space.name
    out_dir = Path(out_dir) if out_dir is not None else Path("reports") / "tune" / name
    out_dir.mkdir(parents=True, exist_ok=True)
    url = st.storage_url(storage, out_dir)
    sampler_obj = st.make_sampler(sampler, seed, space)
    meta = {"space_sha256": space_digest(space), "config": str(config), "overrides": list(overrides), "seed": seed,
            "sampler": sampler, "batch": jobs, "objective": space.objective.kind}
    study, resumed = st.open_study(url, name, sampler_obj, meta)
    job_of = lambda values: TrialJob(str(config), tuple(overrides) + tuple(to_overrides(values, base)),  # noqa: E731
                                     space, allow_outside)
    _judge_start(study, config, overrides, space, base, trials, allow_outside, name, quiet)
    start_result, normalisers = study.user_attrs["start"], study.user_attrs["normalisers"]
    start_score = st.trial_value(start_result, start_values(space, base), space, normalisers, "tpe")
    done_before = st.counted(study)
    _echo(quiet, f"tune {name}: {'resuming at' if resumed else 'new study,'} {done_before} of {trials} trials "
                 f"({url}); sampler {sampler}, seed {seed}, {jobs} job(s)"
                 + f"; start: value {start_score:.4g}, "
                 + ("feasible" if not start_result["violations"]
                    else "infeasible: " + "; ".join(start_result["violations"][:2])))
    runner = st.make_runner(jobs, executor, scheduler)
    t_loop = time.perf_counter()
    ran = 0
    try:
        ran = st.optimise(study, space, job_of, trials, runner, normalisers, sampler,
                          on_trial=lambda t: _echo(quiet, _trial_line(t)))
        loop_s = time.perf_counter() - t_loop
        all_trials = study.get_trials(deepcopy=False)
        ranked = st.feasible_trials(study)
        best = ranked[0] if ranked else None
        top = ranked[:held_out_top]
        summary = _summary(study, space, space_path, config, overrides, url, name, seed, sampler, jobs, runner,
                           start_result, start_score, normalisers, best, base, command, __version__,
                           optuna.__version__, loop_s, ran, effort_score)
        _held_out_section(summary, held_out, held_out_top, overrides, top, best, base, start_score, runner,
                          quiet)
        if best is not None:
            _best_set_section(summary, best, base, overrides, config, loaded, space, name, seed, sampler,
                              len(all_trials), start_score, command, runner, out_dir, allow_outside)
        summary["importances"] = _importances(all_trials, space, seed)
        outputs.write_trials(out_dir, outputs.trials_rows(all_trials, list(space.parameters)))
        outputs.write_summary(out_dir, summary)
        if report:
            summary["report"] = str(write_report(out_dir, summary))
        summary["wall_s"] = time.perf_counter() - t_start
        return summary
    except BaseException:
        try:
            outputs.write_trials(out_dir, outputs.trials_rows(study.get_trials(deepcopy=False),
                                                              list(space.parameters)))
        except Exception:  # noqa: BLE001 - the interrupt or the error is what is reported
            pass
        raise
    finally:
        runner.close()
        st.close_study(study)


def _judge_start(study, config, overrides, space, base, trials, allow_outside, name, quiet) -> None:
    """The starting set judged once per study (kept in its user attributes with the effort's
    normalisers) and enqueued as the first trial when it lies in the space."""
    from ivdc_bench.tuning.objective import TrialJob, evaluate, normalisers_of
    from ivdc_bench.tuning.space import start_values

    if "start" in study.user_attrs:
        return
    given = " ".join(overrides)
    _echo(quiet, f"tune {name}: judging the starting set ({config}{' ' + given if given else ''})")
    start_result = evaluate(TrialJob(str(config), tuple(overrides), space, allow_outside))
    study.set_user_attr("start", start_result)
    study.set_user_attr("normalisers", normalisers_of(start_result))
    sv = start_values(space, base)
    if len(sv) == len(space.parameters) and all(space.parameters[k].contains(v) for k, v in sv.items()) \
            and trials > 0:
        study.enqueue_trial(sv, user_attrs={"start": True})


def _training_text(space) -> tuple[list, str]:
    """The training set in words (a line per part) and the plants it is scored on."""
    tr = space.training
    training_set = [
        "SIS with the controller on (A of each trial), the config's speed and road",
        f"FMVSS 126 SwD series of the controlled car, {', '.join(tr.directions)}, the config's amplitudes, "
        "at dt and dt/2",
    ] + (["the same series with the DYC alone (chatter and convergence)"] if tr.dyc_only else []) + (
        [f"a training double lane change, {tr.dlc.amplitude_deg:g} deg at {tr.dlc.speed_kph:g} km/h "
         f"({', '.join(tr.dlc.cases)}; chatter and convergence"
         + (f"; {', '.join(tr.dlc.must_settle)} must settle" if tr.dlc.must_settle else "") + ")"] if tr.dlc else [])
    pl = space.plants
    n_plants = 1 + (pl.samples.samples if pl.samples else 0) + len(pl.variants)
    plants_text = ("the nominal car" if n_plants == 1 else
                   f"{n_plants} plants (the nominal car, {pl.samples.samples if pl.samples else 0} Monte-Carlo "
                   "samples, "
                   f"{len(pl.variants)} named variants); scored on the "
                   + ("worst plant" if pl.score == "worst" else f"{pl.quantile:g} quantile"))
    if n_plants > 1:
        training_set.append(plants_text)
    return training_set, plants_text


def _history_row(t, space, normalisers, effort_score) -> dict:
    """One trial's row of the history (tune.json, the report's figures)."""
    ua = t.user_attrs
    plants = ua.get("plants") or []
    return {"number": t.number, "state": t.state.name, "value": t.value, "feasible": ua.get("feasible"),
            "violations": ua.get("violations"), "error": ua.get("error"),
            "interrupted": ua.get("interrupted"), "replay_of": ua.get("replay_of"),
            "smallest_margin": ua.get("smallest_margin"),
            "effort_score": effort_score({"plants": plants}, space, normalisers) if plants else None,
            "brake_energy_kj": ((plants[0].get("effort") or {}).get("brake_energy_kj") if plants else None),
            "window_ratio": plants[0].get("window_ratio") if plants else None}


def _held_out_section(summary, held_out, held_out_top, overrides, top, best, base, start_score, runner,
                      quiet) -> None:
    """The held-out check into ``summary``: the start and the best trials, re-judged; it picks nothing."""
    from ivdc_bench.config.composition import SHIPPED_CONFIGS
    from ivdc_bench.tuning import study as st
    from ivdc_bench.tuning.held_out import JudgeJob, held_out_check
    from ivdc_bench.tuning.space import overrides as to_overrides

    held_cfg = Path(held_out) if held_out is not None else SHIPPED_CONFIGS / "held_out.yaml"
    summary["held_out_config"] = str(held_cfg)
    summary["held_out"] = []
    if held_out_top > 0 and held_cfg.is_file():
        sets = [("start", None, tuple(overrides))] + [
            (f"trial {t.number}" + (" (best)" if t is best else ""), t,
             tuple(overrides) + tuple(to_overrides(st.trial_values(t), base))) for t in top]
        _echo(quiet, f"held-out check of {len(sets)} set(s) on {held_cfg} (the search never saw it)")
        checks = _gather(runner, held_out_check, [JudgeJob(lbl, str(held_cfg), ov, True) for lbl, _, ov in sets])
        for (lbl, t, _), h in zip(sets, checks):
            h["number"] = None if t is None else t.number
            h["training_value"] = start_score if t is None else t.value
            h["variants_passed"] = sum(bool(v.get("passed")) for v in h["variants"])
            h["worst_window"] = max([v["max_window_ratio_to_bound"] for v in h["variants"]
                                     if v.get("max_window_ratio_to_bound") is not None] or [None],
                                    key=lambda v: -math.inf if v is None else v)
            h["dlc_rmse_afs_dyc"] = next((d["rmse_yaw_rate_deg_s"] for d in h["dlc"] if d["case"] == "afs_dyc"),
                                         None)
            summary["held_out"].append(h)
            _echo(quiet, f"  {lbl}: held-out check {'passes' if h['passed'] else 'fails'}"
                         f" ({h['variants_passed']} of {len(h['variants'])} FMVSS 126 variants pass"
                         + (f"; {'; '.join(h['reasons'])}" if h["reasons"] else "") + ")")
        summary["held_out_text"] = (
            "The starting set and the best feasible trials by their training value, re-judged on a held-out set "
            "the search never saw. It passes when every FMVSS 126 variant passes and the double lane change with "
            "the whole controller (AFS+DYC) settles; the other DLC cases and ISO 3888-2 are figures beside it. "
            "Nothing here chose a trial.")
    else:
        summary["held_out_text"] = ("not run" + (f" ({held_cfg} not found)" if held_out_top > 0 else
                                                 " (--held-out-top 0)"))


def _best_set_section(summary, best, base, overrides, config, loaded, space, name, seed, sampler, n_trials,
                      start_score, command, runner, out_dir, allow_outside) -> None:
    """The best set's FMVSS 126 table beside the start's, and its gains and controller files, into
    ``summary`` (the files read back through the loader)."""
    from ivdc_bench.tuning import outputs
    from ivdc_bench.tuning import study as st
    from ivdc_bench.tuning.held_out import JudgeJob, fmvss126_rows
    from ivdc_bench.tuning.space import overrides as to_overrides

    best_ov = tuple(overrides) + tuple(to_overrides(st.trial_values(best), base))
    rows = _gather(runner, fmvss126_rows, [JudgeJob("start", str(config), tuple(overrides), allow_outside),
                                           JudgeJob("best", str(config), best_ov, allow_outside)])
    for r in rows:
        r["brake_energy_kj"] = sum(x["brake_energy_kj"] for x in r["rows"])
    summary["fmvss126"] = {"start": rows[0], "best": rows[1]}
    values = st.trial_values(best)
    header = (f"The best set of `ivdc-bench tune` study {name!r} (trial {best.number} of {n_trials}, "
              f"seed {seed}, sampler {sampler}), on the training set only:\n  {command}\n"
              f"Training value {best.value:.4g} (the start's {start_score:.4g}); see tune.html beside it.")
    c0 = loaded.config
    tuning = {"summary": (f"Searched by ivdc-bench tune (space {space.name!r}, study {name!r}, trial "
                          f"{best.number}) on the training set only: {space.description}")[:1000],
              "command": command[:1000] or None, "training_set": summary["training_set"],
              "conditions": {"speed_kph": float(c0.procedures.swd.speed_kph if c0.procedures.swd else 80.0),
                             "mu": float(c0.road.mu), "mass_kg": float(c0.vehicle.mass_kg)}}
    paths = outputs.write_best(out_dir, base["controller"], values,
                               f"tuned by ivdc-bench tune ({name}, trial {best.number})", header, tuning)
    outputs.check_outputs(config, overrides, to_overrides(values, base), paths, allow_outside)
    summary["outputs"] = {k: None if v is None else str(v) for k, v in paths.items()}


def _summary(study, space, space_path, config, overrides, url, name, seed, sampler, jobs, runner, start_result,
             start_score, normalisers, best, base, command, version, optuna_version, loop_s, ran, effort_score):
    from ivdc_bench.tuning import study as st
    from ivdc_bench.tuning.space import space_digest, start_values

    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state.name == "COMPLETE"]
    feasible = [t for t in complete if t.user_attrs.get("feasible")]
    sv = start_values(space, base)
    bv = st.trial_values(best) if best is not None else {}
    training_set, plants_text = _training_text(space)
    w = space.objective.weights
    objective_text = ("least regularisation: the mean position of the numeric keys in their ranges"
                      if space.objective.kind == "least_regularisation" else
                      " + ".join(f"{getattr(w, k):g} x {k} / start's" for k in EFFORT_TERMS if getattr(w, k) > 0)
                      + (f" + {space.objective.window_ratio:g} x worst whole-window ratio"
                         if space.objective.window_ratio else "")
                      + "; the constraints: " + _constraints_text(space))
    history = [_history_row(t, space, normalisers, effort_score) for t in trials]
    best_result = None if best is None else {"plants": best.user_attrs.get("plants"),
                                             "nominal": best.user_attrs.get("nominal"),
                                             "smallest_margin": best.user_attrs.get("smallest_margin"),
                                             "violations": []}
    if best is None:
        headline = f"no feasible set in {len(complete)} judged trials"
    else:
        e0 = (start_result.get("plants") or [{}])[0].get("effort") or {}
        e1 = best_result["plants"][0]["effort"]
        headline = (f"trial {best.number}: value {best.value:.4g} against the start's {start_score:.4g}; brake energy "
                    f"{e1['brake_energy_kj']:.3g} kJ (start {e0.get('brake_energy_kj', float('nan')):.3g} kJ), AFS "
                    f"{e1['afs_angle_deg_s']:.3g} deg s (start {e0.get('afs_angle_deg_s', float('nan')):.3g}) on the "
                    f"training series; worst whole-window ratio "
                    f"{max(p['window_ratio'] for p in best_result['plants'] if p.get('window_ratio') is not None):.4f}")
    return {
        "study": name, "storage": url, "space": str(space_path), "space_name": space.name,
        "space_description": space.description, "space_sha256": space_digest(space), "config": str(config),
        "overrides": list(overrides), "seed": seed, "sampler": sampler, "jobs": jobs, "runner": runner.name,
        "command": command, "version": version, "optuna_version": optuna_version, "headline": headline,
        "objective_text": objective_text, "plants_text": plants_text, "training_set": training_set,
        "training_text": "; ".join(training_set) + ".",
        "trials": {"total": len(trials), "complete": len(complete), "feasible": len(feasible),
                   "infeasible": len(complete) - len(feasible),
                   "failed": sum(t.state.name == "FAIL" and not t.user_attrs.get("interrupted") for t in trials),
                   "interrupted": sum(bool(t.user_attrs.get("interrupted")) for t in trials)},
        "timing": {"wall_s": loop_s, "trials_run": ran, "trials_per_s": ran / loop_s if loop_s > 0 and ran else None},
        "normalisers": normalisers,
        "start": {"values": sv, "result": start_result, "value": start_score, "violations": start_result["violations"],
                  "effort_score": effort_score(start_result, space, normalisers)},
        "best": None if best is None else {"number": best.number, "value": best.value, "values": bv,
                                           "result": best_result},
        "parameters": [{"key": k, "range": _range_text(p), "start": sv.get(k), "best": bv.get(k),
                        "description": p.description} for k, p in space.parameters.items()],
        "training_table": _training_table(start_result, best_result),
        "history": history, "outputs": {"gains": None, "controller": None}, "fmvss126": {},
    }


def _constraints_text(space) -> str:
    c = space.constraints
    parts = [f"every run passes S5.2 with margins {c.ratio_1_margin_pct:g} / {c.ratio_175_margin_pct:g} points and "
             f"{c.displacement_margin_m:g} m"]
    if c.max_window_ratio is not None:
        parts.append(f"whole-window ratio <= {c.max_window_ratio:g}")
    parts.append(f"chatter < {c.max_chatter_share:g}")
    if c.convergence is not None:
        v = c.convergence
        parts.append(f"dt/2 changes below {v.peak_pct:g} % peak, {v.ratio_pct_points:g} points, "
                     f"{1000 * v.displacement_m:g} mm, DLC {v.dlc_pct:g} %")
    if c.not_marginal:
        parts.append("no marginal run")
    return ", ".join(parts)


def _command_text(config, space, trials, jobs, executor, scheduler, storage, study, seed, sampler, overrides,
                  output, held_out, held_out_top) -> str:
    parts = ["ivdc-bench", "tune", str(config), "--space", str(space), "--trials", str(trials), "--seed", str(seed)]
    if sampler != "tpe":
        parts += ["--sampler", sampler]
    if jobs != 1:
        parts += ["--jobs", str(jobs)]
    if executor != "local":
        parts += ["--executor", executor]
    if scheduler:
        parts += ["--scheduler", scheduler]
    for flag, v in (("--storage", storage), ("--study", study), ("-o", output), ("--held-out", held_out)):
        if v is not None:
            parts += [flag, str(v)]
    if held_out_top != 3:
        parts += ["--held-out-top", str(held_out_top)]
    for o in overrides:
        parts += ["--set", o]
    return " ".join(shlex.quote(p) for p in parts)


@click.command()
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--space", "space", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="The search-space file (YAML; docs/tuning.md).")
@click.option("--trials", type=click.IntRange(min=0), required=True,
              help="Trials the study has when done (a resumed study runs the rest; 0: judge the start only).")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Trials evaluated at once (local worker processes, or Dask workers).")
@click.option("--executor", "executor", type=click.Choice(["local", "dask"]), default="local", show_default=True,
              help="Where trials run: local processes, or a Dask cluster (--scheduler; else a LocalCluster).")
@click.option("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler address (with --executor dask).")
@click.option("--storage", default=None, metavar="URL",
              help="optuna storage, any SQLAlchemy URL (default: sqlite:///DIR/study.db).")
@click.option("--study", "study", default=None, metavar="NAME", help="Study name (default: the space's name).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="The sampler's seed.")
@click.option("--sampler", type=click.Choice(["tpe", "cmaes", "random"]), default="tpe", show_default=True,
              help="optuna sampler: TPE (with constraints), CMA-ES (a continuous space), random.")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="Override a config key for every trial and the start (repeatable), e.g. the starting gains.")
@click.option("-o", "--output", "output", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output folder (default reports/tune/<study>).")
@click.option("--held-out", "held_out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="The held-out config (default: the shipped configs/held_out.yaml).")
@click.option("--held-out-top", type=click.IntRange(min=0), default=3, show_default=True,
              help="How many of the best feasible trials the held-out check re-judges (0: none).")
@click.option("--no-report", is_flag=True, help="No tune.html.")
@click.option("-q", "--quiet", is_flag=True, help="No progress lines; only the outcome.")
@click.option("--allow-outside", is_flag=True, help="Let extends: name files outside the allowed folders.")
@click.option("--debug", is_flag=True, help="Print the traceback of a failure (for a bug report).")
def tune(config, space, trials, jobs, executor, scheduler, storage, study, seed, sampler, overrides, output,
         held_out, held_out_top, no_report, quiet, allow_outside, debug):
    """Search controller settings that pass FMVSS 126 with the least intervention (docs/tuning.md)."""
    from ivdc_bench.cli.guard import guarded

    if scheduler and executor != "dask":
        raise click.UsageError("--scheduler needs --executor dask")
    command = _command_text(config, space, trials, jobs, executor, scheduler, storage, study, seed, sampler,
                            overrides, output, held_out, held_out_top)

    def job():
        try:
            import optuna  # noqa: F401
        except ImportError:
            from ivdc_bench.errors import ResultsError

            raise ResultsError("tune needs optuna: pip install \".[tune]\"") from None
        return run_tune(config, space, trials, jobs=jobs, executor=executor, scheduler=scheduler, storage=storage,
                        study_name=study, seed=seed, sampler=sampler, overrides=overrides, out_dir=output,
                        held_out=held_out, held_out_top=held_out_top, report=not no_report, quiet=quiet,
                        allow_outside=allow_outside, command=command)

    summary = guarded(job, debug)
    best = summary.get("best")
    if trials == 0 and summary["trials"]["total"] == 0:
        start = summary["start"]
        what = "feasible" if not start["violations"] else "infeasible: " + "; ".join(start["violations"])
        click.echo(f"START SET: value {start['value']:.4g}, {what} (the start judged on the training set alone)")
        sys.exit(0 if not start["violations"] else EXIT_NO_FEASIBLE)
    if best is None:
        click.echo(f"NO FEASIBLE SET: {summary['headline']} (study {summary['study']}, {summary['storage']})")
        sys.exit(EXIT_NO_FEASIBLE)
    held = [h for h in summary.get("held_out") or [] if h.get("number") == best["number"]]
    held_text = "" if not held else f"; held-out check {'passes' if held[0]['passed'] else 'FAILS'}"
    click.echo(f"BEST SET: {summary['headline']}{held_text}")
    out = summary["outputs"]
    click.echo(f"gains: {out['gains']}" + (f"  controller: {out['controller']}" if out.get("controller") else "")
               + (f"  report: {summary['report']}" if summary.get("report") else ""))
    sys.exit(0)
