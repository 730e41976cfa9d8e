"""Elementary functions the step loop calls often enough to compute in line.

The tire model takes four arctangents per tire and step, the slip angles one more per wheel:
as calls into the C library they cost a fifth of a step. :func:`atan` computes the
arctangent in line instead (no library call; the reductions are selects, not branches), to
within one unit in the last place of the C library's arctangent over the whole double range
(tested against numpy's on dense grids, the edges of the reductions, signed zeros, infinities
and nan).

Method (S. L. Moshier, Cephes Math Library, ``atan.c``; the same in Netlib's Cephes): reduce
``|x|`` to ``|x'| <= tan(pi/8)`` with ``atan x = pi/4 + atan((x - 1)/(x + 1))`` for
``0.66 < x <= tan(3 pi/8)`` and ``atan x = pi/2 - atan(1/x)`` above, then
``atan x' = x' + x' z P(z)/Q(z)``, ``z = x'^2``, a (4, 5) rational approximation; the
constant ``pi/2`` or ``pi/4`` is added with its rounding error (``MOREBITS``) restored.

References
----------
[1] S. L. Moshier, *Methods and Programs for Mathematical Functions*, Prentice-Hall, 1989;
    Cephes Math Library Release 2.8 (2000), ``atan.c``.
"""

from __future__ import annotations

import math

from ._jit import kernel

#: tan(3 pi / 8): above it the argument is reduced by ``pi/2 - atan(1/x)``.
TAN_3PI_8 = 2.41421356237309504880
#: Above it (and up to :data:`TAN_3PI_8`) the argument is reduced by ``pi/4 + atan((x-1)/(x+1))``.
MID_REDUCTION = 0.66
#: The rounding error of ``pi/2`` in double precision (``pi/2 = fl(pi/2) + MOREBITS``).
MOREBITS = 6.123233995736765886130e-17
_P0, _P1, _P2, _P3, _P4 = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
                           -1.228866684490136173410e2, -6.485021904942025371773e1)
_Q0, _Q1, _Q2, _Q3, _Q4 = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
                           4.853903996359136964868e2, 1.945506571482613964425e2)


@kernel
def atan(x):
    """The arctangent of ``x`` [rad], in ``[-pi/2, pi/2]``; odd (``atan(-0.0) = -0.0``), nan for nan.

    Within one unit in the last place of ``math.atan`` (see the module docstring for the method).
    """
    ax = abs(x)
    big = ax > TAN_3PI_8
    mid = ax > MID_REDUCTION
    # The reduced argument as one quotient: -1/x, (x-1)/(x+1) or x itself.
    num = -1.0 if big else (ax - 1.0 if mid else ax)
    den = ax if big else (ax + 1.0 if mid else 1.0)
    xr = num / den
    base = 0.5 * math.pi if big else (0.25 * math.pi if mid else 0.0)
    more = MOREBITS if big else (0.5 * MOREBITS if mid else 0.0)
    z = xr * xr
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    q = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    return math.copysign(base + (xr * (z * p / q) + xr + more), x)
