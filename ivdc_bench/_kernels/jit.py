"""One switch for every physics kernel: compiled by numba, or plain Python.

The plant, driver, actuator and controller equations are small scalar functions, each written
once. :func:`kernel` compiles them with numba (the default); with the environment variable
``IVDC_NO_JIT=1`` set before :mod:`ivdc_bench` is imported, it returns them unchanged, so the
same source runs as plain Python: the debugging path (breakpoints, coverage) and the reference
of the compiled-vs-uncompiled tests. This is how pvlib's ``spa.py`` does it. numba itself is
imported with the first compiled kernel; a process that only evaluates a few kernels outside the
loop (the report's bounds) calls :func:`plain_kernels` first and never imports it.

Numba options: ``cache=True`` (compiled once per machine and source; see below),
``_nrt=False`` (no reference counting: kernels allocate nothing), ``error_model="numpy"``
(a division by zero gives inf/nan, so a diverging run is a recorded
outcome, not an exception), ``fastmath=False`` (IEEE semantics: nan and inf propagate to the
outcome checks), ``nogil=True``.

Cache: numba's on-disk cache is keyed on the source file of each compiled function only, so
a cached loop would not notice an edited kernel in another module. The cache directory is
therefore keyed on a hash of every kernel module's source (:data:`KERNEL_MODULES`): an edit
anywhere compiles afresh, an unchanged tree loads in well under a second (the cached code
alone: :func:`_load_cached` skips numba's preparation for compiling, which only a compile needs). The directory is
``$IVDC_CACHE_DIR`` or ``$XDG_CACHE_HOME/ivdc-bench`` (``~/.cache/ivdc-bench``) unless
``NUMBA_CACHE_DIR`` is set, which then wins. Each process marks its folder as used; the folders
of other sources unused for 30 days are deleted (:func:`tidy_kernel_caches`).
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
from pathlib import Path

from .cache_location import cache_root

#: True when kernels run as plain Python (``IVDC_NO_JIT`` set to anything but "" or "0").
NO_JIT = os.environ.get("IVDC_NO_JIT", "").strip() not in ("", "0")

#: The package's modules that define compiled kernels (their sources key the cache).
KERNEL_MODULES = (
    "_kernels/jit.py", "_kernels/elementary.py", "plant/tire.py", "plant/load_transfer.py", "plant/vehicle.py",
    "plant/steering.py", "plant/driver.py", "plant/actuators.py",
    "controller/references.py", "controller/sliding_mode.py", "controller/brake_allocation.py",
    "controller/ivdc.py", "sim/signals.py", "sim/outcomes.py", "sim/loop.py", "regulation/signal_processing.py",
)

#: Kernels allocate nothing (the loop's working arrays come from its caller): compiled without
#: numba's reference counting (``_nrt=False``), the arrays they pass cost no atomic operations.
OPTIONS = dict(cache=True, error_model="numpy", fastmath=False, nogil=True, _nrt=False)


def source_hash() -> str:
    """SHA-256 (first 16 hex digits) of the kernel modules' sources."""
    root = Path(__file__).parents[1]
    h = hashlib.sha256()
    for rel in KERNEL_MODULES:
        h.update(rel.encode())
        h.update((root / rel).read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Where the compiled kernels of this source tree are cached."""
    return cache_root() / f"numba-{source_hash()}"


#: A kernel cache of another source tree unused this long is deleted [s] (each edit of a kernel
#: module leaves a folder of about 25 MB; another checkout in use touches its own).
STALE_CACHE_S = 30 * 86400.0


def tidy_kernel_caches(current: Path, now: float | None = None) -> list[Path]:
    """Mark ``current`` as used (its folder's modification time) and delete the sibling kernel
    caches (``numba-<16 hex digits>``) unused for :data:`STALE_CACHE_S`; returns those deleted.
    Anything that fails (permissions, a folder another process removes) is left as it is."""
    import re
    import shutil
    import time

    now = time.time() if now is None else now
    try:
        if current.is_dir():
            os.utime(current, (now, now))
        siblings = list(current.parent.iterdir())
    except OSError:
        return []
    deleted = []
    for folder in siblings:
        if folder == current or not re.fullmatch(r"numba-[0-9a-f]{16}", folder.name):
            continue
        try:
            if folder.is_dir() and now - folder.stat().st_mtime > STALE_CACHE_S:
                shutil.rmtree(folder)
                deleted.append(folder)
        except OSError:
            pass
    return deleted


#: numba, imported when the first kernel is compiled (None until then, and under plain kernels).
numba = None
#: True once a kernel has been defined: from then on the process's choice is fixed.
_DEFINED = False


def plain_kernels() -> bool:
    """Run this process's kernels as plain Python (as under ``IVDC_NO_JIT``), if none is defined yet.

    For a process that only evaluates a few bounds outside the loop (``ivdc-bench report``): it
    then never imports numba (half a second). Called after a kernel module was imported, it
    changes nothing, so a kernel never changes its kind. Returns whether kernels are plain now.
    """
    global NO_JIT
    if not _DEFINED:
        NO_JIT = True
    return NO_JIT


def _start_numba():
    """Import numba (once) and prepare its start (:func:`_array_math_without_blas`)."""
    global numba
    if numba is None:
        import numba as nb

        _array_math_without_blas()
        numba = nb
    return numba


def _array_math_without_blas() -> None:
    """Import numba's array-math registry with SciPy's BLAS hidden from it.

    Numba loads that registry on the first compiled call of a process (a cached one too), and
    at its import it imports ``scipy.linalg.cython_blas`` only to decide whether ``np.convolve``
    and ``np.correlate`` take their inner products from BLAS: all of ``scipy.linalg``, 0.4 s of
    a default run's start. No kernel calls those (or any BLAS), so the registry is imported here
    with that module hidden (its plain loop is used); ``np.dot`` and ``np.linalg`` in other numba
    code still work, since they import SciPy themselves when they are typed. A process that has
    already imported the registry or SciPy's BLAS is left as it is.
    """
    blas = "scipy.linalg.cython_blas"
    if "numba.np.arraymath" in sys.modules or blas in sys.modules:
        return
    sys.modules[blas] = None          # ``import scipy.linalg.cython_blas`` raises ImportError
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        if sys.modules.get(blas, False) is None:
            del sys.modules[blas]


def kernel(fn):
    """Compile ``fn`` with numba (:data:`OPTIONS`), or return it as it is under ``IVDC_NO_JIT``.

    The cache directory is set for this function only (numba picks it when the function is
    decorated), so other numba code in the process keeps its own.
    """
    global _DEFINED
    _DEFINED = True
    return fn if NO_JIT else _njit(fn, OPTIONS)


@functools.lru_cache(maxsize=None)
def _kernel_cache_folder() -> str | None:
    """The folder numba caches this process's kernels in (None: ``NUMBA_CACHE_DIR`` decides),
    decided with the first compiled kernel, which also tidies the cache (:func:`tidy_kernel_caches`)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    folder = cache_dir()
    tidy_kernel_caches(folder)
    return str(folder)


def _njit(fn, options):
    nb = _start_numba()
    from numba.core import config

    folder = _kernel_cache_folder()
    saved = config.CACHE_DIR
    if folder is not None:
        config.CACHE_DIR = folder
    try:
        dispatcher = nb.njit(**options)(fn)
    finally:
        config.CACHE_DIR = saved
    cache = getattr(dispatcher, "_cache", None)
    if cache is not None and hasattr(cache, "_load_overload"):
        cache.load_overload = functools.partial(_load_cached, cache, cache.load_overload)
    return dispatcher


def _load_cached(cache, numba_load, sig, target_context):
    """A kernel's compiled code from numba's cache, without numba's preparation for compiling.

    Numba's own ``load_overload`` first refreshes the target context: it imports and installs
    every lowering registry (numpy, random, typed containers, ...), about 0.4 s of a run's start,
    which only a compile needs (numba's compiler refreshes the context itself, so a cache miss
    still compiles as usual). The cached machine code needs none of it; kernels are compiled
    without numba's runtime (``_nrt=False``), so it need not start either. Any failure of this
    lighter load falls back to numba's own."""
    try:
        return cache._load_overload(sig, target_context)
    except Exception:
        return numba_load(sig, target_context)


def plain(fn):
    """The plain-Python body of a kernel (numba's dispatcher keeps it as ``py_func``): the same
    equation for a few scalars or arrays outside the loop (tables, figures), without starting
    numba's compiler for them (a second on the first compiled call of a process)."""
    return getattr(fn, "py_func", fn)


def elementwise(fn, *args):
    """A scalar kernel applied element by element over broadcast arguments (for records,
    tables and plots outside the loop): a float array of the broadcast shape."""
    import numpy as np

    return np.vectorize(fn, otypes=[float])(*args)
