"""Safe reading of one YAML config file: regular files, a size bound, plain tags, no duplicate keys,
bounded nesting and alias expansion.

Files are read only when they are regular files of at most :data:`MAX_FILE_BYTES` (a FIFO or a
device is refused without being opened), as YAML with plain tags only (str, int, float, bool,
null, mappings, sequences: ``!!set``, ``!!binary``, ``!!timestamp``, python tags are refused;
dates stay strings), no duplicate key, at most :data:`MAX_DEPTH` levels of nesting and
:data:`MAX_NODES` nodes after alias expansion (an alias bomb is refused before it expands).
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

import yaml

from ivdc_bench.config.messages import show

__all__ = ["MAX_FILE_BYTES", "MAX_DEPTH", "MAX_NODES", "YamlInputError", "parse_yaml", "read_bounded"]

#: Largest config file read [bytes].
MAX_FILE_BYTES = 2**20
#: Deepest nesting of mappings and lists in one YAML document.
MAX_DEPTH = 50
#: Most nodes of one YAML document after alias expansion.
MAX_NODES = 10_000


class YamlInputError(ValueError):
    """A YAML text the bench refuses (a tag, a duplicate key, too deep, too many nodes)."""


_PLAIN_TAGS = frozenset(f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null", "map", "seq"))


class _PlainLoader(yaml.SafeLoader):
    """SafeLoader without dates (a date stays a string) and with duplicate keys refused."""

    yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:timestamp"]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key = self.construct_scalar(key_node)
                if key in seen:
                    line = key_node.start_mark.line + 1
                    raise YamlInputError(f"duplicate key {show(key, 40)} at line {line}")
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


# YAML 1.2 floats without a dot (``1e-3``), which YAML 1.1 reads as strings.
_PlainLoader.add_implicit_resolver("tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9]+[eE][-+]?[0-9]+$"),
                                   list("-+0123456789"))


def _check_nodes(root) -> None:
    """Refuse non-plain tags, recursive aliases, nesting deeper than MAX_DEPTH and more than
    MAX_NODES nodes after alias expansion (counted without expanding)."""
    size: dict[int, int] = {}
    active: set[int] = set()

    def visit(node, depth) -> int:
        if depth > MAX_DEPTH:
            raise YamlInputError(f"nested deeper than {MAX_DEPTH} levels")
        if node.tag not in _PLAIN_TAGS:
            raise YamlInputError(f"the tag {node.tag!r} at line {node.start_mark.line + 1} is not allowed "
                                 "(plain YAML only: strings, numbers, booleans, null, mappings, lists)")
        key = id(node)
        if key in size:
            return size[key]
        if key in active:
            raise YamlInputError(f"recursive alias at line {node.start_mark.line + 1}")
        active.add(key)
        n = 1
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                n += visit(k, depth + 1) + visit(v, depth + 1)
        elif isinstance(node, yaml.SequenceNode):
            for v in node.value:
                n += visit(v, depth + 1)
        active.discard(key)
        size[key] = n
        if n > MAX_NODES:
            raise YamlInputError(f"more than {MAX_NODES} nodes after alias expansion")
        return n

    visit(root, 0)


def parse_yaml(text: str):
    """Parse one YAML document with plain tags only, bounded (see the module docstring).

    Raises :class:`yaml.YAMLError` for a syntax error and :class:`YamlInputError` for what the
    bench refuses.
    """
    loader = _PlainLoader(text)
    try:
        try:
            node = loader.get_single_node()
        except RecursionError:
            raise YamlInputError(f"nested deeper than {MAX_DEPTH} levels") from None
        if node is None:
            return None
        _check_nodes(node)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def read_bounded(path: Path) -> str:
    """The UTF-8 text of ``path`` when it is a regular file of at most MAX_FILE_BYTES.

    Raises OSError (``strerror`` says why) or UnicodeDecodeError; a FIFO or device is never opened.
    """
    st = os.stat(path)
    if not stat.S_ISREG(st.st_mode):
        what = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file (a device, FIFO or socket)"
        raise OSError(0, what)
    if st.st_size > MAX_FILE_BYTES:
        raise OSError(0, f"larger than {MAX_FILE_BYTES // 1024} KiB")
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as f:
        data = f.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise OSError(0, f"larger than {MAX_FILE_BYTES // 1024} KiB")
    text = data.decode("utf-8")
    return text[1:] if text.startswith("\ufeff") else text
