"""The jitted fast paths of the world step equal their numpy specifications bit for bit."""

import numpy as np
import pytest

from sim_world import contact, kernels, sensing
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
