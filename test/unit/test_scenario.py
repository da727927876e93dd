import numpy as np
import pytest

from sim_world import scenario
from sim_world.params import WorldParams
from sim_world.world import World

P = WorldParams()


@pytest.mark.parametrize("seed", range(50))
def test_initial_obstacles_follow_the_rules(seed):
    world = World(P, [seed])
    radii = world.obs_radius_m[0]
    present = radii > 0
    assert P.obstacles_min <= present.sum() <= P.obstacles_max
    assert np.all(
        (radii[present] >= P.obstacle_radius_min_m) & (radii[present] <= P.obstacle_radius_max_m)
    )
    off = np.abs(world.obs_centre_m[0, present] - world.nav_state[0, :2])
    assert np.all(off <= P.area_half_width_m)
    slots = world.slots_m + world.nav_state[0, :2]
    for c, r in zip(world.obs_centre_m[0, present], radii[present]):
        assert np.all(np.hypot(*(slots - c).T) - r >= P.d_risk_m)


def test_counts_cover_the_whole_range():
    counts = {int((World(P, [s]).obs_radius_m[0] > 0).sum()) for s in range(60)}
    assert counts == set(range(P.obstacles_min, P.obstacles_max + 1))


def test_followers_start_on_slots_at_rest_heading_like_navigator():
    world = World(P, [3, 4])
    assert np.allclose(world.tracking_error(), 0.0)
    assert np.all(world.state[..., 2] == 0.0) and np.all(world.state[..., 4] == 0.0)
    assert np.allclose(world.state[..., 3], world.nav_state[:, None, 3])


def test_slots_are_on_the_circle():
    slots = scenario.formation_slots(P)
    assert np.allclose(np.hypot(*slots.T), 2.1)
    assert np.allclose(slots[1], [0.0, 2.1])


def test_respawn_keeps_density_and_lands_ahead():
    world = World(WorldParams(noise_scale=0.0), range(4))
    counts = (world.obs_radius_m > 0).sum(axis=1)
    respawned = 0
    for _ in range(1500):  # ~50 m of travel: every obstacle leaves the square at least once
        before = world.obs_centre_m.copy()
        world.step(np.zeros((4, P.n_followers, 2)))
        assert np.array_equal((world.obs_radius_m > 0).sum(axis=1), counts)
        moved = np.any(world.obs_centre_m != before, axis=-1) & (world.obs_radius_m > 0)
        for w, o in zip(*np.nonzero(moved)):
            respawned += 1
            heading = world.nav_state[w, 3]
            offset = world.obs_centre_m[w, o] - world.nav_state[w, :2]
            assert offset @ [np.cos(heading), np.sin(heading)] >= P.respawn_ahead_m
        off = np.max(np.abs(world.obs_centre_m - world.nav_state[:, None, :2]), axis=-1)
        assert np.all(off[world.obs_radius_m > 0] <= P.area_half_width_m)
    assert respawned >= counts.sum()


def test_navigator_reaches_goals_and_draws_new_ones():
    world = World(WorldParams(noise_scale=0.0), [0])
    goals = {tuple(world.goal_m[0])}
    for _ in range(2500):
        world.step(np.zeros((1, P.n_followers, 2)))
        goals.add(tuple(world.goal_m[0]))
    assert len(goals) >= 4  # 87 m of travel, goals 10-20 m apart


def test_impossible_placements_are_refused_not_looped_forever():
    """Parameters under which no obstacle can be placed end with the reason, not a hang."""
    cramped = WorldParams(area_half_width_m=1.0, d_risk_m=3.0)  # the square hugs the slots
    with pytest.raises(ValueError, match="no obstacle fits .* clear of the formation's slots"):
        World(cramped, [0])
    far = WorldParams(area_half_width_m=3.0, respawn_ahead_m=5.0)  # 5 m > the square's corner
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="no obstacle respawns .* respawn_ahead_m = 5 m"):
        scenario.respawn_obstacle(far, rng, np.zeros(2), 0.0, np.zeros((4, 2)))
