import math

import numpy as np
import pytest

from formation_control.avoidance.cylinder import virtual_cylinders
from formation_control.avoidance.fast import FastCylinders
from formation_control.avoidance.intervals import find_intervals
from formation_control.avoidance.kernel import LoopCylinders, robot_cylinders
from formation_control.avoidance.params import AvoidanceParams
from sim_world.lidar import BeamGeometry, cast, finalize_returns

GEOM = BeamGeometry(120, -math.pi, math.radians(3.0), 0.0, 2.0)


def random_scans(seed, n=400):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-1.5, 1.5, size=(n, 2, 2))
    centres = rng.uniform(-2, 2, size=(n, 5, 2))
    radii = rng.uniform(0.1, 0.5, size=(n, 5))
    true = cast(pos, rng.uniform(-math.pi, math.pi, (n, 2)), centres, radii, 0.07, GEOM)
    return finalize_returns(true, 0.2 * rng.standard_normal(true.shape), GEOM)


@pytest.mark.parametrize("path", [FastCylinders, LoopCylinders], ids=["numba", "python"])
@pytest.mark.parametrize("fit", ["lsq", "triangle"])
@pytest.mark.parametrize("gap", [0, 1, 2])
@pytest.mark.parametrize("seed", [0, 1])
def test_loop_paths_equal_reference(path, fit, gap, seed):
    """The kernel compiled by numba (batched, parallel) and run by the interpreter (the node)."""
    p = AvoidanceParams(circle_fit=fit, gap_beams=gap, detect_range_m=1.2)
    ranges = random_scans(seed)
    iv_ref = find_intervals(ranges, GEOM.angles_rad, p.detect_range_m, p.gap_beams)
    ref = virtual_cylinders(ranges, GEOM.angles_rad, iv_ref, p)
    iv, fast = path(GEOM.angles_rad, p)(ranges)
    assert np.array_equal(iv.valid, iv_ref.valid)
    v = iv.valid
    assert np.array_equal(iv.start[v], iv_ref.start[v]) and np.array_equal(
        iv.end[v], iv_ref.end[v]
    )
    assert np.array_equal(fast.fitted, ref.fitted)
    assert np.allclose(fast.centre_m, ref.centre_m, atol=1e-7)
    assert np.allclose(fast.radius_m, ref.radius_m, atol=1e-7)
    assert np.allclose(fast.rays, ref.rays, atol=1e-9)
    assert v.sum() > 100


@pytest.mark.parametrize("path", [FastCylinders, LoopCylinders], ids=["numba", "python"])
def test_clear_scans_skip_the_kernel_with_its_outputs(path):
    """A robot with no reading within the detect range skips ``robot_cylinders``'s loops, with
    every output what the loops give it (start and end included); the others are
    ``test_loop_paths_equal_reference``'s."""
    p = AvoidanceParams(detect_range_m=0.7)
    ranges = random_scans(3, n=300)
    ranges[:100] = np.inf  # nothing seen
    ranges[100:150] = np.where(np.isfinite(ranges[100:150]), 1.5, np.inf)  # only beyond 0.7 m
    iv, cyl = path(GEOM.angles_rad, p)(ranges)
    tables = LoopCylinders(GEOM.angles_rad, p)
    clear = ~np.any(ranges < p.detect_range_m, axis=-1)  # (n, 2): the skipped robots
    assert clear[:150].all() and not clear.all()
    for w, f in zip(*np.nonzero(clear)):
        out = (
            np.empty(2, bool),
            np.empty(2, np.int64),
            np.empty(2, np.int64),
            np.empty((2, 2)),
            np.empty(2),
            np.empty((2, 3, 2)),
            np.empty(2, bool),
        )
        robot_cylinders(
            ranges[w, f],
            True,  # the loops, not the shortcut
            tables.order,
            tables.cos,
            tables.sin,
            tables.i0,
            p.detect_range_m,
            p.gap_beams,
            p.circle_fit == "lsq",
            p.default_radius_m,
            p.max_radius_m,
            *out,
        )
        got = (iv.valid, iv.start, iv.end, cyl.centre_m, cyl.radius_m, cyl.rays, cyl.fitted)
        for a, b in zip(got, out):
            assert np.array_equal(a[w, f], b), (w, f)
    assert not iv.valid[:150].any() and iv.valid[150:].any()
