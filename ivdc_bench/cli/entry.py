"""The console entry point (``ivdc-bench``, ``python -m ivdc_bench.cli``): the process's settings
that must come before numpy is imported, then :func:`ivdc_bench.cli.commands.main`.

OpenBLAS to one thread unless the user set its count: the bench's linear algebra is a few small
matrices (the S7.6 fit, the bicycle's), for which OpenBLAS's worker threads only spin on the cores
the simulation's threads want (its ``blas_thread_server`` took 5.8 % of a default run's CPU samples
by ``perf``). Only the console process: importing the package sets nothing.
"""

from __future__ import annotations

import os


def main() -> None:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from .commands import main as run_command_line

    run_command_line()
