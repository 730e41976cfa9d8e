"""Elementary functions the step loop calls often enough to compute in line.

The tire model takes four arctangents and two sines per tire and step, the slip angles one
more arctangent per wheel: as calls into the C library they cost a fifth of a step, and a call
keeps the compiler from evaluating the four tires side by side in SIMD lanes. :func:`atan`
and :func:`sin` compute them in line instead (no library call; the reductions are selects,
not branches, so a loop over tires vectorises). :func:`atan` is within one unit in the last
place (ulp) of the C library's over the whole double range; :func:`sin` within one ulp for
``|x| <= pi/2`` and within one ulp of 1 (2.2e-16) absolute on its domain, which is what the
reduction's three-part ``pi/4`` allows near the sine's zeros. The ECU's sign substitute takes
five hyperbolic tangents a period of arguments near zero, where the C library's goes through
``expm1``: :func:`tanh` computes them in line, within two ulps (the wheel spins' smoothing keeps
the C library's, whose arguments are large at speed, where it returns at once). All are tested
against numpy's on dense grids, the edges of the reductions, signed zeros, infinities and nan.

Method (S. L. Moshier, Cephes Math Library, ``atan.c``; the same in Netlib's Cephes): reduce
``|x|`` to ``|x'| <= tan(pi/8)`` with ``atan x = pi/4 + atan((x - 1)/(x + 1))`` for
``0.66 < x <= tan(3 pi/8)`` and ``atan x = pi/2 - atan(1/x)`` above, then
``atan x' = x' + x' z P(z)/Q(z)``, ``z = x'^2``, a (4, 5) rational approximation; the
constant ``pi/2`` or ``pi/4`` is added with its rounding error (``MOREBITS``) restored.

Sine (Cephes ``sin.c``): ``j``, the nearest even multiple of ``pi/4`` at or below ``|x| 4/pi``
rounded up to even, gives the octant; ``z = |x| - j pi/4`` (``pi/4`` in three parts, ``DP1 +
DP2 + DP3``, so the reduction is exact to far beyond double precision for ``|x| <= 2^30``) lies
in ``[-pi/4, pi/4]``, where a degree-13 odd polynomial gives ``sin z`` and a degree-14 even one
``cos z``; the octant picks which and the sign. Beyond ``2^30`` (:data:`SIN_DOMAIN`) the
reduction loses digits, and :func:`sin` returns nan there: its callers pass angles of a few
radians (the Magic Formula's ``C atan(.)`` is within ``C pi/2``).

References
----------
[1] S. L. Moshier, *Methods and Programs for Mathematical Functions*, Prentice-Hall, 1989;
    Cephes Math Library Release 2.8 (2000), ``atan.c``, ``sin.c``, ``exp.c`` and ``tanh.c``.
"""

from __future__ import annotations

import math

from .jit import kernel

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


#: :func:`sin` is defined for ``|x|`` up to this (Cephes' ``lossth``, 2^30); nan beyond.
SIN_DOMAIN = 1.073741824e9
#: 4/pi.
FOUR_OVER_PI = 1.27323954473516268615
#: pi/4 in three parts (``DP1 + DP2 + DP3``), each exact in few enough bits that ``j * DP1``
#: and ``j * DP2`` are exact for ``j <= 2^30``.
DP1, DP2, DP3 = 7.85398125648498535156e-1, 3.77489470793079817668e-8, 2.69515142907905952645e-15
_S0, _S1, _S2, _S3, _S4, _S5 = (1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
                                -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1)
_C0, _C1, _C2, _C3, _C4, _C5 = (-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
                                2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2)


@kernel
def sin(x):
    """The sine of ``x`` [rad]; odd (``sin(-0.0) = -0.0``); nan for nan, infinities and
    ``|x| > SIN_DOMAIN``.

    Within one unit in the last place of ``math.sin`` for ``|x| <= pi/2``, within 2.2e-16
    absolute on its domain (see the module docstring for the method).
    """
    ax = abs(x)
    inside = ax <= SIN_DOMAIN            # False for nan too
    ax_r = ax if inside else 0.0         # (a defined octant for any input: selects, no branch)
    j = int(ax_r * FOUR_OVER_PI)
    j += j & 1                           # the octant's even multiple of pi/4
    y = float(j)
    octant = j & 7
    flip = octant > 3                    # the lower half-turn: the sign flips
    z = ((ax_r - y * DP1) - y * DP2) - y * DP3
    zz = z * z
    sin_z = z + z * zz * (((((_S0 * zz + _S1) * zz + _S2) * zz + _S3) * zz + _S4) * zz + _S5)
    cos_z = 1.0 - 0.5 * zz + zz * zz * (((((_C0 * zz + _C1) * zz + _C2) * zz + _C3) * zz + _C4) * zz + _C5)
    value = cos_z if (octant & 3) == 2 else sin_z
    value = -value if flip != (x < 0.0) else value
    value = value if x != 0.0 else x     # sin(-0.0) = -0.0
    return value if inside else math.nan


#: log2(e), and ln 2 in two parts (``C1`` exact in few bits, so ``n C1`` is exact for ``|n| < 2^10``).
LOG2E = 1.4426950408889634073599
LN2_C1, LN2_C2 = 6.93145751953125e-1, 1.42860682030941723212e-6
_EP0, _EP1, _EP2 = 1.26177193074810590878e-4, 3.02994407707441961300e-2, 9.99999999999999999910e-1
_EQ0, _EQ1, _EQ2, _EQ3 = (3.00198505138664455042e-6, 2.52448340349684104192e-3, 2.27265548208155028766e-1,
                          2.00000000000000000009e0)
#: Above this |x| [-], ``tanh x`` rounds to +-1 in double precision (``1 - 2 e^-2x < 1 - 2^-54``);
#: :func:`tanh` evaluates ``min(|x|, TANH_ONE)``, which gives exactly 1 there.
TANH_ONE = 20.0
#: Below this |x| [-], :func:`tanh` uses its rational approximation, above ``1 - 2 / (e^2|x| + 1)``.
TANH_RATIONAL = 0.625
_TP0, _TP1, _TP2 = -9.64399179425052238628e-1, -9.92877231001918586564e1, -1.61468768441708447952e3
_TQ0, _TQ1, _TQ2 = 1.12811678491632931402e2, 2.23548839060100448583e3, 4.84406305325125486048e3


@kernel
def exp_reduced(x):
    """``e^x`` for ``0 <= x <= 2 TANH_ONE`` (the range :func:`tanh` needs), in line.

    Cephes ``exp.c``: ``n = round(x log2 e)``, ``r = x - n ln 2`` (ln 2 in two parts), ``e^r =
    1 + 2 r P(r^2) / (Q(r^2) - r P(r^2))`` (a (2, 3) Pade form; within two ulps), times ``2^n``,
    which is the exact ``float(1 << n)`` for the ``n <= 58`` of this range (no ``ldexp`` call).
    """
    n = int(math.floor(LOG2E * x + 0.5))
    y = float(n)
    r = (x - y * LN2_C1) - y * LN2_C2
    rr = r * r
    p = r * ((_EP0 * rr + _EP1) * rr + _EP2)
    q = ((_EQ0 * rr + _EQ1) * rr + _EQ2) * rr + _EQ3
    return (1.0 + 2.0 * (p / (q - p))) * float(1 << n)


@kernel
def tanh(x):
    """The hyperbolic tangent of ``x``; odd (``tanh(-0.0) = -0.0``), +-1 at +-inf, nan for nan.

    Cephes ``tanh.c``: for ``|x| < 0.625`` the rational approximation ``x + x^3 P(x^2) / Q(x^2)``,
    above it ``1 - 2 / (e^(2|x|) + 1)`` (:func:`exp_reduced`, no cancellation there: the result is
    above 0.55), and +-1 from :data:`TANH_ONE` on. Within two ulps of the C library's (tested).
    It runs in scalar code (the ECU), so it branches: only one of the forms is evaluated.
    """
    ax = abs(x)
    if ax < TANH_RATIONAL:
        if x == 0.0:
            return x                  # tanh(-0.0) = -0.0
        s = x * x
        return x + x * s * (((_TP0 * s + _TP1) * s + _TP2) / (((s + _TQ0) * s + _TQ1) * s + _TQ2))
    if not ax < TANH_ONE:
        return x if x != x else (1.0 if x > 0.0 else -1.0)     # nan stays nan
    big = 1.0 - 2.0 / (exp_reduced(2.0 * ax) + 1.0)
    return big if x > 0.0 else -big
