"""The CLI's edge: every failure of a command becomes one message and its exit code, and the
signals that end a run (SIGTERM, SIGHUP) unwind it like Ctrl-C while the command runs, the
process's own handlers back once it is done."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import traceback

import click

from ..errors import ConfigError, ControllerError, DataError, IvdcBenchError, ResultsError
from ..results.staging import Interrupted
from .exit_codes import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_USAGE


def config_problems(exc: ConfigError):
    n = len(exc.problems)
    click.echo(f"error: invalid configuration ({n} problem{'s' if n != 1 else ''}):", err=True)
    for f, k, m in exc.problems:
        click.echo(f"  {f}: {k}: {m}" if k else f"  {f}: {m}", err=True)


def one_line(text) -> str:
    """``text`` on one line (whitespace runs folded), at most 300 characters."""
    text = " ".join(str(text).split())
    return text if len(text) <= 300 else text[:297] + "..."


def _on_signal(signum, frame):
    raise Interrupted(signum)


#: The signals that end a run as Ctrl-C does (a CI timeout, a closed terminal).
ENDING_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))


def install_signal_handlers() -> dict:
    """SIGTERM and SIGHUP unwind like Ctrl-C (the executor's workers are stopped and the run's
    manifest says ``interrupted``); returns the handlers they replace. Not the main thread (an
    embedding application): its handlers are left alone and nothing is returned."""
    saved = {}
    for sig in ENDING_SIGNALS:
        try:
            saved[sig] = signal.signal(sig, _on_signal)
        except ValueError:
            pass
    return saved


@contextlib.contextmanager
def ending_signals_unwind():
    """:func:`install_signal_handlers` for the duration of a command: the handlers of the process
    (pytest's, a notebook's, the console entry's) are back after it, whatever happened."""
    saved = install_signal_handlers()
    try:
        yield
    finally:
        for sig, handler in saved.items():
            try:
                signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
            except (ValueError, TypeError):
                pass


def _debug_wanted(debug: bool) -> bool:
    ctx = click.get_current_context(silent=True)
    root = ctx.find_root() if ctx is not None else None
    return bool(debug or (root is not None and (root.obj or {}).get("debug"))
                or os.environ.get("IVDC_DEBUG", "") not in ("", "0"))


def _classify(exc: BaseException) -> tuple[int, str | None]:
    """Exit code and one-line message of a failure (None: the config problems are listed)."""
    if isinstance(exc, ConfigError):
        return EXIT_USAGE, None
    if isinstance(exc, KeyboardInterrupt):
        signum = getattr(exc, "signum", signal.SIGINT)
        code = EXIT_INTERRUPTED if signum == signal.SIGINT else 128 + int(signum)
        return code, f"interrupted ({signal.Signals(signum).name}); partial results are marked interrupted"
    if isinstance(exc, (ResultsError, DataError, ControllerError)):
        return EXIT_USAGE, f"error: {one_line(exc)}"
    if isinstance(exc, IvdcBenchError):
        return EXIT_INTERNAL, f"error: {one_line(exc)}"
    if isinstance(exc, OSError):
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return EXIT_USAGE, f"error: {where}{one_line(exc.strerror or exc)}"
    if isinstance(exc, (MemoryError, RecursionError)):
        return EXIT_INTERNAL, (f"internal error: {type(exc).__name__} (the input asks for more than this machine "
                               "can do; run with --debug for the traceback)")
    return EXIT_INTERNAL, (f"internal error: {type(exc).__name__}: {one_line(exc)} "
                           "(run with --debug for the traceback and please report it)")


def guarded(job, debug=False, progress=None, cleanup=()):
    """Run ``job()`` at the CLI edge; every failure becomes one message and its exit code.

    ConfigError 2 (one line per problem), ResultsError / DataError / OSError 2 (bad input, a
    results folder, a file or address that cannot be used), KeyboardInterrupt 130 (a signal: 128
    + its number), every other exception 3 (internal; MemoryError and RecursionError included).
    The traceback is printed only with ``--debug``. ``cleanup`` callables run in any case (the
    executor's pool is shut down even on a signal), after ``progress`` is closed.
    """
    debug = _debug_wanted(debug)
    with ending_signals_unwind():
        return _guarded_job(job, debug, progress, cleanup)


def _guarded_job(job, debug, progress, cleanup):
    """:func:`guarded`'s body, under the signal handlers."""
    try:
        return job()
    except (SystemExit, click.ClickException):   # click reports its usage errors itself (exit 2)
        raise
    except BaseException as exc:  # noqa: BLE001 - the CLI's last line of defence
        code, message = _classify(exc)
        close_progress(progress)
        _run_cleanup(cleanup)
        cleanup = ()
        if debug:
            traceback.print_exception(type(exc), exc, exc.__traceback__)
        if message is None:
            config_problems(exc)
        else:
            click.echo(message, err=True)
        sys.exit(code)
    finally:
        close_progress(progress)
        _run_cleanup(cleanup)


def _run_cleanup(cleanup):
    for fn in cleanup:
        try:
            fn()
        except Exception:  # noqa: BLE001 - cleanup after a failure must not mask it
            pass


def close_progress(progress):
    if progress is not None:
        progress.close()
