"""The world's atan2 (sim_world/atan2.py): libm's within a few ulp, IEEE 754's special cases, and
the same bits jitted as in CPython."""

import math

import numba
import numpy as np

from sim_world.atan2 import atan2
from sim_world.dynamics import atan2_array
from sim_world.kernels import atan2_jit


def _arguments(n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    y = rng.uniform(-1.0, 1.0, n) * 10.0 ** rng.uniform(-6.0, 6.0, n)
    x = rng.uniform(-1.0, 1.0, n) * 10.0 ** rng.uniform(-6.0, 6.0, n)
    x[:1000] = y[:1000] * rng.uniform(0.4, 0.43, 1000)  # about tan(pi/8), where it reduces
    return y, x


def test_within_three_ulp_of_libm_and_in_range():
    y, x = _arguments(200_000)
    ours = atan2_array(y, x)
    libm = np.array([math.atan2(a, b) for a, b in zip(y.tolist(), x.tolist())])
    assert np.max(np.abs(ours - libm) / np.spacing(np.abs(libm))) <= 3.0
    assert np.all(np.abs(ours) <= math.pi)


def test_special_cases_are_ieee_754s():
    inf, nan, tiny = math.inf, math.nan, 5e-324
    values = [0.0, -0.0, 1.0, -1.0, tiny, -tiny, 1e300, -1e300, inf, -inf, nan]
    for y in values:
        for x in values:
            ours, libm = atan2(y, x), math.atan2(y, x)
            if math.isnan(libm):
                assert math.isnan(ours), (y, x)
            else:
                assert abs(ours - libm) <= 2.0 * math.ulp(libm), (y, x, ours, libm)
                assert math.copysign(1.0, ours) == math.copysign(1.0, libm), (y, x)


def test_jitted_is_bit_for_bit_the_python_function():
    jitted = atan2_jit

    @numba.njit
    def over(y, x, out):
        for k in range(y.size):
            out[k] = jitted(y[k], x[k])

    y, x = _arguments(20_000)
    out = np.empty_like(y)
    over(y, x, out)
    assert np.array_equal(out.view(np.int64), atan2_array(y, x).view(np.int64))
