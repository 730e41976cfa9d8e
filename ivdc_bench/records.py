"""Parameter records: named per-run parameters as one numpy record array, one row per run.

Every owner module (tire, load transfer, vehicle body, driver, controller) computes its derived
constants once, as a mapping of field name to a float or an ``(n,)`` array, and
:func:`record_array` packs them. The compiled kernels read a run's row by field name
(``p.mass_kg``), in numba and in plain Python alike (``numpy.recarray`` rows).
"""

from __future__ import annotations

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


def record_array(fields: Mapping[str, object], n: int) -> np.recarray:
    """The ``(n,)`` record array of ``fields`` (name -> float or ``(n,)`` array), aligned float64."""
    dtype = np.dtype([(name, np.float64) for name in fields], align=True)
    out = np.zeros(n, dtype).view(np.recarray)
    for name, value in fields.items():
        out[name] = per_run(value, n, name)
    return out
