"""The command line: ``ivdc-bench`` (``python -m ivdc_bench.cli``); the commands are in ``commands``,
the console entry in ``entry``. ``cli`` and ``main`` are loaded on first use, so the console entry
runs before numpy is imported."""


def __getattr__(name):
    if name in ("cli", "main"):
        from . import commands

        return getattr(commands, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
