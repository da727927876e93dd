"""Triangle circumcircle (paper) vs least-squares circle over the interval, under lidar noise.

Random discs (radius U(0.1, 0.5) m, surface 0.2-0.7 m ahead within +/-60 deg) seen from the
origin with sigma = 0.2 m range noise; prints the median and mean absolute error of the centre
and the radius of both estimators, and how often each falls back to the default cylinder.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from formation_control.avoidance.cylinder import virtual_cylinders
from formation_control.avoidance.intervals import find_intervals
from formation_control.avoidance.params import AvoidanceParams
from sim_world.lidar import BeamGeometry, cast, finalize_returns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=20000)
    parser.add_argument("--noise", type=float, default=0.2, help="lidar noise std [m]")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    geom = BeamGeometry(120, -math.pi, math.radians(3.0), 0.0, 2.0)
    n = args.samples
    radius = rng.uniform(0.1, 0.5, n)
    bearing = rng.uniform(-math.pi / 3, math.pi / 3, n)
    dist = radius + rng.uniform(0.2, 0.7, n)
    centre = np.stack([dist * np.cos(bearing), dist * np.sin(bearing)], -1)
    true = cast(np.zeros((n, 1, 2)), np.zeros((n, 1)), centre[:, None], radius[:, None], 0.0, geom)
    noisy = finalize_returns(true, args.noise * rng.standard_normal(true.shape), geom)
    print(f"{n} discs, lidar noise {args.noise} m")
    print(
        f"{'estimator':<10} {'centre err median':>18} {'centre err mean':>16} "
        f"{'radius err median':>18} {'radius err mean':>16} {'default used':>13}"
    )
    for fit in ("triangle", "lsq"):
        p = AvoidanceParams(circle_fit=fit)
        iv = find_intervals(noisy, geom.angles_rad, p.detect_range_m, p.gap_beams)
        cyl = virtual_cylinders(noisy, geom.angles_rad, iv, p)
        side = np.argmax(iv.valid[:, 0], axis=-1)
        seen = iv.valid[:, 0].any(axis=-1)
        est_c = cyl.centre_m[np.arange(n), 0, side][seen]
        est_r = cyl.radius_m[np.arange(n), 0, side][seen]
        ce = np.hypot(*(est_c - centre[seen]).T)
        re = np.abs(est_r - radius[seen])
        fallback = 1.0 - cyl.fitted[np.arange(n), 0, side][seen].mean()
        print(
            f"{fit:<10} {np.median(ce):>17.3f}m {ce.mean():>15.3f}m "
            f"{np.median(re):>17.3f}m {re.mean():>15.3f}m {100 * fallback:>12.1f}%"
        )


if __name__ == "__main__":
    main()
