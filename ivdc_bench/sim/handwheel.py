"""The handwheel angle of a maneuver tabulated step by step, for the loop (the compiled one and the
plant FMU's): a chunk of steps at a time, one column per run."""

from __future__ import annotations

import numpy as np


def handwheel_table(fn, k0: int, k1: int, dt: float, n: int) -> np.ndarray:
    """Handwheel angles of steps ``k0 .. k1-1`` of every run, ``(k1 - k0, n)`` [rad]."""
    t = np.arange(k0, k1) * dt
    try:
        table = np.asarray(fn(t[:, None]), dtype=float)
        return np.ascontiguousarray(np.broadcast_to(table, (len(t), n)))
    except (TypeError, ValueError):   # a profile written for a scalar time: call it per step
        return np.ascontiguousarray(np.stack([np.broadcast_to(np.asarray(fn(tk), float), (n,)) for tk in t]))
