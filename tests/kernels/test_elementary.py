"""The in-line arctangent, sine and hyperbolic tangent of the step loop against numpy's (the C library's)."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from ivdc_bench._kernels.elementary import (
    MID_REDUCTION,
    SIN_DOMAIN,
    TAN_3PI_8,
    TANH_ONE,
    TANH_RATIONAL,
    atan,
    exp_reduced,
    sin,
    tanh,
)
from ivdc_bench._kernels.jit import elementwise, plain


def _ulps(got, want):
    return np.abs(got - want) / np.spacing(np.abs(want))


def _symmetric_grid(tiny_to, mid_to, wide_to, edges, wide_n=20_001):
    """Arguments of both signs: log-spaced from 1e-300 to ``tiny_to``, 400,001 evenly over
    ``[0, mid_to]``, log-spaced from ``tiny_to`` to ``wide_to``, and the function's ``edges``."""
    x = np.concatenate([np.geomspace(1e-300, tiny_to, 2001), np.linspace(0.0, mid_to, 400_001),
                        np.geomspace(tiny_to, wide_to, wide_n), edges])
    return np.concatenate([x, -x])


def _reduction_edges(*points):
    """The points a reduction switches at, their neighbours, the largest double and the least."""
    return np.concatenate([np.nextafter(v, [0.0, np.inf]) for v in points]
                          + [[*points, np.finfo(float).max, 5e-324]])


def _grid():
    return _symmetric_grid(1e-8, 10.0, 1e300, _reduction_edges(MID_REDUCTION, TAN_3PI_8, 1.0))


def test_atan_is_within_one_ulp_of_the_c_library_over_the_double_range():
    x = _grid()
    got = elementwise(atan, x)
    assert _ulps(got, np.arctan(x)).max() <= 1.0


def test_atan_is_odd_and_keeps_signed_zero_infinities_and_nan():
    assert math.copysign(1.0, atan(0.0)) == 1.0 and math.copysign(1.0, atan(-0.0)) == -1.0
    assert atan(math.inf) == pytest.approx(math.pi / 2, rel=1e-16) and atan(-math.inf) == -atan(math.inf)
    assert math.isnan(atan(math.nan))
    x = np.linspace(0.0, 50.0, 5001)
    assert np.array_equal(elementwise(atan, -x), -elementwise(atan, x))


def test_atan_at_known_values():
    assert atan(1.0) == math.pi / 4
    assert atan(math.sqrt(3.0)) == pytest.approx(math.pi / 3, rel=2.3e-16)
    assert atan(1.0 / math.sqrt(3.0)) == pytest.approx(math.pi / 6, rel=2.3e-16)


def test_the_compiled_and_the_plain_atan_agree_bit_for_bit():
    x = _grid()[::7]
    assert np.array_equal(elementwise(atan, x), elementwise(plain(atan), x))


def test_atan_under_ivdc_no_jit_is_the_same_function():
    code = ("import numpy as np; from ivdc_bench._kernels.jit import elementwise; "
            "from ivdc_bench._kernels.elementary import atan; "
            "x = np.linspace(-30, 30, 6001); print(repr(elementwise(atan, x).tobytes().hex()[:64]), "
            "type(atan).__name__)")
    out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, IVDC_NO_JIT="1"), capture_output=True,
                         text=True, check=True).stdout.split()
    x = np.linspace(-30, 30, 6001)
    assert out[0].strip("'") == elementwise(atan, x).tobytes().hex()[:64]
    assert out[1] == "function"


def _sin_grid():
    """Dense near zero and over the angles the tire model passes, sparser out to the domain's
    edge, with the octant boundaries (multiples of pi/4) and their neighbours."""
    octants = np.arange(0, 2001) * (np.pi / 4)
    edges = np.concatenate([octants, np.nextafter(octants, 0.0), np.nextafter(octants, np.inf),
                            [SIN_DOMAIN, 5e-324]])
    return _symmetric_grid(1e-6, 8.0 * np.pi, SIN_DOMAIN, edges, wide_n=40_001)


def test_sin_is_within_one_ulp_of_the_c_library_up_to_a_quarter_turn():
    x = _sin_grid()
    quarter = np.abs(x) <= np.pi / 2
    assert _ulps(elementwise(sin, x[quarter]), np.sin(x[quarter])).max() <= 1.0


def test_sin_is_within_an_ulp_of_one_absolute_over_its_domain():
    """Beyond a quarter turn the three-part pi/4 of the reduction leaves an absolute error far
    below an ulp of 1, which near the sine's zeros is several ulps of the (tiny) result."""
    x = _sin_grid()
    assert np.abs(elementwise(sin, x) - np.sin(x)).max() <= np.spacing(1.0)


def test_sin_is_odd_keeps_signed_zero_and_is_nan_outside_its_domain():
    assert math.copysign(1.0, sin(0.0)) == 1.0 and math.copysign(1.0, sin(-0.0)) == -1.0
    assert sin(5e-324) == 5e-324 and sin(-1e-310) == -1e-310
    for bad in (math.nan, math.inf, -math.inf, np.nextafter(SIN_DOMAIN, np.inf), 1e300):
        assert math.isnan(sin(bad))
    x = np.linspace(0.0, 50.0, 5001)
    assert np.array_equal(elementwise(sin, -x), -elementwise(sin, x))


def test_sin_at_known_values():
    assert sin(math.pi / 2) == 1.0 and sin(-math.pi / 2) == -1.0
    assert sin(math.pi / 6) == pytest.approx(0.5, rel=2.3e-16)
    assert sin(math.pi / 4) == pytest.approx(math.sqrt(0.5), rel=2.3e-16)
    assert abs(sin(math.pi)) < 2e-16


def test_the_compiled_and_the_plain_sin_agree_bit_for_bit():
    x = _sin_grid()[::7]
    assert np.array_equal(elementwise(sin, x), elementwise(plain(sin), x), equal_nan=True)


@pytest.mark.skipif(os.environ.get("IVDC_NO_JIT", "") not in ("", "0"), reason="plain Python kernels")
def test_the_tire_forces_compile_to_simd_code_without_library_calls():
    """The tire forces are one loop of selects and in-line functions, so the compiler runs the
    four tires in SIMD lanes (docs/developing.md): a library call or a branch that crept into
    the loop would silently make every step slower."""
    import numba

    from ivdc_bench._kernels import jit as _jit
    from ivdc_bench.plant import tire

    opts = {k: v for k, v in _jit.OPTIONS.items() if k != "cache"}
    fresh = numba.njit(**opts)(plain(tire.tire_forces))   # compiled here, so it can be inspected
    p = tire.make_tire_params(4500, 20, 2, 1.3, -1, 20, 1.6, 0.3, -0.1, 1.0)
    v = np.ones(4)
    fresh(v * 0.01, v * 0.05, v * 4000.0, 0.9, tire.record(p).view(np.ndarray)[0], v, np.empty(4), np.empty(4))
    ir = fresh.inspect_llvm(fresh.signatures[0])
    assert "x double>" in ir                                  # vector arithmetic on doubles
    calls = {name for name in __import__("re").findall(r"call [^@]*@([\w.]+)\(", ir) if not name.startswith("llvm.")}
    assert not calls & {"sin", "atan", "cos", "tanh", "pow", "atan2", "exp", "log"}, calls


def _tanh_grid():
    return _symmetric_grid(1e-6, 2.0 * TANH_ONE, 1e300, _reduction_edges(TANH_RATIONAL, TANH_ONE))


def test_tanh_is_within_two_ulps_of_the_c_library_over_the_double_range():
    x = _tanh_grid()
    got = elementwise(tanh, x)
    assert _ulps(got, np.tanh(x)).max() <= 2.0
    assert np.all(np.abs(got) <= 1.0)


def test_tanh_is_odd_keeps_signed_zero_infinities_and_nan():
    assert math.copysign(1.0, tanh(0.0)) == 1.0 and math.copysign(1.0, tanh(-0.0)) == -1.0
    assert tanh(math.inf) == 1.0 and tanh(-math.inf) == -1.0 and tanh(TANH_ONE) == 1.0
    assert math.isnan(tanh(math.nan))
    assert tanh(5e-324) == 5e-324
    x = np.linspace(0.0, 30.0, 3001)
    assert np.array_equal(elementwise(tanh, -x), -elementwise(tanh, x))


def test_exp_reduced_is_within_two_ulps_of_the_c_library_on_its_range():
    x = np.linspace(0.0, 2.0 * TANH_ONE, 200_001)
    assert _ulps(elementwise(exp_reduced, x), np.exp(x)).max() <= 2.0


def test_the_compiled_and_the_plain_tanh_agree_bit_for_bit():
    x = _tanh_grid()[::7]
    assert np.array_equal(elementwise(tanh, x), elementwise(plain(tanh), x), equal_nan=True)
