"""Parameter records: named per-run parameters as one numpy record array, one row per run.

Every owner module (tire, load transfer, vehicle body, driver, controller) computes its derived
constants once, as a mapping of field name to a float or an ``(n,)`` array, and
:func:`record_array` packs them. The compiled kernels read a run's row by field name
(``p.mass_kg``), in numba and in plain Python alike (``numpy.recarray`` rows).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np


def per_run(value, n: int, name: str = "parameter") -> np.ndarray:
    """A float or per-run parameter as an ``(n,)`` float64 array."""
    a = np.asarray(value, dtype=float)
    if a.size == 1:
        return np.full(n, float(a.reshape(())))
    if a.shape == (n,):
        return a
    raise ValueError(f"{name}: expected a scalar or {n} per-run values, got shape {a.shape}")


@functools.lru_cache(maxsize=64)
def _dtype(names: tuple) -> np.dtype:
    return np.dtype([(name, np.float64) for name in names], align=True)


def record_array(fields: Mapping[str, object], n: int) -> np.recarray:
    """The ``(n,)`` record array of ``fields`` (name -> float or ``(n,)`` array), aligned float64."""
    plain = np.empty(n, _dtype(tuple(fields)))
    for name, value in fields.items():
        if isinstance(value, float | int):
            plain[name] = value
        else:
            plain[name] = per_run(value, n, name)
    return plain.view(np.recarray)


def memoised(build):
    """``build(*args)`` remembered for hashable arguments (parameters of plain floats), built
    afresh for unhashable ones (per-run arrays); every call returns its own copy."""
    cached = functools.lru_cache(maxsize=64)(build)

    @functools.wraps(build)
    def wrapper(*args):
        try:
            hash(args)
        except TypeError:
            return build(*args)
        return cached(*args).copy()

    return wrapper
