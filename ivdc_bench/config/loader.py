"""Read a bench configuration: YAML files, composition by ``extends``, overrides, validation.

Rules (the mkdocs pattern: read, merge overrides, validate, report every problem before stopping):

* Files are read only when they are regular files of at most :data:`MAX_FILE_BYTES` (a FIFO or a
  device is refused without being opened), as YAML with plain tags only (str, int, float, bool,
  null, mappings, sequences: ``!!set``, ``!!binary``, ``!!timestamp``, python tags are refused;
  dates stay strings), no duplicate key, at most :data:`MAX_DEPTH` levels of nesting and
  :data:`MAX_NODES` nodes after alias expansion (an alias bomb is refused before it expands). An
  unreadable file, a YAML syntax error (reported with line and column) or a top level that is
  not a mapping is a problem; a message never quotes the file's content.
* ``extends`` may name files in the top config's folder (and below), the working directory (and
  below) and the shipped ``configs/``; others only with ``allow_outside`` (``--allow-outside``).
  The same holds for ``output.directory`` (relative, no ``..``).
* Numbers are numbers: a boolean or a string where the schema wants a number is a problem (no
  coercion of ``true`` to 1.0 or ``"0.5"`` to 0.5). Every number has a physical range and the
  whole config a bound on its work and memory (:mod:`ivdc_bench.config.limits`).
* Any mapping may carry ``extends: <path>`` or ``extends: [<path>, ...]``, relative to the file in
  which it appears. The referenced files (which may extend others in turn; cycles are problems)
  are deep-merged in order underneath the mapping, then the mapping's own keys override them.
  Mappings merge recursively; lists and scalars replace.
* A plain string where a mapping is expected for ``vehicle``, ``controller`` or
  ``controller.gains`` is shorthand for ``{extends: <that path>}``.
* Overrides (``"dotted.key=value"``, the CLI's ``--set``; the value is parsed by
  ``yaml.safe_load``) are merged last, as if they came from a file named ``--set`` in the current
  directory (so a path given to ``--set controller.gains=...`` is relative to the working
  directory).
* The loader remembers which file set every leaf key last, so each validation problem names the
  file that set the bad key; a missing key is charged to the file that holds the enclosing
  mapping.
* Every problem of every file is collected and raised at once as
  :class:`ivdc_bench.errors.ConfigError`.
"""

from __future__ import annotations

import copy
import difflib
import os
import re
import stat
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import yaml
from pydantic import BaseModel, ValidationError

from ivdc_bench.config import limits
from ivdc_bench.config.schema import BenchConfig
from ivdc_bench.config.schema_controller import ControllerConfig
from ivdc_bench.config.schema_vehicle import VehicleConfig
from ivdc_bench.errors import ConfigError

__all__ = ["LoadedConfig", "load_config", "load_part", "part_kind", "OVERRIDE_SOURCE", "EXTENDS_KEY",
           "parse_yaml"]

#: Largest config file read [bytes].
MAX_FILE_BYTES = 2**20
#: Deepest nesting of mappings and lists in one YAML document.
MAX_DEPTH = 50
#: Most nodes of one YAML document after alias expansion.
MAX_NODES = 10_000
#: The shipped configs (present in a source checkout).
SHIPPED_CONFIGS = Path(__file__).resolve().parents[2] / "configs"
#: Files that may be validated alone (``ivdc-bench validate vehicles/x.yaml``).
PARTS = {"vehicle": VehicleConfig, "controller": ControllerConfig}

# Name under which problems of a ``--set`` override are reported.
OVERRIDE_SOURCE = "--set"

# The composition key; it may appear in any mapping.
EXTENDS_KEY = "extends"

# Key paths at which a plain string stands for ``{extends: <string>}``.
SHORTHAND_PATHS = frozenset({("vehicle",), ("controller",), ("controller", "gains")})

KeyPath = tuple  # of str (mapping keys) and int (list indices)


@dataclass(frozen=True)
class LoadedConfig:
    """A validated bench configuration and where it came from.

    Attributes
    ----------
    config : BenchConfig
        The validated, frozen configuration model.
    resolved : dict
        The merged configuration (every ``extends`` expanded, overrides applied) as a plain,
        JSON-serialisable dict of what the files say; keys left to their defaults are absent
        (``config.model_dump(mode="json")`` gives the dict with the defaults filled in).
    source : pathlib.Path
        The top configuration file.
    files : tuple of pathlib.Path
        Every file read, in the order first read (the top file first).
    """

    config: BenchConfig
    resolved: dict
    source: Path
    files: tuple[Path, ...]


def load_config(path, overrides: Iterable[str] = (), allow_outside: bool = False) -> LoadedConfig:
    """Read, compose, override and validate a bench configuration file.

    Parameters
    ----------
    path : str or os.PathLike
        The top configuration file (YAML).
    overrides : iterable of str
        ``"dotted.key.path=value"`` strings applied last, in order; each value is parsed with
        ``yaml.safe_load`` (so ``road.mu=0.5`` sets a float, ``procedures.dlc=null`` removes the
        DLC section, ``procedures.swd.directions=[ccw]`` sets a list).
    allow_outside : bool
        Let ``extends`` and ``output.directory`` name paths outside the allowed folders.

    Returns
    -------
    LoadedConfig

    Raises
    ------
    ivdc_bench.errors.ConfigError
        With one ``(file, key_path, message)`` problem per problem found in any file or override.
    """
    return _load(path, overrides, allow_outside, BenchConfig)


def load_part(path, kind: str, overrides: Iterable[str] = (), allow_outside: bool = False) -> LoadedConfig:
    """Read and validate a vehicle or a controller file alone (``kind`` ``"vehicle"`` or
    ``"controller"``), with ``extends`` and overrides as :func:`load_config`."""
    if kind not in PARTS:
        raise ConfigError([(str(path), "", f"unknown kind {kind!r}: one of bench, {', '.join(PARTS)}")])
    return _load(path, overrides, allow_outside, PARTS[kind])


def part_kind(path) -> str:
    """``"bench"``, ``"vehicle"`` or ``"controller"``: what the file at ``path`` is, by its keys
    (``"bench"`` when it cannot be read: :func:`load_config` then reports why)."""
    loader = _Loader()
    data = loader.read(_display_path(Path(path)))
    if not isinstance(data, dict):
        return "bench"
    keys = set(data) - {EXTENDS_KEY}
    scores = {kind: len(keys & set(model.model_fields)) for kind, model in PARTS.items()}
    scores["bench"] = len(keys & set(BenchConfig.model_fields))
    best = max(scores, key=lambda k: (scores[k], k == "bench"))
    return best if scores[best] else "bench"


def _load(path, overrides, allow_outside, model) -> LoadedConfig:
    source = _display_path(Path(path))
    loader = _Loader(model, allow_outside, source)
    tree, provenance = loader.load_top(source)
    for item in overrides:
        loader.apply_override(tree, provenance, item)
    if loader.top_broken:
        raise ConfigError(loader.problems)
    loader.check_strict(tree, provenance, source)
    config = loader.validate(tree, provenance, source)
    if config is not None:
        loader.check_limits(config, provenance, source)
    if loader.problems or config is None:
        raise ConfigError(loader.problems)
    return LoadedConfig(
        config=config,
        resolved=copy.deepcopy(tree),
        source=source,
        files=tuple(loader.files),
    )


# --------------------------------------------------------------------------------------------
# Reading and composition
# --------------------------------------------------------------------------------------------


def _display_path(path: Path) -> Path:
    """The path as the user would write it: normalised (``a/b/../c`` -> ``a/c``), not resolved."""
    return Path(os.path.normpath(path))


def _dotted(keypath: KeyPath) -> str:
    """A key path as text: ``('procedures', 'swd', 'fixed_amplitudes_deg', 1)`` ->
    ``procedures.swd.fixed_amplitudes_deg[1]``."""
    text = ""
    for part in keypath:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


def _kind(value: Any) -> str:
    """A short English name of a YAML value's type, for messages."""
    if value is None:
        return "null (an empty document)"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    return f"a {type(value).__name__}"


def _show(value: Any, limit: int = 60) -> str:
    """A value for a message, shortened."""
    if isinstance(value, dict):
        return "a mapping"
    text = repr(value) if isinstance(value, str) else str(value)
    if isinstance(value, list):
        text = yaml.safe_dump(value, default_flow_style=True).strip()
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _merge(base: dict, base_prov: dict, over: dict, over_prov: dict, keypath: KeyPath) -> None:
    """Deep-merge ``over`` into ``base`` in place, moving provenance along.

    Mappings merge key by key; any other value (list, scalar, or a mapping meeting a non-mapping)
    replaces what was there, and the provenance of the replaced subtree is dropped.
    """
    for key, value in over.items():
        path = keypath + (key,)
        if isinstance(base.get(key), dict) and isinstance(value, dict):
            _merge(base[key], base_prov, value, over_prov, path)
            continue
        n = len(path)
        for stale in [p for p in base_prov if p[:n] == path]:
            del base_prov[stale]
        base[key] = value
        base_prov.update({p: f for p, f in over_prov.items() if p[:n] == path})
    if keypath in over_prov:
        base_prov[keypath] = over_prov[keypath]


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
                    raise YamlInputError(f"duplicate key {_show(key, 40)} at line {line}")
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


def _read_bounded(path: Path) -> str:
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


def config_tree(top: Path) -> Path:
    """The folder tree a config may extend within: its nearest enclosing folder named ``configs``
    (a study in ``configs/studies/`` extends ``../fmvss126.yaml``), else its own folder."""
    folder = Path(top).resolve().parent
    for candidate in (folder, *folder.parents):
        if candidate.name == "configs":
            return candidate
    return folder


def _under(path: Path, roots) -> bool:
    return any(path == r or path.is_relative_to(r) for r in roots)


class _Loader:
    """One load: the problems found so far, the files read, and where loading failed."""

    def __init__(self, model=BenchConfig, allow_outside: bool = False, top: Path | None = None):
        self.model = model
        kind = next((k for k, m in PARTS.items() if m is model), None)
        self.shorthand = (SHORTHAND_PATHS if kind is None else
                          frozenset(p[1:] for p in SHORTHAND_PATHS if len(p) > 1 and p[0] == kind))
        self.allow_outside = allow_outside
        roots = [Path.cwd().resolve(), SHIPPED_CONFIGS]
        if top is not None:
            roots.insert(0, config_tree(top))
        self.roots = tuple(roots)
        self.problems: list[tuple[str, str, str]] = []
        self.files: list[Path] = []
        self.broken: list[KeyPath] = []  # mappings whose extended content could not be loaded
        self.top_broken = False
        # How far each file is from the user: --set -1, the top file 0, what it extends 1, ...
        self.depth: dict[str, int] = {OVERRIDE_SOURCE: -1}

    def problem(self, file, keypath: KeyPath, message: str) -> None:
        self.problems.append((str(file), _dotted(keypath), message))

    # -- files ---------------------------------------------------------------------------------

    def read(self, path: Path, referrer: tuple[str, KeyPath] | None = None):
        """Parse one YAML file whose top level must be a mapping; None (problem recorded) if not.

        A file that cannot be opened is charged to the key that references it (``referrer``), or
        to the file itself for the top file.
        """
        try:
            text = _read_bounded(path)
        except UnicodeDecodeError:
            self.problem(path, (), "not a YAML file: the content is not UTF-8 text")
            return None
        except OSError as exc:
            reason = exc.strerror or str(exc)
            if referrer is None:
                self.problem(path, (), f"cannot read the file: {reason}")
            else:
                self.problem(referrer[0], referrer[1], f"cannot read {path}: {reason}")
            return None
        if path not in self.files:
            self.files.append(path)
        try:
            data = parse_yaml(text)
        except YamlInputError as exc:
            self.problem(path, (), f"refused YAML: {exc}")
            return None
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
            what = exc.problem or exc.context or "invalid YAML"
            self.problem(path, (), f"YAML syntax error{where}: {what}")
            return None
        except yaml.YAMLError as exc:
            self.problem(path, (), f"not a YAML file: {exc}")
            return None
        if not isinstance(data, dict):
            self.problem(path, (), f"the top level must be a mapping of keys, got {_kind(data)}")
            return None
        return data

    def load_top(self, path: Path) -> tuple[dict, dict]:
        data = self.read(path)
        if data is None:
            self.top_broken = True
            return {}, {}
        chain = ((path.resolve(), path),)
        self.depth[str(path)] = 0
        return self.resolve_mapping(data, str(path), path.parent, (), chain)

    def extend(self, value, prov, ref, file, base_dir, keypath, chain, where) -> None:
        """Merge the file ``ref`` (relative to ``base_dir``) under the mapping at ``keypath``."""
        target = _display_path(base_dir / ref)
        resolved = target.resolve()
        if not self.allow_outside and not _under(resolved, self.roots):
            self.problem(file, where, f"{ref!r} is outside the config's folder, the working directory and the "
                                      "shipped configs/ (not read; --allow-outside allows it)")
            self.broken.append(keypath)
            return
        if any(resolved == seen for seen, _ in chain):
            loop = " -> ".join(str(shown) for _, shown in chain) + f" -> {target}"
            self.problem(file, where, f"extends cycle: {loop}")
            self.broken.append(keypath)
            return
        data = self.read(target, referrer=(file, where))
        if data is None:
            self.broken.append(keypath)
            return
        self.depth[str(target)] = min(self.depth.get(str(target), len(chain)), len(chain))
        chain = chain + ((resolved, target),)
        base, base_prov = self.resolve_mapping(data, str(target), target.parent, keypath, chain)
        _merge(value, prov, base, base_prov, keypath)

    def resolve_mapping(self, mapping, file, base_dir, keypath, chain) -> tuple[dict, dict]:
        """Expand every ``extends`` in ``mapping`` (found in ``file``, at ``keypath``).

        Returns the composed mapping and its provenance: key path -> file, for every leaf, and
        for every mapping that has keys of its own in the file that set it last.
        """
        value: dict = {}
        prov: dict = {}
        if EXTENDS_KEY in mapping:
            refs = mapping[EXTENDS_KEY]
            where = keypath + (EXTENDS_KEY,)
            if isinstance(refs, str):
                refs = [refs]
            if not isinstance(refs, list) or not all(isinstance(r, str) and r for r in refs):
                self.problem(
                    file,
                    where,
                    f"must be a path or a list of paths to YAML files (got {_show(refs)})",
                )
                self.broken.append(keypath)
                refs = []
            for ref in refs:
                self.extend(value, prov, ref, file, base_dir, keypath, chain, where)

        own: dict = {}
        own_prov: dict = {}
        for key, item in mapping.items():
            if key == EXTENDS_KEY:
                continue
            if not isinstance(key, str):
                self.problem(file, keypath, f"keys must be strings (got {_show(key)})")
                continue
            path = keypath + (key,)
            if isinstance(item, dict):
                item, item_prov = self.resolve_mapping(item, file, base_dir, path, chain)
            elif isinstance(item, str) and path in self.shorthand:
                shorthand: dict = {}
                item_prov = {}
                self.extend(shorthand, item_prov, item, file, base_dir, path, chain, path)
                item = shorthand
            elif isinstance(item, list):
                item = [
                    self.resolve_mapping(e, file, base_dir, path + (i,), chain)[0]
                    if isinstance(e, dict)
                    else e
                    for i, e in enumerate(item)
                ]
                item_prov = {path: file}
            else:
                item_prov = {path: file}
            own[key] = item
            own_prov.update(item_prov)
        if own:
            own_prov[keypath] = file
        _merge(value, prov, own, own_prov, keypath)
        return value, prov

    # -- overrides -----------------------------------------------------------------------------

    def apply_override(self, tree: dict, prov: dict, item) -> None:
        """Merge one ``"dotted.key=value"`` override into ``tree``."""
        if not isinstance(item, str) or "=" not in item:
            self.problem(OVERRIDE_SOURCE, (), f"expected KEY=VALUE, got {_show(item)}")
            return
        key, _, text = item.partition("=")
        parts = tuple(p.strip() for p in key.split("."))
        if not all(parts):
            self.problem(
                OVERRIDE_SOURCE, (), f"bad key path {key.strip()!r} in {item!r}: expected a.b.c"
            )
            return
        try:
            value = parse_yaml(text)
        except YamlInputError as exc:
            self.problem(OVERRIDE_SOURCE, parts, f"refused value: {exc}")
            return
        except yaml.YAMLError as exc:
            reason = getattr(exc, "problem", None) or str(exc)
            self.problem(OVERRIDE_SOURCE, parts, f"the value {_show(text)} is not valid YAML: {reason}")
            return
        nested = value
        for part in reversed(parts):
            nested = {part: nested}
        over, over_prov = self.resolve_mapping(nested, OVERRIDE_SOURCE, Path.cwd(), (), ())
        for depth in range(len(parts)):
            over_prov.pop(parts[:depth], None)  # an override does not hold the enclosing mappings
        _merge(tree, prov, over, over_prov, ())

    # -- validation ----------------------------------------------------------------------------

    def validate(self, tree: dict, prov: dict, top: Path) -> BenchConfig | None:
        """Validate ``tree``; every error becomes a problem charged to the file that set the key."""
        try:
            return self.model.model_validate(tree)
        except ValidationError as exc:
            errors = exc.errors(include_url=False)
        except RecursionError:
            self.problem(top, (), f"nested deeper than {MAX_DEPTH} levels")
            return None
        for error in errors:
            loc = tuple(error["loc"])
            if error["type"] == "missing" and any(loc[: len(b)] == b for b in self.broken):
                continue  # the file that would have set it failed to load: already a problem
            file, keypath = self.charge(error, loc, prov, top)
            self.problem(file, keypath, _message(error, loc, keypath, file, prov, self.model))
        return None

    def check_strict(self, tree: dict, prov: dict, top: Path) -> None:
        """A boolean or a string where the schema wants a number is a problem (no coercion)."""
        for loc in _coerced_numbers(tree, self.model, ()):
            self.problem(_source_of(loc, prov, top), loc,
                         f"must be a number, not {_kind(_get(tree, loc))} (got {_show(_get(tree, loc))})")

    def check_limits(self, config, prov: dict, top: Path) -> None:
        """Physical ranges of every number, the work bound, and where output may go."""
        reported = {p[1] for p in self.problems}
        for loc, message in limits.range_problems(config.model_dump()):
            if _dotted(loc) not in reported:
                self.problem(_source_of(loc, prov, top), loc, message)
        if not isinstance(config, BenchConfig):
            return
        overridden = OVERRIDE_SOURCE in prov.values()
        for loc, message in limits.work_problems(config):
            # The work is every key's product: charged to --set when the user overrode anything.
            self.problem(OVERRIDE_SOURCE if overridden else str(top), loc, message)
        out = config.output.directory
        if out is not None and not self.allow_outside and (Path(out).is_absolute() or ".." in Path(out).parts):
            loc = ("output", "directory")
            self.problem(_source_of(loc, prov, top), loc,
                         f"must be a relative path without '..' (got {_show(out)}; -o DIR or --allow-outside "
                         "writes elsewhere)")

    def charge(self, error: dict, loc: KeyPath, prov: dict, top: Path) -> tuple[str, KeyPath]:
        """The file and key a validation error is charged to.

        Normally ``loc`` and the file that set it last (or that holds its mapping, for a missing
        key). A rule that compares the key with siblings (``ctx["related"]``) is charged to
        whichever of the keys was set in the file closest to the user (``--set``, then the top
        file, then what it extends, ...): the key the user most likely just edited.
        """
        own = _source_of(loc, prov, top)
        if error["type"] != "cross_field":
            return own, loc
        candidates = [(own, loc)] + [
            (prov[p], p) for p in _related_paths(error, loc) if p in prov
        ]
        return min(candidates, key=lambda c: self.depth.get(c[0], len(self.depth)))


def _get(tree, loc):
    for part in loc:
        tree = tree[part]
    return tree


_NUMBER_TYPES = (float, int)


def _annotation_parts(annotation):
    """``(origin, args)`` of ``annotation`` with ``Annotated`` removed."""
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    return typing.get_origin(annotation), typing.get_args(annotation), annotation


def _coerced_numbers(value, annotation, loc) -> list:
    """Key paths in ``value`` where ``annotation`` wants a number and finds a bool or a string."""
    origin, args, bare = _annotation_parts(annotation)
    if isinstance(bare, type) and issubclass(bare, BaseModel):
        if not isinstance(value, dict):
            return []
        out = []
        for key, item in value.items():
            field = bare.model_fields.get(key) if isinstance(key, str) else None
            if field is not None:
                out += _coerced_numbers(item, field.annotation, loc + (key,))
        return out
    if origin in (typing.Union, types.UnionType):
        if value is None:
            return []
        options = [a for a in args if a is not type(None)]
        if any(_annotation_parts(a)[2] is str for a in options):
            return []
        for option in options:
            if _annotation_parts(option)[2] in _NUMBER_TYPES or not isinstance(value, (bool, str)):
                found = _coerced_numbers(value, option, loc)
                if found or _annotation_parts(option)[2] in _NUMBER_TYPES:
                    return found
        return []
    if origin in (list, tuple) and isinstance(value, list):
        out = []
        for i, item in enumerate(value):
            if origin is tuple and args and args[-1] is not Ellipsis:
                if i >= len(args):
                    break
                element = args[i]
            else:
                element = args[0] if args else Any
            out += _coerced_numbers(item, element, loc + (i,))
        return out
    if bare in _NUMBER_TYPES and (isinstance(value, bool) or (isinstance(value, str) and _numeric_text(value))):
        return [loc]   # a string that is no number at all is the schema's own error
    return []


def _numeric_text(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _related_paths(error: dict, loc: KeyPath) -> list[KeyPath]:
    """Key paths of the siblings a cross-field rule compared ``loc`` with."""
    related = (error.get("ctx") or {}).get("related", ())
    return [loc[:-1] + (key,) for key in related]


def _source_of(loc: KeyPath, prov: dict, top: Path) -> str:
    """The file that set ``loc`` last, else the one holding its closest enclosing mapping, else
    the top file."""
    for n in range(len(loc), -1, -1):
        if loc[:n] in prov:
            return prov[loc[:n]]
    return str(top)


# --------------------------------------------------------------------------------------------
# Messages
# --------------------------------------------------------------------------------------------

_BOUNDS = {
    "greater_than": ("gt", ">"),
    "greater_than_equal": ("ge", ">="),
    "less_than": ("lt", "<"),
    "less_than_equal": ("le", "<="),
}

_TYPE_MESSAGES = {
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "finite_number": "must be a finite number",
    "int_type": "must be an integer",
    "int_parsing": "must be an integer",
    "int_from_float": "must be an integer",
    "bool_type": "must be true or false",
    "bool_parsing": "must be true or false",
    "string_type": "must be a string",
    "list_type": "must be a list",
    "tuple_type": "must be a list",
    "dict_type": "must be a mapping",
    "model_type": "must be a mapping",
    "model_attributes_type": "must be a mapping",
}


def _number(value: Any) -> str:
    """``0.0`` -> ``0``, ``0.375`` -> ``0.375``; anything else as :func:`_show`."""
    if isinstance(value, float):
        return f"{value:g}"
    return _show(value)


def _message(error: dict, loc: KeyPath, charged: KeyPath, file: str, prov: dict, root=BenchConfig) -> str:
    """A pydantic error in the bench's words, with the offending value.

    For a cross-field rule, the message says where the other keys of the rule are set when that
    is not ``file``.
    """
    kind = error["type"]
    ctx = error.get("ctx") or {}
    value = error.get("input")
    if kind == "missing":
        return "field required"
    if kind == "extra_forbidden":
        return "unknown key" + _suggestion(loc, root)
    if kind == "cross_field":
        reason = str(ctx.get("reason", error["msg"]))
        notes = [
            f"{path[-1]} is set in {prov[path]}"
            for path in [loc] + _related_paths(error, loc)
            if path != charged and path in prov and prov[path] != file
        ]
        return reason + (f" ({'; '.join(notes)})" if notes else "")
    if kind in _BOUNDS:
        name, op = _BOUNDS[kind]
        return f"must be {op} {_number(ctx.get(name))} (got {_show(value)})"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')} (got {_show(value)})"
    if kind == "too_short":
        return f"must have at least {ctx.get('min_length')} item(s) (got {_show(value)})"
    if kind == "too_long":
        return f"must have at most {ctx.get('max_length')} item(s) (got {_show(value)})"
    if kind == "string_too_short":
        return "must not be empty"
    if kind in _TYPE_MESSAGES:
        extra = ""
        if loc in SHORTHAND_PATHS and kind in ("model_type", "model_attributes_type", "dict_type"):
            extra = " (or a path to a YAML file)"
        return f"{_TYPE_MESSAGES[kind]}{extra} (got {_show(value)})"
    msg = str(error["msg"])
    return f"{msg[:1].lower()}{msg[1:]} (got {_show(value)})"


def _suggestion(loc: KeyPath, root=BenchConfig) -> str:
    """``" (did you mean 'mass_kg'?)"`` for a misspelt key, or ``""``."""
    model = _model_at(loc[:-1], root)
    if model is None or not isinstance(loc[-1], str):
        return ""
    close = difflib.get_close_matches(loc[-1], list(model.model_fields), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _model_at(keypath: KeyPath, root=BenchConfig):
    """The config model class found at ``keypath`` of ``root`` (:class:`BenchConfig`), or None."""
    model = root
    for part in keypath:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return None
        model = _model_in(field.annotation)
        if model is None:
            return None
    return model


def _model_in(annotation):
    """The BaseModel subclass in ``annotation`` (``M`` or ``M | None``), or None."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        for arg in typing.get_args(annotation):
            found = _model_in(arg)
            if found is not None:
                return found
    return None
