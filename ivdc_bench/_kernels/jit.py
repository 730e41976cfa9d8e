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

Where the compiled kernels are cached, keyed on what and loaded how is :mod:`ivdc_bench._kernels.cache`.
"""

from __future__ import annotations

import functools
import os

from . import cache

#: True when kernels run as plain Python (``IVDC_NO_JIT`` set to anything but "" or "0").
NO_JIT = os.environ.get("IVDC_NO_JIT", "").strip() not in ("", "0")

#: Kernels allocate nothing (the loop's working arrays come from its caller): compiled without
#: numba's reference counting (``_nrt=False``), the arrays they pass cost no atomic operations.
OPTIONS = dict(cache=True, error_model="numpy", fastmath=False, nogil=True, _nrt=False)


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


#: The vector width [lanes] LLVM's loop vectoriser gives a loop's remainder (the iterations short of
#: a full vector; its ``-epilogue-vectorization-force-VF``). On a machine with 512-bit vectors
#: (AVX-512) a loop of doubles is vectorised eight wide, and the plant's loops over its four wheels
#: (the tire forces, :func:`ivdc_bench.plant.tire.tire_forces`) would run entirely in the scalar
#: remainder; with a four-wide remainder they run in one vector (measured: docs/speed.md, issue 32).
#: The same arithmetic lane by lane: no result changes. Set for the process's LLVM when numba starts
#: (this module's source keys the kernel cache, so a change of it compiles afresh).
EPILOGUE_VECTOR_WIDTH = 4


def _start_numba():
    """Import numba (once) and prepare its start (:func:`~ivdc_bench._kernels.cache.array_math_without_blas`,
    :data:`EPILOGUE_VECTOR_WIDTH`)."""
    global numba
    if numba is None:
        import llvmlite.binding
        import numba as nb

        cache.array_math_without_blas()
        llvmlite.binding.set_option("ivdc-bench", f"-epilogue-vectorization-force-VF={EPILOGUE_VECTOR_WIDTH}")
        numba = nb
    return numba


def kernel(fn):
    """Compile ``fn`` with numba (:data:`OPTIONS`), or return it as it is under ``IVDC_NO_JIT``.

    The cache directory is set for this function only (numba picks it when the function is
    decorated), so other numba code in the process keeps its own.
    """
    global _DEFINED
    _DEFINED = True
    return fn if NO_JIT else _njit(fn, OPTIONS)


def _njit(fn, options):
    nb = _start_numba()
    from numba.core import config

    folder = cache.kernel_cache_folder()
    saved = config.CACHE_DIR
    if folder is not None:
        config.CACHE_DIR = folder
    try:
        dispatcher = nb.njit(**options)(fn)
    finally:
        config.CACHE_DIR = saved
    store = getattr(dispatcher, "_cache", None)
    if store is not None and hasattr(store, "_load_overload"):
        store.load_overload = functools.partial(cache.load_cached, store, store.load_overload)
    return dispatcher


def inlined_kernel(fn):
    """:func:`kernel`, inlined into its callers by numba (``inline="always"``): a stage of a larger
    kernel, compiled as part of it (the optimiser sees the whole), callable on its own too."""
    global _DEFINED
    _DEFINED = True
    return fn if NO_JIT else _njit(fn, dict(OPTIONS, inline="always"))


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
