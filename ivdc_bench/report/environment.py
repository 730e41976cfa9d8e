"""The Jinja2 environment of the report's and the comparison's templates (``templates/``).

Autoescaping is on (names and descriptions come from a user's YAML), an undefined name is an
error, and compiled templates are kept in the bench's cache (``<cache root>/templates``).
"""

from __future__ import annotations

from typing import Optional

from jinja2 import Environment, FileSystemBytecodeCache, PackageLoader, StrictUndefined

from .._kernels.cache import cache_root


class _TemplateCache(FileSystemBytecodeCache):
    """Jinja2's compiled templates on disk (compiling the templates is a part of every report worth
    saving: docs/developing.md, "Report timings"). Keyed by Jinja2 on each template's name and source checksum, so an
    edited template compiles afresh; a cache that cannot be written is skipped, never an error."""

    def dump_bytecode(self, bucket) -> None:
        try:
            super().dump_bytecode(bucket)
        except OSError:
            pass

    def load_bytecode(self, bucket) -> None:
        try:
            super().load_bytecode(bucket)
        except Exception:   # unreadable, truncated or garbled (pickle, marshal): compile instead
            bucket.reset()


def _template_cache() -> Optional[FileSystemBytecodeCache]:
    """The compiled-template cache (``<cache root>/templates``), or None when it cannot be made."""
    directory = cache_root() / "templates"
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return _TemplateCache(str(directory), "ivdc-bench-%s.jinja")


def environment() -> Environment:
    """The Jinja2 environment of the package's templates (the report's, the comparison's):
    autoescaping on, undefined names an error, compiled templates cached on disk."""
    return Environment(loader=PackageLoader("ivdc_bench.report", "templates"), autoescape=True,
                       undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
                       bytecode_cache=_template_cache())
