import numpy as np
import pytest

from formation_control.controllers.tracking import TrackingController
from formation_control.rollout import run_episodes
from sim_world.contact import resolve_contacts
from sim_world.params import WorldParams
from sim_world.world import World

P = WorldParams()


def rollout_arrays(seeds, steps=60, params=P):
    _, rec = run_episodes(
        params, lambda w: TrackingController(params, w.slots_m), seeds, steps, record_world=0
    )
    return rec.arrays()


def test_same_seed_same_run():
    a, b = rollout_arrays([7]), rollout_arrays([7])
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_different_seeds_differ():
    assert not np.array_equal(
        rollout_arrays([7])["followers_m"], rollout_arrays([8])["followers_m"]
    )


def test_a_world_is_the_same_alone_or_in_a_batch():
    alone = rollout_arrays([5])
    batched = rollout_arrays([5, 1, 2, 3])
    for k in alone:
        assert np.array_equal(alone[k], batched[k], equal_nan=True), k


def run_world(world: World, accel: np.ndarray) -> list[tuple]:
    """Step ``world`` with ``accel`` (T, W, F, 2); every step's state, navigator, goals,
    obstacles and measurements."""
    out = []
    for a in accel:
        world.step(a)
        m = world.measure()
        out.append(
            (world.state.copy(), world.nav_state, world.goal_m, world.obs_centre_m.copy())
            + (m.scan_m, m.range_m, m.bearing_rad, m.broadcast_bearing_rad)
        )
    return out


def test_a_noise_that_is_off_draws_nothing_and_changes_nothing(monkeypatch):
    """Noiseless process and sensing (and a noiseless lidar) skip their draws; the run is bit
    for bit the one that draws and scales them by 0."""
    import sim_world.world as world_module
    from sim_world.noise import BlockNormal, Zeros

    quiet = WorldParams(noise_scale=0.0, lidar_noise_std_m=0.0)
    accel = np.random.default_rng(1).uniform(-0.3, 0.3, size=(300, 3, P.n_followers, 2))
    skipping = World(quiet, [4, 5, 6])
    assert isinstance(skipping._process, Zeros) and isinstance(skipping._sensing, Zeros)
    lidar_before = [g.bit_generator.state for g in skipping._lidar.generators]
    fast = run_world(skipping, accel)
    assert [g.bit_generator.state for g in skipping._lidar.generators] == lidar_before
    monkeypatch.setattr(
        world_module,
        "block_normal",
        lambda gens, stream, shape, noisy: BlockNormal([g[stream] for g in gens], shape),
    )
    drawing = World(quiet, [4, 5, 6])
    assert isinstance(drawing._process, BlockNormal)
    for a, b in zip(fast, run_world(drawing, accel)):
        for x, y in zip(a, b):
            assert np.array_equal(x, y, equal_nan=True)


def test_a_copied_or_pickled_world_runs_on_as_the_original_from_its_own_streams():
    """The jitted respawns draw through generator addresses: a copy must use its own."""
    import copy
    import pickle

    accel = np.random.default_rng(2).uniform(-0.3, 0.3, size=(400, 2, P.n_followers, 2))
    world = World(P, [3, 4])
    run_world(world, accel[:50])
    twins = [copy.deepcopy(world), pickle.loads(pickle.dumps(world))]
    expected = run_world(world, accel[50:])  # the original first: a shared stream would show
    for twin in twins:
        for a, b in zip(expected, run_world(twin, accel[50:])):
            for x, y in zip(a, b):
                assert np.array_equal(x, y, equal_nan=True)


def test_reset_at_restarts_only_those_worlds_as_new_worlds_of_their_seeds():
    rng = np.random.default_rng(0)
    F = P.n_followers
    before = rng.uniform(-0.3, 0.3, size=(37, 3, F, 2))  # 37: mid-way through a noise block
    after = rng.uniform(-0.3, 0.3, size=(150, 3, F, 2))
    world, untouched = World(P, [1, 2, 3]), World(P, [1, 2, 3])
    run_world(world, before), run_world(untouched, before)
    world.reset_at([1], seeds=[9])
    assert world.seeds == [1, 9, 3]
    assert np.array_equal(world.state[1], World(P, [9]).state[0])
    fresh = run_world(World(P, [9]), after[:, 1:2])
    others = run_world(untouched, after)
    for k, (got, new, old) in enumerate(zip(run_world(world, after), fresh, others)):
        for a, b, c in zip(got, new, old):
            assert np.array_equal(a[1], b[0], equal_nan=True), k  # the reset world: a new one
            assert np.array_equal(a[[0, 2]], c[[0, 2]], equal_nan=True), k  # the others run on
    for worlds, seeds, error in [
        ([0, 2], [4], "2 worlds to reset but 1 seeds"),
        ([3], None, "no world 3 to reset: worlds are 0..2"),
        ([-1], [4], "no world -1"),
        ([0, 0], [4, 5], "named twice"),
        (np.array([True, False, True]), None, "must be indices"),
        ([0], [-5], "non-negative integers"),
        ([0], [1.7], "non-negative integers"),
    ]:
        with pytest.raises(ValueError, match=error):
            world.reset_at(worlds, seeds)
        assert world.seeds == [1, 9, 3]  # refused before anything changed


def test_measurements_shapes_and_relative_position():
    world = World(WorldParams(noise_scale=0.0), [0, 1])
    m = world.measure()
    F = P.n_followers
    assert m.scan_m.shape == (2, F, P.lidar_n_beams)
    assert m.range_m.shape == (2, F, F + 1) and m.in_range.shape == (2, F, F + 1)
    assert np.allclose(
        m.relative_to_navigator() - world.slots_m, world.tracking_error(), atol=1e-12
    )
    assert not m.in_range[:, np.arange(F), np.arange(F) + 1].any()  # own entries


def test_connection_zone_cuts_off_sensing():
    world = World(WorldParams(noise_scale=0.0, connection_zone_m=3.0), [0])
    m = world.measure()
    assert m.broadcast_valid.all()  # 2.1 m from the navigator
    assert m.in_range[0, 0].tolist() == [
        True,
        False,
        True,
        False,
        True,
    ]  # neighbours at 2.97 m in, 4.2 m out
    assert np.isnan(m.relative_to_navigator()).sum() == 0
    far = World(WorldParams(noise_scale=0.0, connection_zone_m=2.0), [0]).measure()
    assert not far.broadcast_valid.any() and np.isnan(far.relative_to_navigator()).all()


def test_contact_pushes_out_and_stops():
    state = np.zeros((1, 2, 5))
    state[0, 0] = [1.0, 0.0, 0.4, 0.0, 0.0]  # inside the obstacle's reach
    state[0, 1] = [5.0, 0.0, 0.4, 0.0, 0.0]
    centre, radius = np.array([[[1.2, 0.0]]]), np.array([[0.3]])
    obstacle, pair = resolve_contacts(state, centre, radius, 0.07)
    assert obstacle.tolist() == [[True, False]] and not pair.any()
    assert np.hypot(*(state[0, 0, :2] - centre[0, 0])) >= 0.37 - 1e-12
    assert state[0, 0, 2] == 0.0 and state[0, 1, 2] == 0.4


def test_follower_pair_contact():
    state = np.zeros((1, 2, 5))
    state[0, 0, :3] = [0.0, 0.0, 0.3]
    state[0, 1, :3] = [0.1, 0.0, 0.3]
    obstacle, pair = resolve_contacts(state, np.zeros((1, 0, 2)), np.zeros((1, 0)), 0.0707)
    assert pair.all() and not obstacle.any()
    assert np.hypot(*(state[0, 0, :2] - state[0, 1, :2])) >= 2 * 0.0707 - 1e-12
    assert np.all(state[0, :, 2] == 0.0)


def test_a_pushed_out_follower_is_free_to_drive_away():
    """A push leaves footprints touching to within a rounding error, often inside (here by
    6e-16 m, as met in evaluation world 17 of noiseless/dense): that is no longer a contact,
    so two followers pushed apart at rest that then drive apart separate. Before, both stayed in
    contact for the rest of the episode: their speed was zeroed every step, and a unicycle at
    rest does not move."""
    from dataclasses import replace

    params = replace(P, n_followers=2, slot_angles_deg=(0.0, 180.0), noise_scale=0.0)
    params = replace(params, lidar_noise_std_m=0.0, obstacles_min=0, obstacles_max=1)
    world = World(params, [0])
    world.obs_radius_m[:] = 0.0
    world.state[0, :, :] = 0.0
    world.state[0, 0, :2], world.state[0, 1, :2] = [11.813, 9.913], [11.834000000000001, 9.959]
    no_obstacle = np.zeros((1, 1, 2)), np.zeros((1, 1))
    assert resolve_contacts(world.state, *no_obstacle, params.body_radius_m)[1].all()
    reach = 2 * params.body_radius_m
    gap = np.hypot(*(world.state[0, 0, :2] - world.state[0, 1, :2])) - reach
    assert -1e-15 < gap < 0.0  # pushed out to within a rounding error, inside
    away = np.arctan2(*(world.state[0, 0, 1::-1] - world.state[0, 1, 1::-1]))
    world.state[0, 0, 3], world.state[0, 1, 3] = away, away + np.pi  # facing apart
    push = np.broadcast_to([params.a_max_mps2, 0.0], (1, 2, 2)).copy()
    for _ in range(3):
        assert not world.step(push).any()
    assert np.hypot(*(world.state[0, 0, :2] - world.state[0, 1, :2])) > reach + 1e-4


def test_step_refuses_inputs_of_the_wrong_shape():
    world = World(P, [1, 2, 3])
    for shape in [(1, P.n_followers, 2), (3, P.n_followers, 3), (P.n_followers, 2)]:
        with pytest.raises(ValueError, match=r"accel must be \(W, F, 2\) = \(3, 4, 2\)"):
            world.step(np.zeros(shape))


def test_step_refuses_nan_and_keeps_the_state_while_inf_saturates():
    world, twin = World(P, [1, 2, 3]), World(P, [1, 2, 3])
    accel = np.zeros((3, P.n_followers, 2))
    accel[2, 1, 0] = np.nan
    before = world.state.copy()
    with pytest.raises(ValueError, match=r"accel is NaN \(first at world 2, follower 1\)"):
        world.step(accel)
    assert np.array_equal(world.state, before)  # nothing stepped, no noise drawn
    accel[2, 1, 0] = np.inf
    world.step(accel)
    accel[2, 1, 0] = P.a_max_mps2
    twin.step(accel)
    assert np.array_equal(world.state, twin.state)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: World(P, [1.5]), "seeds must be non-negative integers"),
        (lambda: World(P, [-1]), "seeds must be non-negative integers"),
        (lambda: World(P, 3), "seeds must be a sequence of integers"),
        (lambda: World(P, [0, 1]).reset_at(0), "worlds must be a sequence of indices"),
        (lambda: World(P, [0, 1]).reset_at([0], [True]), "seeds must be non-negative integers"),
        (
            lambda: World(P, [0, 1]).step(np.zeros((2, P.n_followers, 2)), np.zeros((1, 3))),
            r"nav_state must be \(W, 5\) = \(2, 5\)",
        ),
        (lambda: WorldParams(n_followers=2.5), "n_followers=2.5 must be an integer"),
    ],
)
def test_bad_world_input_is_one_clear_error(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_kernel_threads_are_clamped_to_what_numba_started():
    import numba

    from sim_world.threads import set_kernel_threads

    before = numba.get_num_threads()
    try:
        assert set_kernel_threads(1) == 1 == numba.get_num_threads()
        assert set_kernel_threads(0) == 1
        assert set_kernel_threads(10_000) == numba.config.NUMBA_NUM_THREADS
    finally:
        numba.set_num_threads(before)
