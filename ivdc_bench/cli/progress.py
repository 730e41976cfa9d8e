"""The progress a running command prints on stderr."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click


def first_compile() -> bool:
    """True when the compiled loop has no cache for this source yet (its first run compiles).

    numba keeps one cache folder per source file (``loop.advance._cache._cache_path``); another
    checkout's cache does not count. Without that attribute (another numba), any cached loop does.
    """
    from .._kernels import cache as _cache
    from .._kernels import jit as _jit

    if _jit.NO_JIT:
        return False
    try:
        from ..sim import loop

        folder = Path(loop.advance._cache._cache_path)
    except (AttributeError, ImportError):
        return not any(_cache.cache_dir().rglob("loop.advance*.nbi"))
    return not any(folder.glob("loop.advance*.nbi"))


class Progress:
    """Progress on stderr.

    On a terminal a progress bar per procedure (tqdm: runs done of the procedure's runs, rate,
    ETA); off a terminal (a CI log) one line when a procedure starts, with its number of runs,
    and one when it ends, with its key figure and its time; a line when the compiled loop is
    compiled (first use of this source on a machine) and when that is done, and a line when the
    report is rendered. ``quiet``: nothing; ``verbose``: a line per run after each procedure.
    Runs of a batch advance together, so "runs done" counts run-equivalents of work.
    """

    def __init__(self, quiet, verbose=False, stream=None):
        self.quiet, self.verbose = quiet, verbose and not quiet
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty()
        self.current = None
        self.total = 0          # runs of the current procedure announced so far
        self.bar = None
        self.t0 = time.perf_counter()
        self.compiling = not quiet and first_compile()
        self.announced = False
        self.started = None     # the procedure whose start line is printed (off a terminal)

    def _echo(self, text):
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            click.echo(text, file=self.stream)

    def _start(self, name):
        self._finish_bar()
        self.current, self.total = name, 0

    def runs(self, name, n):
        """``n`` more runs of procedure ``name`` are about to be simulated."""
        if self.quiet:
            return
        if name != self.current:
            self._start(name)
        self.total += int(n)
        if self.bar is not None:
            self.bar.total = self.total
            self.bar.refresh()

    def __call__(self, name, fraction):
        if self.quiet:
            return
        if self.compiling and not self.announced:
            self.announced = True
            self._echo("  compiling the simulation loop (first use of this source on this machine, about 15 s; "
                       "cached after)")
        if name != self.current:
            self._start(name)
        if not self.tty:
            if self.started != name:
                self.started = name
                self._echo(f"  {name}: running" + (f", {self.total} runs" if self.total else ""))
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total or 100, desc=f"  {name}", unit=" runs" if self.total else "%",
                            file=self.stream, leave=False, dynamic_ncols=True,
                            bar_format="{desc}: {n:.0f}/{total:.0f}{unit} |{bar}| {rate_fmt} ETA {remaining}")
        target = fraction * (self.total or 100)
        if target > self.bar.n:
            self.bar.update(target - self.bar.n)

    def done(self, name, seconds, line, run_lines=()):
        """A procedure finished in ``seconds`` with its key figure ``line`` (and, verbose, a line per run)."""
        if self.quiet:
            return
        self._finish_bar()
        n = self.total if self.current == name else 0
        self.current, self.total = None, 0
        if self.compiling:
            self.compiling = False
            self._echo(f"  compiled the simulation loop ({time.perf_counter() - self.t0:.1f} s)")
        runs = f", {n} run{'' if n == 1 else 's'}" if n else ""
        self._echo(f"  {name}: done in {seconds:.1f} s{runs}" + (f": {line}" if line else ""))
        if self.verbose:
            for text in run_lines:
                self._echo(f"    {text}")

    def report(self, started: bool, seconds=None):
        """The report is being rendered (``started``), or was, in ``seconds``."""
        if self.quiet:
            return
        self._finish_bar()
        self._echo("  report: rendering" if started else f"  report: done in {seconds:.1f} s")

    def _finish_bar(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def close(self):
        self._finish_bar()
        self.current = None
