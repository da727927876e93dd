"""The jitted fast paths of the world step equal their numpy specifications bit for bit."""

import numpy as np
import pytest

from sim_world import contact, kernels, sensing
from sim_world.bitgen import addresses
from sim_world.dynamics import apply_limits, clip_inputs, process_noise, unicycle_step
from sim_world.params import WorldParams

P = WorldParams()


def test_follower_step_is_the_numpy_composition():
    rng = np.random.default_rng(0)
    state = rng.normal(size=(64, 4, 5)) * [3, 3, 0.4, 4, 1]  # (W, F, 5)
    state[:5, :, 4] = 0.0  # straight on: np.sinc's zero branch
    accel = rng.normal(size=(64, 4, 2)) * 2  # beyond the limits
    accel[0, 0, 0] = np.nan
    normal = rng.normal(size=(64, 4, 5))
    std = np.array([0.01, 0.02, 0.03, 0.04, 0.05])
    limits = (P.a_max_mps2, P.beta_max_radps2, P.v_max_mps, P.omega_max_radps)
    expected = unicycle_step(state, clip_inputs(accel, *limits[:2]), P.dt_s)
    expected += process_noise(state, std, normal)
    apply_limits(expected, *limits[2:])
    fast = kernels.follower_step(state, accel, std, normal, P.dt_s, *limits)
    assert np.array_equal(fast, expected, equal_nan=True)


@pytest.mark.parametrize("seed", range(5))
def test_resolve_contacts_is_the_numpy_specification(seed):
    rng = np.random.default_rng(seed)
    W, F, n_obs = 200, 4, 6
    state = np.zeros((W, F, 5))
    state[..., :2] = rng.uniform(-0.5, 0.5, size=(W, F, 2))  # crowded: pairs overlap
    state[..., 2] = rng.uniform(0.0, 0.5, size=(W, F))
    state[..., 3] = rng.uniform(-np.pi, np.pi, size=(W, F))
    state[0, 1, :2] = state[0, 0, :2]  # coincident centres: pushed backward
    centres = rng.uniform(-0.8, 0.8, size=(W, n_obs, 2))
    radii = np.where(rng.random((W, n_obs)) < 0.3, 0.0, rng.uniform(0.1, 0.5, size=(W, n_obs)))
    centres[1, 0], radii[1, 0] = state[1, 2, :2], 0.3  # a follower at an obstacle's centre
    expected, fast = state.copy(), state.copy()
    flags = contact.resolve_contacts(expected, centres, radii, P.body_radius_m)
    fast_flags = kernels.resolve_contacts(fast, centres, radii, P.body_radius_m)
    assert flags[0].any() and flags[1].any()  # the case exercises both kinds
    assert np.array_equal(fast, expected)
    for a, b in zip(fast_flags, flags):
        assert np.array_equal(a, b)


def test_measure_agents_is_the_numpy_specification():
    rng = np.random.default_rng(1)
    W, F = 300, 4
    agents = rng.uniform(-4.0, 4.0, size=(W, F + 1, 2))  # (W, N, 2), navigator first
    heading = rng.uniform(-np.pi, np.pi, size=(W, F))
    normal = rng.normal(size=(W, F, 2 * (F + 1) + 1))
    zone, r_std, b_std = 5.0, 0.1, 0.05
    expected = sensing.measure_agents(
        agents,
        heading,
        zone,
        r_std * normal[..., : F + 1],
        b_std * normal[..., F + 1 : 2 * F + 2],
        b_std * normal[..., -1],
    )
    fast = kernels.measure_agents(agents[:, 0], agents[:, 1:], heading, zone, r_std, b_std, normal)
    assert expected["in_range"].any() and not expected["in_range"].all()
    assert set(fast) == set(expected)
    for k in expected:
        assert np.array_equal(fast[k], expected[k], equal_nan=True), k


def _bits(rng: np.random.Generator) -> tuple:
    return tuple(sorted(rng.bit_generator.state["state"].items()))


@pytest.mark.parametrize("seed", range(3))
def test_respawn_obstacles_is_the_numpy_specification(seed):
    """Draw for draw from each world's own Generator: the same obstacles, and every stream left
    where the numpy loop leaves it."""
    from sim_world import scenario

    rng = np.random.default_rng(seed)
    W, F, n_obs = 100, 4, 5
    nav = np.zeros((W, 5))
    nav[:, :2] = rng.uniform(-20.0, 20.0, size=(W, 2))
    nav[:, 3] = rng.uniform(-np.pi, np.pi, size=W)
    followers = nav[:, None, :2] + rng.uniform(-2.0, 2.0, size=(W, F, 2))
    centres = nav[:, None, :2] + rng.uniform(-9.0, 9.0, size=(W, n_obs, 2))  # some outside
    radii = np.where(rng.random((W, n_obs)) < 0.2, 0.0, rng.uniform(0.1, 0.5, size=(W, n_obs)))
    expected_c, expected_r = centres.copy(), radii.copy()
    spec_rngs = [np.random.default_rng(1000 + w) for w in range(W)]
    out = scenario.outside_square(centres, radii, nav[:, :2], P.area_half_width_m)
    assert 5 < out.sum() < out.size  # the case respawns some, not all
    for w, o in zip(*np.nonzero(out)):
        expected_c[w, o], expected_r[w, o] = scenario.respawn_obstacle(
            P, spec_rngs[w], nav[w, :2], nav[w, 3], followers[w]
        )
    fast_rngs = [np.random.default_rng(1000 + w) for w in range(W)]
    kernels.respawn_obstacles(P, addresses(fast_rngs), centres, radii, nav, followers)
    assert np.array_equal(centres, expected_c) and np.array_equal(radii, expected_r)
    assert [_bits(g) for g in fast_rngs] == [_bits(g) for g in spec_rngs]


def test_respawn_obstacles_refuses_impossible_placements():

    far = WorldParams(area_half_width_m=3.0, respawn_ahead_m=5.0)  # 5 m > the square's corner
    centres, radii = np.full((2, 1, 2), 10.0), np.full((2, 1), 0.3)
    centres[0] = 0.0  # world 0 keeps its obstacle; world 1 cannot replace its own
    with pytest.raises(ValueError, match="world 1: no obstacle respawns .* respawn_ahead_m = 5 m"):
        kernels.respawn_obstacles(
            far,
            addresses([np.random.default_rng(s) for s in range(2)]),
            centres,
            radii,
            np.zeros((2, 5)),
            np.zeros((2, 4, 2)),
        )


def test_navigator_advance_is_the_numpy_specification():
    from sim_world.navigator import goal_reached, navigator_step
    from sim_world.scenario import next_goal

    rng = np.random.default_rng(3)
    W = 400
    state = np.zeros((W, 5))
    state[:, :2] = rng.uniform(-5.0, 5.0, size=(W, 2))
    state[:, 2] = rng.uniform(0.0, P.nav_v_max_mps, size=W)
    state[:, 3] = rng.uniform(-np.pi, np.pi, size=W)
    goal = state[:, :2] + rng.uniform(-1.0, 1.0, size=(W, 2))
    goal[:50] = state[:50, :2]  # on the goal already: reached, zero heading error
    expected = navigator_step(state, goal, P)
    reached = goal_reached(expected, goal, P)
    spec_rngs = [np.random.default_rng(2000 + w) for w in range(W)]
    expected_goal = goal.copy()
    for w in np.flatnonzero(reached):
        expected_goal[w] = next_goal(P, spec_rngs[w], goal[w], expected[w, 3])
    fast_rngs = [np.random.default_rng(2000 + w) for w in range(W)]
    fast = kernels.navigator_advance(state, goal, P, addresses(fast_rngs))
    assert np.array_equal(fast, expected)
    assert np.array_equal(goal, expected_goal)
    assert [_bits(g) for g in fast_rngs] == [_bits(g) for g in spec_rngs]
    assert reached.any() and not reached.all()


def test_jitted_navigators_drive_the_specifications_paths_and_goals():
    from functools import partial

    from sim_world.navigator import Navigators

    fast_params = WorldParams(nav_goal_min_m=1.0, nav_goal_max_m=2.0)  # goals reached often
    spec = Navigators(fast_params, [np.random.default_rng(s) for s in range(8)])
    rngs = [np.random.default_rng(s) for s in range(8)]
    fast = Navigators(fast_params, rngs)
    advance = partial(kernels.navigator_advance, bitgens=addresses(rngs))
    goals = 0
    for _ in range(300):
        before = spec.goal_m.copy()
        assert np.array_equal(fast.step(advance), spec.step())
        assert np.array_equal(fast.goal_m, spec.goal_m)
        goals += int((spec.goal_m != before).any(axis=1).sum())
    assert goals > 20


def test_wrap_is_wrap_angle_bit_for_bit():
    from sim_world.dynamics import wrap_angle

    rng = np.random.default_rng(4)
    edges = [0.0, -0.0, np.pi, -np.pi, 2 * np.pi, -2 * np.pi, 3 * np.pi, 1e-300, -1e-300, 1e9]
    angles = np.concatenate([edges, rng.normal(scale=4.0, size=10_000), [np.nan, np.inf]])
    fast = np.array([kernels._wrap(a) for a in angles])
    with np.errstate(invalid="ignore"):  # mod(inf): nan, as the kernel gives
        expected = wrap_angle(angles)
    assert np.array_equal(fast, expected, equal_nan=True)


def test_mod_two_pi_is_np_mod_bit_for_bit():
    """Every branch and its edges (a period on either side, -0, exact multiples, NaN, inf)."""
    two_pi = 2.0 * np.pi
    rng = np.random.default_rng(5)
    edges = [0.0, -0.0, two_pi, -two_pi, 2 * two_pi, -2 * two_pi, 3 * two_pi, -1e-300, 1e-300]
    edges += [np.nextafter(e, d) for e in (two_pi, -two_pi, 2 * two_pi) for d in (0, 100)]
    values = np.concatenate([edges, rng.uniform(-15.0, 30.0, 20_000), [1e9, np.nan, np.inf]])
    fast = np.array([kernels.mod_two_pi(v) for v in values])
    with np.errstate(invalid="ignore"):
        expected = np.mod(values, two_pi)
    assert np.array_equal(fast.view(np.int64)[:-2], expected.view(np.int64)[:-2])
    assert np.isnan(fast[-2:]).all() and np.isnan(expected[-2:]).all()
