"""Numbers are numbers: where the schema wants a number, a boolean or a numeric string is found
here before pydantic would coerce it (``true`` to 1.0, ``"0.5"`` to 0.5)."""

from __future__ import annotations

import types
import typing
from typing import Any

from pydantic import BaseModel

__all__ = ["coerced_numbers", "value_at"]


def value_at(tree, loc):
    for part in loc:
        tree = tree[part]
    return tree


_NUMBER_TYPES = (float, int)


def _annotation_parts(annotation):
    """``(origin, args)`` of ``annotation`` with ``Annotated`` removed."""
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    return typing.get_origin(annotation), typing.get_args(annotation), annotation


def coerced_numbers(value, annotation, loc) -> list:
    """Key paths in ``value`` where ``annotation`` wants a number and finds a bool or a string."""
    origin, args, bare = _annotation_parts(annotation)
    if isinstance(bare, type) and issubclass(bare, BaseModel):
        if not isinstance(value, dict):
            return []
        out = []
        for key, item in value.items():
            field = bare.model_fields.get(key) if isinstance(key, str) else None
            if field is not None:
                out += coerced_numbers(item, field.annotation, loc + (key,))
        return out
    if origin in (typing.Union, types.UnionType):
        if value is None:
            return []
        options = [a for a in args if a is not type(None)]
        if any(_annotation_parts(a)[2] is str for a in options):
            return []
        for option in options:
            if _annotation_parts(option)[2] in _NUMBER_TYPES or not isinstance(value, (bool, str)):
                found = coerced_numbers(value, option, loc)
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
            out += coerced_numbers(item, element, loc + (i,))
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
