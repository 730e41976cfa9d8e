"""The in-line arctangent of the step loop against numpy's (the C library's) over the double range."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from ivdc_bench._jit import elementwise, plain
from ivdc_bench.elementary import MID_REDUCTION, TAN_3PI_8, atan


def _ulps(got, want):
    return np.abs(got - want) / np.spacing(np.abs(want))


def _grid():
    tiny = np.geomspace(1e-300, 1e-8, 2001)
    mid = np.linspace(0.0, 10.0, 400_001)
    wide = np.geomspace(1e-8, 1e300, 20_001)
    edges = np.concatenate([np.nextafter(v, [0.0, np.inf]) for v in (MID_REDUCTION, TAN_3PI_8, 1.0)]
                           + [[MID_REDUCTION, TAN_3PI_8, 1.0, np.finfo(float).max, 5e-324]])
    x = np.concatenate([tiny, mid, wide, edges])
    return np.concatenate([x, -x])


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
    code = ("import numpy as np; from ivdc_bench._jit import elementwise; from ivdc_bench.elementary import atan; "
            "x = np.linspace(-30, 30, 6001); print(repr(elementwise(atan, x).tobytes().hex()[:64]), "
            "type(atan).__name__)")
    out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, IVDC_NO_JIT="1"), capture_output=True,
                         text=True, check=True).stdout.split()
    x = np.linspace(-30, 30, 6001)
    assert out[0].strip("'") == elementwise(atan, x).tobytes().hex()[:64]
    assert out[1] == "function"
