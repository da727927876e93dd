"""The world's ``atan2``: plain double arithmetic, the same bits on every host and in every path.

libm's ``atan2`` costs 25-40 ns a call on this project's 2-core machine, 60 % of the agents'
sensing kernel, and ``np.arctan2`` is SIMD on some CPUs (SVML on AVX-512), where its last bit
differs from libm's. This one is +, -, *, /, comparisons and exact sign operations only, so
numba (no fast-math: no fused multiply-adds) and CPython compute it bit for bit alike:
``kernels`` jits this very function, and the numpy specifications apply it element-wise
(``dynamics.atan2_array``).

Within 2.4 ulp of the true value (libm: 0.5 ulp), 1e-16 rad: the worst of 200,000 arguments
about tan(pi/8), where the reduction switches and the error is largest, was 2.38 ulp, of
200,000 random ones 2.20, against 50-digit mpmath (``bench/fit_atan2.py``, which also derived
the coefficients). Zeros, signed zeros, infinities and NaN follow IEEE 754 ``atan2`` (tested
against ``math.atan2``).

Method: with n = min(|x|, |y|) and d = max(|x|, |y|), atan(n / d) in [0, pi/4] is a polynomial
u + u z P(z), z = u^2, of u = n / d below tan(pi/8), or pi/4 + the same of
u = (n - d) / (n + d) above it (|u| <= tan(pi/8) either way); then pi/2 - r where |y| > |x|,
pi - r where x < 0, and y's sign. Constants carry their low parts so that r's rounding is the
last.
"""

from __future__ import annotations

import math

TAN_PI_8 = 0.41421356237309503
PI_4, PI_4_LO = 0.7853981633974483, 3.061616997868383e-17
PI_2, PI_2_LO = 1.5707963267948966, 6.123233995736766e-17
PI, PI_LO = 3.141592653589793, 1.2246467991473532e-16
# P(z), (atan(u) - u) / (u z) on z in [0, tan^2(pi/8)]: Chebyshev-node fit, bench/fit_atan2.py
P0, P1, P2, P3 = (
    -0.3333333333333333,
    0.19999999999995516,
    -0.14285714284665682,
    0.11111111015187018,
)
P4, P5, P6, P7 = (
    -0.0909090457530649,
    0.07692183125376892,
    -0.06664510525508936,
    0.05858140904866328,
)
P8, P9, P10 = -0.050854078345894844, 0.03923044778479309, -0.019175404711104935


def atan2(y: float, x: float) -> float:
    """The angle of (x, y) in [-pi, pi] [rad]."""
    hi, lo = reduced(abs(x), abs(y))
    return quadrant(hi, lo, y, x)


def reduced(ax: float, ay: float) -> tuple[float, float]:
    """atan2(|y|, |x|) in [0, pi/2] as hi + lo, from ``ax`` = |x| and ``ay`` = |y|: what
    (x, y) and (-x, -y) share, so that a pair of agents takes it once for both bearings.

    The cases are 0/1 factors, not branches (the quadrants come in any order, and a branch
    mispredicted costs more than the arithmetic); x 1 and x 0 are exact, so every sum is that
    of the chosen terms alone.
    """
    n, d = min(ax, ay), max(ax, ay)
    if d == 0.0 or d == math.inf:  # both zero, or an infinity
        u, hi, lo = 0.0, (PI_4 if n == d and d > 0.0 else 0.0), 0.0
    else:
        far = 1.0 if n > TAN_PI_8 * d else 0.0  # 1: reduce to u = (n - d) / (n + d) about pi/4
        u, hi, lo = (n - far * d) / (d + far * n), far * PI_4, far * PI_4_LO
    z = u * u
    z2 = z * z
    z4 = z2 * z2
    p = ((P0 + P1 * z) + z2 * (P2 + P3 * z)) + z4 * (
        ((P4 + P5 * z) + z2 * (P6 + P7 * z)) + z4 * ((P8 + P9 * z) + z2 * P10)
    )  # Estrin's scheme: a shorter chain of dependent operations than Horner's
    lo = lo + (u + u * z * p)  # atan(n / d) = hi + lo
    s = 1.0 if ay > ax else 0.0  # 1: pi/2 - that
    return s * PI_2 + (1.0 - 2.0 * s) * hi, s * PI_2_LO + (1.0 - 2.0 * s) * lo


def quadrant(hi: float, lo: float, y: float, x: float) -> float:
    """atan2(y, x) from ``reduced(|x|, |y|)`` = hi + lo: pi - that where x < 0, and y's sign
    (NaN in, NaN out)."""
    if x != x or y != y:
        return x + y
    sx = math.copysign(1.0, x)  # -1 (x < 0, -0 included): pi - that
    w = 0.5 - 0.5 * sx
    hi, lo = w * PI + sx * hi, w * PI_LO + sx * lo
    return math.copysign(hi + lo, y)
