"""The command line: ``ivdc-bench`` (``python -m ivdc_bench.cli``); the commands are in ``commands``."""

from .commands import cli, main  # noqa: F401
