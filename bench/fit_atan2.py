"""Derive and check the polynomial of ``sim_world/atan2.py`` (needs mpmath, which torch brings).

P(z) = (atan(u) - u) / (u z), z = u^2, on z in [0, tan^2(pi/8)], interpolated at Chebyshev
nodes in 50-digit arithmetic (near-minimax). Prints the coefficients, rounded to doubles as
the module holds them, and the worst error of the module's ``atan2`` in ulps over random
arguments of every quadrant and magnitude, against mpmath (and libm's, for scale).

    python bench/fit_atan2.py [--degree 10] [--samples 200000]
"""

from __future__ import annotations

import argparse
import math
import random

import mpmath as mp

from sim_world import atan2 as module

mp.mp.dps = 50


def excess(z: mp.mpf) -> mp.mpf:
    """(atan(u) - u) / (u z) with u = sqrt(z); -1/3 at 0."""
    if z == 0:
        return mp.mpf(-1) / 3
    u = mp.sqrt(z)
    return (mp.atan(u) - u) / (u * z)


def fit(degree: int) -> list[float]:
    """Coefficients P0..P<degree> of the interpolant at degree + 1 Chebyshev nodes."""
    z_max = mp.tan(mp.pi / 8) ** 2 * mp.mpf("1.0001")
    nodes = [
        z_max / 2 * (1 - mp.cos(mp.pi * (k + mp.mpf("0.5")) / (degree + 1)))
        for k in range(degree + 1)
    ]
    vandermonde = mp.matrix([[z**j for j in range(degree + 1)] for z in nodes])
    coeffs = mp.lu_solve(vandermonde, mp.matrix([excess(z) for z in nodes]))
    return [float(coeffs[j]) for j in range(degree + 1)]


def worst_ulps(
    fn, samples: int, rng: random.Random, band: bool = False
) -> tuple[float, tuple[float, float]]:
    """Largest |fn(y, x) - atan2(y, x)| in ulps of the true value, and where: over arguments of
    every quadrant and magnitude, or (``band``) with |y / x| or |x / y| in [0.40, 0.43], about
    the reduction's switch at tan(pi/8), where the error is largest."""
    worst, where = 0.0, (0.0, 0.0)
    for _ in range(samples):
        x = rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-3.0, 3.0)
        if band:
            y = x * rng.uniform(0.40, 0.43) * rng.choice((-1.0, 1.0))
            if rng.random() < 0.5:
                x, y = y, x
        else:
            y = rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-3.0, 3.0)
        exact = mp.atan2(mp.mpf(y), mp.mpf(x))
        err = abs(float(mp.mpf(fn(y, x)) - exact)) / math.ulp(float(exact))
        if err > worst:
            worst, where = err, (y, x)
    return worst, where


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--degree", type=int, default=10)
    parser.add_argument("--samples", type=int, default=200_000)
    args = parser.parse_args()
    coeffs = fit(args.degree)
    for j, c in enumerate(coeffs):
        print(f"P{j} = {c!r}")
    held = [getattr(module, f"P{j}") for j in range(11)]
    print("the module's coefficients:", "these" if held == coeffs else "DIFFERENT")
    print(f"low parts: pi/4 {float(mp.pi / 4 - mp.mpf(module.PI_4))!r}, ", end="")
    print(
        f"pi/2 {float(mp.pi / 2 - mp.mpf(module.PI_2))!r}, pi {float(mp.pi - mp.mpf(module.PI))!r}"
    )
    for name, fn in (("sim_world.atan2", module.atan2), ("libm", math.atan2)):
        for band in (False, True):
            worst, (y, x) = worst_ulps(fn, args.samples, random.Random(1), band)
            print(
                f"{name}: worst {worst:.2f} ulp over {args.samples} "
                f"{'arguments about tan(pi/8)' if band else 'random arguments'} "
                f"(y={y!r}, x={x!r})"
            )


if __name__ == "__main__":
    main()
