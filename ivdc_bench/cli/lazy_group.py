"""A click group whose subcommands named here are imported only when they are used.

``run`` needs none of ``tune``'s modules (the search space's models, the study's glue); importing
them with every command cost 26 ms and 47 ms of a ``run`` in two measurements on a loaded machine
(``python -X importtime``, the ``ivdc_bench.tuning`` modules' own times). ``ivdc-bench --help`` and
``ivdc-bench tune`` import them as before.
"""

from __future__ import annotations

import importlib

import click


class LazyGroup(click.Group):
    """``lazy_subcommands``: ``{name: "package.module:attribute"}``, each a click command loaded on
    first use (listed in ``--help`` in name order with the eager ones)."""

    def __init__(self, *args, lazy_subcommands=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.lazy_subcommands = dict(lazy_subcommands or {})

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(self.lazy_subcommands))

    def get_command(self, ctx, cmd_name):
        if cmd_name in self.lazy_subcommands and cmd_name not in self.commands:
            module, _, attribute = self.lazy_subcommands[cmd_name].partition(":")
            self.add_command(getattr(importlib.import_module(module), attribute), cmd_name)
        return super().get_command(ctx, cmd_name)
