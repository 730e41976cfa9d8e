"""Read a bench configuration: YAML files, composition by ``extends``, overrides, validation.

Rules (the mkdocs pattern: read, merge overrides, validate, report every problem before stopping):

* Files are read with ``yaml.safe_load`` only. An unreadable file, a YAML syntax error (reported
  with line and column) or a top level that is not a mapping is a problem.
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
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import yaml
from pydantic import BaseModel, ValidationError

from ivdc_bench.config.schema import BenchConfig
from ivdc_bench.errors import ConfigError

__all__ = ["LoadedConfig", "load_config", "OVERRIDE_SOURCE", "EXTENDS_KEY"]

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


def load_config(path, overrides: Iterable[str] = ()) -> LoadedConfig:
    """Read, compose, override and validate a bench configuration file.

    Parameters
    ----------
    path : str or os.PathLike
        The top configuration file (YAML).
    overrides : iterable of str
        ``"dotted.key.path=value"`` strings applied last, in order; each value is parsed with
        ``yaml.safe_load`` (so ``road.mu=0.5`` sets a float, ``procedures.dlc=null`` removes the
        DLC section, ``procedures.swd.directions=[ccw]`` sets a list).

    Returns
    -------
    LoadedConfig

    Raises
    ------
    ivdc_bench.errors.ConfigError
        With one ``(file, key_path, message)`` problem per problem found in any file or override.
    """
    source = _display_path(Path(path))
    loader = _Loader()
    tree, provenance = loader.load_top(source)
    for item in overrides:
        loader.apply_override(tree, provenance, item)
    if loader.top_broken:
        raise ConfigError(loader.problems)
    config = loader.validate(tree, provenance, source)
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


class _Loader:
    """One load: the problems found so far, the files read, and where loading failed."""

    def __init__(self):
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
            text = path.read_text(encoding="utf-8")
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
            data = yaml.safe_load(text)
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
            elif isinstance(item, str) and path in SHORTHAND_PATHS:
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
            value = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            reason = getattr(exc, "problem", None) or str(exc)
            self.problem(OVERRIDE_SOURCE, parts, f"the value {text!r} is not valid YAML: {reason}")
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
            return BenchConfig.model_validate(tree)
        except ValidationError as exc:
            errors = exc.errors(include_url=False)
        for error in errors:
            loc = tuple(error["loc"])
            if error["type"] == "missing" and any(loc[: len(b)] == b for b in self.broken):
                continue  # the file that would have set it failed to load: already a problem
            file, keypath = self.charge(error, loc, prov, top)
            self.problem(file, keypath, _message(error, loc, keypath, file, prov))
        return None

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


def _message(error: dict, loc: KeyPath, charged: KeyPath, file: str, prov: dict) -> str:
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
        return "unknown key" + _suggestion(loc)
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


def _suggestion(loc: KeyPath) -> str:
    """``" (did you mean 'mass_kg'?)"`` for a misspelt key, or ``""``."""
    model = _model_at(loc[:-1])
    if model is None or not isinstance(loc[-1], str):
        return ""
    close = difflib.get_close_matches(loc[-1], list(model.model_fields), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _model_at(keypath: KeyPath):
    """The config model class found at ``keypath`` of :class:`BenchConfig`, or None."""
    model = BenchConfig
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
