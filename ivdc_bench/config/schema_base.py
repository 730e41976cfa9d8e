"""What every config schema module shares: the base model, the error constructor, list checks.

Every model derives from :class:`ConfigModel`, which forbids unknown keys, rejects inf and nan and
freezes its instances. A rule that relates two fields raises :func:`invalid`, whose error type
``cross_field`` and ``related`` keys the loader (:mod:`ivdc_bench.config.loader`) reads to charge
the problem to the right file.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict
from pydantic_core import PydanticCustomError

# Largest road friction coefficient the bench accepts (dry asphalt with a racing tire is about 1.2).
MAX_ROAD_MU = 1.5

#: Direction of the first steer of an SwD series: ccw (left) or cw (right).
Direction = Literal["ccw", "cw"]


def invalid(reason: str, related: tuple[str, ...] = ()) -> PydanticCustomError:
    """A validation error whose message is ``reason`` verbatim (no template expansion).

    ``related`` names the sibling keys the rule compares against, so the loader can charge the
    problem to the file that set whichever of them the user wrote last.
    """
    return PydanticCustomError(
        "cross_field", "{reason}", {"reason": reason, "related": tuple(related)}
    )


def unique_entries(values: list) -> list:
    """Reject repeated entries in a list of choices."""
    repeated = sorted({str(v) for v in values if values.count(v) > 1})
    if repeated:
        raise invalid(f"must not repeat entries (repeated: {', '.join(repeated)})")
    return values


class ConfigModel(BaseModel):
    """Base of every config model: unknown keys are errors, instances are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
