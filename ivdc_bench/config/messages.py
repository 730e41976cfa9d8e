"""The loader's problems in the bench's words: key paths as text, values shortened, pydantic
errors rephrased (with the offending value, a suggestion for a misspelt key, and where the other
keys of a cross-field rule are set)."""

from __future__ import annotations

import difflib
import types
import typing
from typing import Any

import yaml
from pydantic import BaseModel

from ivdc_bench.config.schema import BenchConfig

__all__ = ["KeyPath", "dotted", "kind_of", "show", "related_paths", "validation_message"]

KeyPath = tuple  # of str (mapping keys) and int (list indices)


def dotted(keypath: KeyPath) -> str:
    """A key path as text: ``('procedures', 'swd', 'fixed_amplitudes_deg', 1)`` ->
    ``procedures.swd.fixed_amplitudes_deg[1]``."""
    text = ""
    for part in keypath:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


def kind_of(value: Any) -> str:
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


def show(value: Any, limit: int = 60) -> str:
    """A value for a message, shortened."""
    if isinstance(value, dict):
        return "a mapping"
    text = repr(value) if isinstance(value, str) else str(value)
    if isinstance(value, list):
        text = yaml.safe_dump(value, default_flow_style=True).strip()
    return text if len(text) <= limit else text[: limit - 3] + "..."


def related_paths(error: dict, loc: KeyPath) -> list[KeyPath]:
    """Key paths of the siblings a cross-field rule compared ``loc`` with."""
    related = (error.get("ctx") or {}).get("related", ())
    return [loc[:-1] + (key,) for key in related]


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
    """``0.0`` -> ``0``, ``0.375`` -> ``0.375``; anything else as :func:`show`."""
    if isinstance(value, float):
        return f"{value:g}"
    return show(value)


def validation_message(error: dict, loc: KeyPath, charged: KeyPath, file: str, prov: dict, root,
                       shorthand_paths) -> str:
    """A pydantic error in the bench's words, with the offending value.

    ``root`` is the model validated (:class:`BenchConfig` or a part's); at ``shorthand_paths`` a
    mapping may also be given as a path to a YAML file.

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
            for path in [loc] + related_paths(error, loc)
            if path != charged and path in prov and prov[path] != file
        ]
        return reason + (f" ({'; '.join(notes)})" if notes else "")
    if kind in _BOUNDS:
        name, op = _BOUNDS[kind]
        return f"must be {op} {_number(ctx.get(name))} (got {show(value)})"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')} (got {show(value)})"
    if kind == "too_short":
        return f"must have at least {ctx.get('min_length')} item(s) (got {show(value)})"
    if kind == "too_long":
        return f"must have at most {ctx.get('max_length')} item(s) (got {show(value)})"
    if kind == "string_too_short":
        return "must not be empty"
    if kind in _TYPE_MESSAGES:
        extra = ""
        if loc in shorthand_paths and kind in ("model_type", "model_attributes_type", "dict_type"):
            extra = " (or a path to a YAML file)"
        return f"{_TYPE_MESSAGES[kind]}{extra} (got {show(value)})"
    msg = str(error["msg"])
    return f"{msg[:1].lower()}{msg[1:]} (got {show(value)})"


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
