"""The command line: ``ivdc-bench run | report | validate | evaluate | validate-model | compare | export``.

Each command is thin: parse, load the config, call the library, map errors to exit codes.

Exit codes: 0 the controlled vehicle passes FMVSS 126 / UN R140 on the regulation's procedure
(or no gated procedure ran, or ``--no-gate``); 1 it fails; 2 bad usage or an invalid config;
3 an internal error; 4 NOT COMPLIANT: the procedure is not the regulation's (PASS or FAIL on a
reduced procedure, every reason named; :mod:`ivdc_bench.regulation.compliance`); 5 MARGINAL: with
the numerical verification on, no run fails beyond its numerical uncertainty and a run is within
it of a limit (:mod:`ivdc_bench.procedures.uncertainty`);
6 INCOMPLETE:
the simulation could not be completed (a run diverged, a user's FMU failed, crashed or hung:
:mod:`ivdc_bench.sim.outcomes`; never a verdict of the car); 7 ``report`` wrote a report that is
incomplete (a time-series file missing or damaged, named on stderr).
"""

from __future__ import annotations

import gc
import os
import signal
import sys
from pathlib import Path

import click

from .. import __version__
from ..errors import ResultsError
from .exit_codes import (
    EXIT_FAIL,
    EXIT_INCOMPLETE,
    EXIT_INTERRUPTED,
    EXIT_PASS,
    EXIT_REPORT_INCOMPLETE,
    EXIT_USAGE,
    verdict_exit_code,
)
from .guard import guarded, install_signal_handlers, one_line
from .lazy_group import LazyGroup
from .progress import Progress


def _debug_option(fn):
    return click.option("--debug", is_flag=True, help="Print the traceback of a failure (for a bug report).")(fn)


@click.group(cls=LazyGroup, lazy_subcommands={"tune": "ivdc_bench.tuning.command:tune"},
             context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="ivdc-bench")
@click.option("--debug", is_flag=True, help="Print the traceback of a failure (also an option of every command).")
@click.pass_context
def cli(ctx, debug):
    """ivdc-bench: FMVSS 126 / UN R140 homologation bench for integrated vehicle dynamics
    control (active front steering + differential-braking yaw-moment control).

    \b
    ivdc-bench run configs/fmvss126.yaml     SIS -> A, full SwD sweep (+/- controller), DLC cases
    ivdc-bench report reports/fmvss126/      re-render the HTML report from results on disk
    ivdc-bench validate configs/fmvss126.yaml
    ivdc-bench evaluate logs/*.csv --mapping logs/mapping.yaml   judge measured track data
    ivdc-bench validate-model configs/fmvss126.yaml logs/ --mapping logs/mapping.yaml
                                             the model against track runs (ISO 19364 / 19365)
    ivdc-bench compare reports/main reports/branch   exit 1 if branch regresses past a tolerance
    ivdc-bench export reports/fmvss126/      the time series as CSV, one file per run

    Exit codes: 0 pass (or nothing gated, or --no-gate), 1 the controlled vehicle fails
    FMVSS 126 / UN R140, 2 bad usage or config, 3 internal error, 4 NOT COMPLIANT (PASS or
    FAIL on a procedure that is not the regulation's; the verdict line names every reason),
    5 MARGINAL (--verify: a run within its numerical uncertainty of a limit, none failing beyond it).
    6 INCOMPLETE (the simulation could not be completed: a run diverged, an FMU failed,
    crashed or hung), 7 a report written with parts missing (report).
    A failure is one line on stderr (--debug adds the traceback); Ctrl-C exits 130
    (SIGTERM 143), leaving partial results marked interrupted.
    """
    ctx.obj = {"debug": debug}


@cli.command()
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", "output", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Results directory (default: the config's output.directory, else reports/<config name>/).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="Override a config key, e.g. --set road.mu=0.5 (repeatable).")
@click.option("--no-gate", is_flag=True, help="Exit 0 on a completed run even if FMVSS 126 fails.")
@click.option("--no-report", is_flag=True, help="Write results only, no HTML report.")
@click.option("-q", "--quiet", is_flag=True, help="No progress display; only the verdict line.")
@click.option("-v", "--verbose", is_flag=True, help="A line per run after each procedure.")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=None,
              help="Worker processes for independent runs (default: all cores; 1 = this process on one core, "
                   "also for the first compile).")
@click.option("--executor", "executor_kind", type=click.Choice(["local", "dask"]), default="local",
              show_default=True, help="Run locally, or on a Dask distributed cluster.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Dask scheduler address (with --executor dask; default: a LocalCluster on this machine).")
@click.option("--allow-outside", is_flag=True,
              help="Let `extends:` read files outside the config's own folder and the shipped configs/.")
@click.option("--verify/--no-verify", "verify", default=None,
              help="Rerun every SIS, SwD and DLC run at dt/2 (the moved ones at dt/4) and give each judged metric "
                   "its numerical uncertainty (about 2-3x the simulation); overrides simulation.verify "
                   "(default: the config's).")
@_debug_option
def run(config, output, overrides, no_gate, no_report, quiet, verbose, jobs, executor_kind, scheduler, allow_outside,
        verify, debug):
    """Run every procedure of CONFIG and write results, tables and the report.

    SIS finds the steering amplitude A (ESC on), the sine-with-dwell series runs in both
    directions with and without the controller, then the double-lane-change cases. The exit
    code is the verdict of the controlled vehicle: 0 pass, 1 fail, 4 not compliant, 5 marginal; 6 when
    the simulation could not be completed (no verdict of the car).
    """
    progress = Progress(quiet, verbose)
    executors = []

    def job():
        _import_for_command("ivdc_bench.bench", "ivdc_bench.config")
        from ..bench import run_bench
        from ..config import load_config

        flag = () if verify is None else (f"simulation.verify.enabled={str(verify).lower()}",)
        loaded = load_config(config, tuple(overrides) + flag, allow_outside=allow_outside)
        if not no_report and executor_kind == "local" and (os.cpu_count() or 1) > 1:
            # before the simulation: its imports (matplotlib, a second of one core) run on the
            # other core meanwhile; only for a config whose report draws matplotlib figures
            _start_figure_server(loaded.config)
        run_dir = output or (Path(loaded.config.output.directory) if loaded.config.output.directory
                             else Path("reports") / Path(config).stem)
        if not quiet:
            from ..procedures.conditions import hardware_line
            from ..sim.simulate import config_notes

            click.echo(f"ivdc-bench {__version__}: {loaded.config.name} -> {run_dir}", err=True)
            click.echo(f"  {hardware_line(loaded.config)}", err=True)   # the chain the ESC sees
            for note in config_notes(loaded.config):
                click.echo(f"  note: {note}", err=True)
        executors.append(_start_executor(executor_kind, jobs, scheduler))
        return run_dir, run_bench(loaded, run_dir, progress=progress, render_report=not no_report,
                                  executor=executors[0])

    run_dir, summary = guarded(job, debug, progress, cleanup=[lambda: [e.close() for e in executors]])
    from ..bench import incomplete_line

    v = summary.verdict
    checked = summary.block("verification") or {}
    if not quiet and checked and not checked.get("enabled"):
        click.echo(f"  verification: {checked.get('text')}", err=True)
    if not quiet:
        for note in summary.notes:     # also in summary.json and at the report's top
            click.echo(f"note: {note}", err=True)
    click.echo(v["text"])
    extra = incomplete_line(summary)
    if extra:
        click.echo(extra)
    if v.get("training_set_note") and not quiet:
        click.echo(v["training_set_note"])
    if not quiet:
        click.echo(f"results: {run_dir}" + ("" if no_report else f"  report: {run_dir / 'report.html'}"))
    sys.exit(EXIT_INCOMPLETE if summary.incomplete_runs else verdict_exit_code(v, no_gate))


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False, path_type=Path))
@click.option("-o", "--output", "output", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Report file (default: RUN_DIR/report.html).")
@_debug_option
def report(run_dir, output, debug):
    """Render the HTML report of RUN_DIR from the results on disk alone.

    RUN_DIR must hold a complete run (manifest status complete, a readable summary); an
    interrupted, failed or damaged folder is refused with the file and the reason (exit 2). A
    report written without some of its parts (a time-series file missing or damaged) names each
    on stderr and exits 7.
    """
    missing = []

    def job():
        from .._kernels import jit as _jit

        _jit.plain_kernels()   # the report evaluates a few bounds, never the loop: no numba to start
        from ..report.render import write_report

        return write_report(run_dir, output, missing=missing)

    click.echo(str(guarded(job, debug)))
    for note in missing:
        click.echo(f"warning: the report is incomplete: {one_line(note)}", err=True)
    if missing:
        sys.exit(EXIT_REPORT_INCOMPLETE)


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False, path_type=Path))
@click.option("--procedure", "procedures", multiple=True, metavar="NAME",
              help="Only this procedure's time series (sis, swd, dlc, studies; repeatable; default: all).")
@_debug_option
def export(run_dir, procedures, debug):
    """Write the time series of RUN_DIR as CSV, RUN_DIR/timeseries/<procedure>/<run_id>.csv.

    Results keep every procedure's runs in one Parquet file (timeseries/<procedure>.parquet);
    this writes each run as its own CSV (time first, SI column names, 7 significant digits),
    the form `evaluate` and spreadsheet tools read. RUN_DIR must hold a complete run.
    """
    def job():
        from .. import results

        results.load_summary(run_dir)
        return results.export_csv(run_dir, procedures or None)

    written = guarded(job, debug)
    folders = sorted({str(p.parent) for p in written})
    click.echo(f"{len(written)} CSV file{'s' if len(written) != 1 else ''} written"
               + (f" in {', '.join(folders)}" if folders else " (no time series in the results)"))


@cli.command()
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a config key (repeatable).")
@click.option("--kind", type=click.Choice(["bench", "vehicle", "controller"]), default=None,
              help="What CONFIG is (default: detected from its keys): a bench config, or a vehicle or "
                   "controller file alone.")
@click.option("--allow-outside", is_flag=True,
              help="Let `extends:` read files outside the config's own folder and the shipped configs/.")
@_debug_option
def validate(config, overrides, kind, allow_outside, debug):
    """Check CONFIG (and every file it extends) against the schema; list every problem.

    CONFIG is a bench config, or a vehicle or controller file alone (told by its keys or
    --kind). A bench config is checked exactly as `run` checks it, including the bound on the
    work and memory it asks for.
    """
    def job():
        from ..config import load_config, load_part, part_kind

        what = kind or part_kind(config)
        if what == "bench":
            from ..procedures.registry import check_plan

            loaded = load_config(config, overrides, allow_outside=allow_outside)
            check_plan(loaded)          # the needs and the work bound, as run checks them
        else:
            loaded = load_part(config, what, overrides, allow_outside=allow_outside)
        return what, loaded

    what, loaded = guarded(job, debug)
    if what == "bench":
        from ..sim.simulate import config_notes

        for note in config_notes(loaded.config):
            click.echo(f"note: {note}", err=True)
    n = len(loaded.files)
    click.echo(f"{config}: valid{'' if what == 'bench' else ' ' + what + ' file'} "
               f"({n} file{'s' if n != 1 else ''}: " + ", ".join(str(f) for f in loaded.files) + ")")


@cli.command()
@click.argument("data", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--mapping", "mapping", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="YAML mapping of the logs' columns / MDF channels and units (none: the bench's own time series).")
@click.option("--regulation", type=click.Choice(["fmvss126", "unece-r140", "unece-r13h"]), default="fmvss126",
              show_default=True, help="Criteria to judge by: FMVSS 126 or UN R140 / GTR 8 (unece-r13h: the old "
              "name of unece-r140); same numbers, the displacement limit's mass split differs in name.")
@click.option("--mass-kg", "mass_kg", type=float, default=None,
              help="GVWR (FMVSS 126) / maximum mass (UN R140) [kg]; default: the mapping's vehicle_mass_kg "
              "(neither: the light-vehicle limit, stated as an assumption).")
@click.option("--a-deg", "a_deg", type=float, default=None,
              help="Steering amplitude A [deg] instead of the SIS runs' (they are still evaluated).")
@click.option("--fit-window-g", "fit_window_g", type=float, nargs=2, default=(0.1, 0.375), show_default=True,
              metavar="LOW HIGH", help="SIS regression window on |lateral acceleration| [g].")
@click.option("--displacement", type=click.Choice(["integrated", "position"]), default="integrated",
              show_default=True, help="SwD lateral displacement judged: the double integral of the lateral "
              "acceleration (S7.11.9, as `run` judges), or a logged lateral-position channel (corrected for its "
              "lateral velocity at BOS); the other is reported beside it.")
@click.option("-o", "--output", "output", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Results directory (default: reports/measured/).")
@click.option("--no-gate", is_flag=True, help="Exit 0 on a completed evaluation even if the vehicle fails.")
@click.option("--no-report", is_flag=True, help="Write results only, no HTML report.")
@click.option("-q", "--quiet", is_flag=True, help="Only the verdict line.")
@_debug_option
def evaluate(data, mapping, regulation, mass_kg, a_deg, fit_window_g, displacement, output, no_gate, no_report, quiet,
             debug):
    """Judge measured SIS and SwD runs from DATA files (CSV, ASAM MDF 3/4, the bench's time series).

    Each file's kind (SIS or SwD), direction and amplitude are inferred from the handwheel signal
    unless the mapping's runs: say so. SIS -> A, every SwD run judged by S7.11 / S5.2; results,
    tables (tables/files.csv lists every file and what happened to it) and the report are written
    as by `run`. Exit codes: 0 pass, 1 fail, 2 bad usage / mapping or no usable file, 3 internal,
    4 NOT COMPLIANT (incomplete series, too few SIS runs, speed out of band, files not judged).
    """
    _import_for_command("ivdc_bench.measured.evaluate")
    from ..measured.evaluate import DEFAULT_OUT_DIR, STATUS_JUDGED, evaluate_logs

    run_dir = output or DEFAULT_OUT_DIR
    progress = Progress(quiet)
    if not quiet:
        click.echo(f"ivdc-bench {__version__}: evaluate {len(data)} input(s) ({regulation}) -> {run_dir}", err=True)
    summary = guarded(lambda: evaluate_logs(data, mapping, regulation, mass_kg, fit_window_g, run_dir,
                                             a_deg=a_deg, render_report=not no_report, displacement=displacement),
                       debug, progress)
    if not quiet:
        for e in summary["files"]:
            mark = "ok " if e["status"] == STATUS_JUDGED else "!! "
            click.echo(f"  {mark}{e['file']}: {e['status']}: {e['message']}", err=True)
    v = summary["verdict"]
    click.echo(v["text"])
    if v.get("training_set_note") and not quiet:
        click.echo(v["training_set_note"])
    if not quiet:
        click.echo(f"results: {run_dir}" + ("" if no_report else f"  report: {run_dir / 'report.html'}"))
    if not v.get("usable", True):
        sys.exit(EXIT_USAGE)
    sys.exit(verdict_exit_code(v, no_gate))


@cli.command("validate-model")
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("logs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--mapping", "mapping", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="YAML mapping of the logs' columns / MDF channels and units, as for `evaluate`.")
@click.option("--tolerances", "tolerances", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="YAML of the corridors' tolerances (default: the bench's defaults, "
                   "configs/validation/tolerances.yaml; the verdict says so).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a config key (repeatable).")
@click.option("--a-deg", "a_deg", type=float, default=None, help="A [deg] instead of the SIS runs'.")
@click.option("--fit-window-g", "fit_window_g", type=float, nargs=2, default=(0.1, 0.375), show_default=True,
              metavar="LOW HIGH", help="SIS regression window on |lateral acceleration| [g].")
@click.option("-o", "--output", "output", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Results directory (default: reports/validate-model/).")
@click.option("--no-report", is_flag=True, help="Write results only, no HTML report.")
@click.option("-q", "--quiet", is_flag=True, help="Only the verdict line.")
@click.option("--allow-outside", is_flag=True,
              help="Let `extends:` read files outside the config's own folder and the shipped configs/.")
@_debug_option
def validate_model(config, logs, mapping, tolerances, overrides, a_deg, fit_window_g, output, no_report, quiet,
                   allow_outside, debug):
    """Validate the model of CONFIG against measured LOGS (ISO 19364 SIS cross plots, ISO 19365 SwD).

    Every measured SIS and SwD run is replayed on the model (its handwheel angle, its entry speed)
    and compared within corridors built from the simulation. Exit codes: 0 model validated for
    these manoeuvres, 1 not validated, 2 bad usage / config / mapping / tolerances or no usable
    log, 3 internal, 4 too few runs to decide (a manoeuvre with fewer than three runs per direction).
    """
    _import_for_command("ivdc_bench.measured.validate_model")
    from ..measured import validate_model as vm

    run_dir = output or vm.DEFAULT_OUT_DIR
    progress = Progress(quiet)
    if not quiet:
        click.echo(f"ivdc-bench {__version__}: validate-model {config} against {len(logs)} input(s) -> {run_dir}",
                   err=True)
    summary = guarded(lambda: vm.validate_model(config, logs, mapping, tolerances=tolerances, overrides=overrides,
                                                 a_deg=a_deg, fit_window_g=fit_window_g, out_dir=run_dir,
                                                 render_report=not no_report, progress=progress,
                                                 allow_outside=allow_outside), debug, progress)
    if not quiet:
        for e in summary["files"]:
            if e["status"] != "judged":
                click.echo(f"  !! {e['file']}: {e['status']}: {e['message']}", err=True)
        for g in summary["tables"].get("validation_manoeuvres", []):
            click.echo(f"  {vm.manoeuvre_line(g)}", err=True)
    v = summary["verdict"]
    click.echo(v["text"])
    if not quiet:
        click.echo(f"results: {run_dir}" + ("" if no_report else f"  report: {run_dir / 'report.html'}"))
    sys.exit(v["exit_code"])


@cli.command()
@click.argument("run_a", type=click.Path(file_okay=False, path_type=Path))
@click.argument("run_b", type=click.Path(file_okay=False, path_type=Path))
@click.option("--tolerances", "tolerances", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="YAML of per-metric tolerances (metric: {abs: X, rel: Y, worse: higher|lower|change|none}).")
@click.option("-o", "--output", "output", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for comparison.csv and comparison.html (default: reports/compare/).")
@click.option("-q", "--quiet", is_flag=True, help="Only the outcome line.")
@_debug_option
def compare(run_a, run_b, tolerances, output, quiet, debug):
    """Compare the results RUN_B with the reference RUN_A, run by run and metric by metric.

    Every per-run metric (peak yaw rate, both ratios, displacement, A, the DLC RMSEs, brake
    energy and AFS angle) side by side with its difference, into comparison.csv and
    comparison.html. Exit codes: 0 no metric of RUN_B is worse than RUN_A's beyond its
    tolerance, 1 a regression (a metric past its tolerance, a run that now fails or spins, a
    run missing, the verdict from pass to fail), 2 a folder that is not a complete run or a bad
    tolerances file.
    """
    from ..results.regression_gate import compare_runs, describe, headline, load_tolerances, write_comparison

    out_dir = output or Path("reports") / "compare"

    def job():
        result = compare_runs(run_a, run_b, load_tolerances(tolerances))
        return result, write_comparison(result, out_dir)

    result, (csv, html) = guarded(job, debug)
    if not quiet:
        for ln in result["regressions"]:
            click.echo(f"  !! {describe(ln)} ({ln.status})", err=True)
        click.echo(f"comparison: {csv}  {html}", err=True)
    click.echo(headline(result))
    sys.exit(EXIT_FAIL if result["regressions"] else EXIT_PASS)


def _start_figure_server(cfg) -> bool:
    """The report's figure server, started before the simulation
    (:func:`~ivdc_bench.report.plotting.start_figure_server`) when the report of ``cfg`` draws
    matplotlib figures (:func:`~ivdc_bench.report.plotting.needs_static_figures`): the default
    run's page draws its summary figures itself and needs none. True when started."""
    from ..procedures.registry import REGISTRY
    from ..report.plotting import needs_static_figures, start_figure_server

    return needs_static_figures(cfg, REGISTRY) and start_figure_server()


def _start_executor(kind, jobs, scheduler):
    """The executor of ``--executor``/``--jobs``/``--scheduler``; a missing package or a scheduler
    that does not answer is a usage error (exit 2)."""
    from ..sim.executor import make_executor

    if scheduler and kind != "dask":
        raise click.UsageError("--scheduler needs --executor dask")
    try:
        return make_executor(kind, jobs, scheduler)
    except ImportError as exc:
        raise ResultsError(f"--executor {kind} needs a package that is not installed ({one_line(exc)}); "
                           "install it with: pip install \".[dask]\"") from None
    except (OSError, TimeoutError, ValueError) as exc:
        why = one_line(exc) or type(exc).__name__
        raise ResultsError(f"--scheduler {scheduler}: cannot connect ({why})") from None


#: True in the console entry point's process (:func:`main`), which exits after its one command;
#: False where the commands run inside another program (click's test runner, a notebook).
_OWN_PROCESS = False


def _import_for_command(*modules):
    """Import the modules a command needs; in the CLI's own process with the cyclic garbage
    collector off, then freeze what they made and turn the collector back on.

    Importing the bench (numba, pydantic and the config schema, numpy, the kernels) allocates
    some million objects, and the collector would run over them again and again while they are
    being made (docs/developing.md, measured start-up figures). What an import makes lives as long
    as the process; frozen (``gc.freeze``), the run's later collections skip it. Elsewhere
    (another program's process, whose garbage must stay collectable) a plain import."""
    import importlib

    quiet = _OWN_PROCESS and gc.isenabled()
    if quiet:
        gc.disable()
    try:
        for name in modules:
            importlib.import_module(name)
    finally:
        if quiet:
            gc.freeze()
            gc.enable()


def _no_final_collection():
    """Leave Python's cyclic garbage collector out of the process's exit: everything is written
    and closed by then, and the collections of the interpreter's teardown walk every object of
    the run (numba's and the arrays'). atexit handlers and the teardown itself still run."""
    gc.disable()
    gc.freeze()


def main():
    """The console entry point: a signal or Ctrl-C outside a command still exits 128 + signal."""
    global _OWN_PROCESS
    _OWN_PROCESS = True
    install_signal_handlers()      # the console entry's process: for its whole life
    try:
        code = cli.main(prog_name="ivdc-bench", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED if signum == signal.SIGINT else 128 + int(signum))
    finally:
        _no_final_collection()
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
