"""The command line: ``ivdc-bench run | report | validate | evaluate``.

Each command is thin: parse, load the config, call the library, map errors to exit codes.

Exit codes: 0 the controlled vehicle passes FMVSS 126 / UN R140 on the regulation's procedure
(or no gated procedure ran, or ``--no-gate``); 1 it fails; 2 bad usage or an invalid config;
3 an internal error; 4 NOT COMPLIANT: the procedure is not the regulation's (PASS or FAIL on a
reduced procedure, every reason named; :mod:`ivdc_bench.regulation.compliance`).
"""

from __future__ import annotations

import sys
import time
import traceback
from pathlib import Path

import click

from . import __version__
from .errors import ConfigError, IvdcBenchError, ResultsError

EXIT_PASS, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3
#: The procedure is not the regulation's: PASS or FAIL on a reduced procedure (the verdict names why).
EXIT_NOT_COMPLIANT = 4


def verdict_exit_code(v: dict, no_gate: bool) -> int:
    """The exit code of a verdict dict (``state`` pass / fail / not-compliant / not-gated)."""
    if not v.get("gated") or no_gate:
        return EXIT_PASS
    if v.get("compliant") is False or v.get("state") == "not-compliant":
        return EXIT_NOT_COMPLIANT
    return EXIT_FAIL if v.get("passed") is False else EXIT_PASS


def _config_problems(exc: ConfigError):
    click.echo(f"error: invalid configuration ({len(exc.problems)} problem{'s' if len(exc.problems) != 1 else ''}):", err=True)
    for f, k, m in exc.problems:
        click.echo(f"  {f}: {k}: {m}" if k else f"  {f}: {m}", err=True)


def _guarded(progress, job):
    """Run ``job()``; map its errors to exit codes (config 2, bench error 3, anything else 3)."""
    try:
        out = job()
    except ConfigError as exc:
        progress.close()
        _config_problems(exc)
        sys.exit(EXIT_USAGE)
    except IvdcBenchError as exc:
        progress.close()
        click.echo(f"error: {exc}", err=True)
        sys.exit(EXIT_INTERNAL)
    except Exception:  # noqa: BLE001 - the CLI's last line of defence maps to exit 3
        progress.close()
        traceback.print_exc()
        click.echo("internal error: please report it with the traceback above", err=True)
        sys.exit(EXIT_INTERNAL)
    progress.close()
    return out


class _Progress:
    """One status line on stderr per procedure (a TTY gets an updating line)."""

    def __init__(self, quiet):
        self.quiet = quiet
        self.current = None
        self.t0 = time.perf_counter()
        self.tty = sys.stderr.isatty()

    def __call__(self, name, fraction):
        if self.quiet:
            return
        if name != self.current:
            if self.current is not None and self.tty:
                click.echo("", err=True)
            self.current = name
            if not self.tty:
                click.echo(f"  {name}: running", err=True)
        if self.tty:
            click.echo(f"\r  {name}: {100 * fraction:5.1f} %  ({time.perf_counter() - self.t0:6.1f} s)", err=True, nl=False)

    def close(self):
        if not self.quiet and self.tty and self.current is not None:
            click.echo("", err=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="ivdc-bench")
def cli():
    """ivdc-bench: FMVSS 126 / UN R140 homologation bench for integrated vehicle dynamics
    control (active front steering + differential-braking yaw-moment control).

    \b
    ivdc-bench run configs/fmvss126.yaml     SIS -> A, full SwD sweep (+/- controller), DLC cases
    ivdc-bench report reports/fmvss126/      re-render the HTML report from results on disk
    ivdc-bench validate configs/fmvss126.yaml
    ivdc-bench evaluate logs/*.csv --mapping logs/mapping.yaml   judge measured track data

    Exit codes: 0 pass (or nothing gated, or --no-gate), 1 the controlled vehicle fails
    FMVSS 126 / UN R140, 2 bad usage or config, 3 internal error, 4 NOT COMPLIANT (PASS or
    FAIL on a procedure that is not the regulation's; the verdict line names every reason).
    """


@cli.command()
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", "output", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Results directory (default: the config's output.directory, else reports/<config name>/).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="Override a config key, e.g. --set road.mu=0.5 (repeatable).")
@click.option("--no-gate", is_flag=True, help="Exit 0 on a completed run even if FMVSS 126 fails.")
@click.option("--no-report", is_flag=True, help="Write results only, no HTML report.")
@click.option("-q", "--quiet", is_flag=True, help="No progress display; only the verdict line.")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=None,
              help="Worker processes for independent runs (default: all cores; 1 = this process).")
@click.option("--executor", "executor_kind", type=click.Choice(["local", "dask"]), default="local",
              show_default=True, help="Run locally, or on a Dask distributed cluster.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Dask scheduler address (with --executor dask; default: a LocalCluster on this machine).")
def run(config, output, overrides, no_gate, no_report, quiet, jobs, executor_kind, scheduler):
    """Run every procedure of CONFIG and write results, tables and the report.

    SIS finds the steering amplitude A (ESC on), the sine-with-dwell series runs in both
    directions with and without the controller, then the double-lane-change cases. The exit
    code is the verdict of the controlled vehicle: 0 pass, 1 fail, 4 not compliant.
    """
    from .bench import run_bench
    from .config import load_config

    try:
        loaded = load_config(config, overrides)
    except ConfigError as exc:
        _config_problems(exc)
        sys.exit(EXIT_USAGE)
    run_dir = output or (Path(loaded.config.output.directory) if loaded.config.output.directory
                         else Path("reports") / Path(config).stem)
    progress = _Progress(quiet)
    if not quiet:
        click.echo(f"ivdc-bench {__version__}: {loaded.config.name} -> {run_dir}", err=True)
    from .sim.executor import make_executor

    try:
        executor = make_executor(executor_kind, jobs, scheduler)
    except ImportError as exc:
        click.echo(f"error: --executor {executor_kind} needs a package that is not installed ({exc}); "
                   "install it with: pip install \".[dask]\"", err=True)
        sys.exit(EXIT_USAGE)
    try:
        summary = _guarded(progress, lambda: run_bench(loaded, run_dir, progress=progress,
                                                       render_report=not no_report, executor=executor))
    finally:
        executor.close()
    v = summary["verdict"]
    click.echo(v["text"])
    if not quiet:
        click.echo(f"results: {run_dir}" + ("" if no_report else f"  report: {run_dir / 'report.html'}"))
    sys.exit(verdict_exit_code(v, no_gate))


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False, path_type=Path))
@click.option("-o", "--output", "output", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Report file (default: RUN_DIR/report.html).")
def report(run_dir, output):
    """Render the HTML report of RUN_DIR from the results on disk alone."""
    try:
        from .report.render import write_report

        path = write_report(run_dir, output)
    except ResultsError as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(EXIT_USAGE)
    except Exception:  # noqa: BLE001
        traceback.print_exc()
        sys.exit(EXIT_INTERNAL)
    click.echo(str(path))


@cli.command()
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a config key (repeatable).")
def validate(config, overrides):
    """Check CONFIG (and every file it extends) against the schema; list every problem."""
    from .config import load_config

    try:
        loaded = load_config(config, overrides)
    except ConfigError as exc:
        _config_problems(exc)
        sys.exit(EXIT_USAGE)
    click.echo(f"{config}: valid ({len(loaded.files)} file{'s' if len(loaded.files) != 1 else ''}: "
               + ", ".join(str(f) for f in loaded.files) + ")")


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
@click.option("-o", "--output", "output", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Results directory (default: reports/measured/).")
@click.option("--no-gate", is_flag=True, help="Exit 0 on a completed evaluation even if the vehicle fails.")
@click.option("--no-report", is_flag=True, help="Write results only, no HTML report.")
@click.option("-q", "--quiet", is_flag=True, help="Only the verdict line.")
def evaluate(data, mapping, regulation, mass_kg, a_deg, fit_window_g, output, no_gate, no_report, quiet):
    """Judge measured SIS and SwD runs from DATA files (CSV, ASAM MDF 3/4, the bench's time series).

    Each file's kind (SIS or SwD), direction and amplitude are inferred from the handwheel signal
    unless the mapping's runs: say so. SIS -> A, every SwD run judged by S7.11 / S5.2; results,
    tables (tables/files.csv lists every file and what happened to it) and the report are written
    as by `run`. Exit codes: 0 pass, 1 fail, 2 bad usage / mapping or no usable file, 3 internal,
    4 NOT COMPLIANT (incomplete series, too few SIS runs, speed out of band, files not judged).
    """
    from .measured.evaluate import DEFAULT_OUT_DIR, STATUS_JUDGED, evaluate_logs

    run_dir = output or DEFAULT_OUT_DIR
    progress = _Progress(quiet)
    if not quiet:
        click.echo(f"ivdc-bench {__version__}: evaluate {len(data)} input(s) ({regulation}) -> {run_dir}", err=True)
    summary = _guarded(progress, lambda: evaluate_logs(data, mapping, regulation, mass_kg, fit_window_g, run_dir,
                                                        a_deg=a_deg, render_report=not no_report))
    if not quiet:
        for e in summary["files"]:
            mark = "ok " if e["status"] == STATUS_JUDGED else "!! "
            click.echo(f"  {mark}{e['file']}: {e['status']}: {e['message']}", err=True)
    v = summary["verdict"]
    click.echo(v["text"])
    if not quiet:
        click.echo(f"results: {run_dir}" + ("" if no_report else f"  report: {run_dir / 'report.html'}"))
    if not v.get("usable", True):
        sys.exit(EXIT_USAGE)
    sys.exit(verdict_exit_code(v, no_gate))


def main():
    cli(prog_name="ivdc-bench")


if __name__ == "__main__":
    main()
