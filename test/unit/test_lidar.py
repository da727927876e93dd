import math

import numpy as np
import pytest

from sim_world.lidar import BeamGeometry, cast, cast_reference, finalize_returns

GEOM = BeamGeometry(120, -math.pi, math.radians(3.0), 0.0, 2.0)


def random_world(rng, n_worlds=6, n_robots=4, n_obs=5):
    pos = rng.uniform(-2.5, 2.5, size=(n_worlds, n_robots, 2))
    heading = rng.uniform(-math.pi, math.pi, size=(n_worlds, n_robots))
    centres = rng.uniform(-3, 3, size=(n_worlds, n_obs, 2))
    radii = rng.uniform(0.1, 0.5, size=(n_worlds, n_obs)) * (rng.random((n_worlds, n_obs)) > 0.2)
    return pos, heading, centres, radii


@pytest.mark.parametrize("seed", range(5))
def test_vectorised_equals_per_ray_loop(seed):
    args = random_world(np.random.default_rng(seed))
    fast = cast(*args, 0.0707, GEOM)
    slow = cast_reference(*args, 0.0707, GEOM)
    assert np.array_equal(np.isfinite(fast), np.isfinite(slow))
    assert np.allclose(fast[np.isfinite(fast)], slow[np.isfinite(slow)], atol=1e-12)
    assert np.isfinite(fast).any()


@pytest.mark.parametrize(
    "geom",
    [
        BeamGeometry(360, -math.pi, math.radians(1.0), 0.05, 3.0),
        BeamGeometry(91, -math.pi / 2, math.radians(2.0), 0.0, 2.0),
        BeamGeometry(7, 2.5, 0.5, 0.0, 2.0),  # wraps past +pi
    ],
)
def test_other_beam_geometries_match_the_loop(geom):
    args = random_world(np.random.default_rng(42))
    fast, slow = cast(*args, 0.0707, geom), cast_reference(*args, 0.0707, geom)
    assert np.array_equal(np.isfinite(fast), np.isfinite(slow))
    assert np.allclose(fast[np.isfinite(fast)], slow[np.isfinite(slow)], atol=1e-12)


def test_known_disc_straight_ahead():
    pos = np.zeros((1, 1, 2))
    heading = np.zeros((1, 1))
    centres = np.array([[[1.5, 0.0]]])
    radii = np.array([[0.5]])
    r = cast(pos, heading, centres, radii, 0.07, GEOM)[0, 0]
    ahead = 60  # beam at angle 0
    assert r[ahead] == pytest.approx(1.0)
    assert np.isinf(r[0])  # the beam pointing backwards sees nothing
    hits = np.flatnonzero(np.isfinite(r))
    half = math.degrees(math.asin(0.5 / 1.5))
    assert np.all(np.abs((hits - ahead) * 3.0) <= half)


def test_other_robots_are_seen_but_not_self():
    pos = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    r = cast(pos, np.zeros((1, 2)), np.zeros((1, 0, 2)), np.zeros((1, 0)), 0.0707, GEOM)
    assert r[0, 0, 60] == pytest.approx(1.0 - 0.0707)
    assert r[0, 1, 0] == pytest.approx(1.0 - 0.0707)  # robot 1 looks back at robot 0
    half_deg = math.degrees(math.asin(0.0707 / 1.0))
    assert set(np.flatnonzero(np.isfinite(r[0, 0]))) == {
        b for b in range(120) if abs(b - 60) * 3.0 <= half_deg
    }


def test_heading_rotates_the_scan():
    pos = np.zeros((1, 1, 2))
    centres, radii = np.array([[[0.0, 1.5]]]), np.array([[0.3]])
    r = cast(pos, np.array([[math.pi / 2]]), centres, radii, 0.0, GEOM)[0, 0]
    assert r[60] == pytest.approx(1.2)  # now straight ahead


def test_returns_beyond_range_become_no_return():
    true = np.array([0.5, 1.9, np.inf, 1.95])
    noisy = finalize_returns(true, np.array([-0.6, 0.2, 0.1, -0.1]), GEOM)
    assert (
        noisy[0] == 0.0
        and np.isinf(noisy[1])
        and np.isinf(noisy[2])
        and noisy[3] == pytest.approx(1.85)
    )


def test_no_reading_is_range_max_once_rounded_to_float32():
    """A true range within float32's rounding of range_max reads no return, not range_max."""
    from sim_world.bitgen import Streams
    from sim_world.lidar import scan

    edge = GEOM.range_max_m - 3e-8  # rounds to range_max in float32
    assert np.float32(edge) == GEOM.range_max_m
    pos, heading = np.zeros((1, 1, 2)), np.zeros((1, 1))
    centres, radii = np.array([[[edge + 0.3, 0.0]]]), np.array([[0.3]])
    streams = Streams([np.random.default_rng(0)])
    reading = scan(pos, heading, centres, radii, 0.0, GEOM, 0.0, streams.bits)[0, 0, 60]
    assert np.isinf(reading)
    assert np.isinf(finalize_returns(np.array([edge]), np.zeros(1), GEOM)[0])


def test_scan_is_cast_then_finalize_returns_with_each_worlds_draws():
    from sim_world.bitgen import Streams
    from sim_world.lidar import scan

    world = random_world(np.random.default_rng(3))
    true = cast(*world, 0.0707, GEOM)
    streams = Streams([np.random.default_rng(s) for s in range(true.shape[0])])
    noisy = scan(*world, 0.0707, GEOM, 0.2, streams.bits)
    noise = np.zeros_like(true)
    for w in range(true.shape[0]):
        hits = true[w] < GEOM.range_max_m  # one draw per return, robot then beam order
        reference = np.random.default_rng(w)
        noise[w][hits] = 0.2 * reference.standard_normal(hits.sum())
        assert streams.generators[w].random() == reference.random()  # no draw more or less
    expected = finalize_returns(true, noise, GEOM)
    assert np.array_equal(noisy, expected)  # bit for bit, +inf included
