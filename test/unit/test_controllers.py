"""The controllers that need no training: e from the neighbours, and the stream-controller's
law."""

from dataclasses import replace

import numpy as np
import pytest

from formation_control.controllers.stream import goal_frame_offset
from formation_control.controllers.tracking import TrackingController, TrackingParams
from formation_control.estimators import neighbour_error, outside_zone, within_reach
from formation_control.formation import FormationSetup
from formation_control.methods import controller_factory
from sim_world.dynamics import ALPHA, V
from sim_world.params import WorldParams
from sim_world.world import World

NOISELESS = WorldParams(noise_scale=0.0, lidar_noise_std_m=0.0)


def world_with_offset(offset_m, params=NOISELESS) -> World:
    """One world, followers on their slots except follower 0, moved by ``offset_m``."""
    world = World(params, [0])
    world.obs_radius_m[:] = 0.0
    world.state[0, 0, :2] += offset_m
    return world


def test_neighbour_error_is_exact_when_the_neighbours_hold_their_slots():
    world = world_with_offset([-0.8, 0.5])
    m = world.measure()
    est = neighbour_error(m, world.slots_m, world.slots_m)
    assert est[0, 0] == pytest.approx(world.tracking_error()[0, 0], abs=1e-9)
    # a follower that hears no neighbour has no estimate
    m.in_range[0, 1, 1:] = False
    assert np.isnan(neighbour_error(m, world.slots_m, world.slots_m)[0, 1]).all()


def test_one_robot_view_gives_the_same_neighbour_estimate():
    """The node holds its own slot (1, 2) and the formation's table; the batch holds all slots."""
    world = world_with_offset([0.3, -0.6])
    m = world.measure()
    batch = neighbour_error(m, world.slots_m, world.slots_m)[0, 2]
    one = neighbour_error(
        type(m)(**{k: v[:, 2:3] for k, v in vars(m).items()}), world.slots_m[2:3], world.slots_m
    )
    assert one[0, 0] == pytest.approx(batch, abs=1e-12)


def test_unheard_navigator_error_comes_from_neighbours_then_dead_reckoning():
    """A lost broadcast (``navigator_beyond_zone`` off: not heard says nothing of where it is)."""
    world = world_with_offset([1.0, 0.0])
    tracking = TrackingController(
        NOISELESS, world.slots_m, TrackingParams(navigator_beyond_zone=False)
    )
    tracking.reset()
    tracking.estimate_error(world.measure())
    m = world.measure()
    m.broadcast_valid[0, 0] = m.in_range[0, 0, 0] = False  # the navigator's radio is lost
    assert tracking.estimate_error(m)[0, 0] == pytest.approx([1.0, 0.0], abs=1e-9)
    before = tracking.estimate_error(m)[0, 0].copy()
    m.in_range[0, 0, :] = False  # and no neighbour is heard: dead reckoning from the last estimate
    v0 = tracking.nav_velocity.estimate_mps[0, 0]
    own = m.speed_mps[0, 0] * np.array([np.cos(m.heading_rad[0, 0]), np.sin(m.heading_rad[0, 0])])
    assert tracking.estimate_error(m)[0, 0] == pytest.approx(
        before + NOISELESS.dt_s * (own - v0), abs=1e-12
    )


def lost_pair_world() -> World:
    """Followers 0 and 1 (slots at 0 and 90 deg) moved (6, 6) m off theirs, out of the
    navigator's 7 m zone: each hears only the other, which keeps its place beside it."""
    world = World(NOISELESS, [0])
    world.obs_radius_m[:] = 0.0
    world.state[0, :2, :2] += 6.0
    return world


@pytest.mark.parametrize("beyond", [False, True])
def test_a_lost_pair_does_not_take_each_other_to_be_on_their_slots(beyond):
    """Each of the lost pair, hearing only the other, would take it to be on its slot and its
    own error to be 0 (session 25's world 15: the pair drove on, 44 m off, for 2000 steps).
    Knowing the navigator is beyond the zone, it keeps an estimate that puts it there: here
    its last measured error, (6, 6) m, which the dead reckoning carries on."""
    world = lost_pair_world()
    m = world.measure()
    assert not m.in_range[0, :2, 0].any() and m.in_range[0, 0, 2] and m.in_range[0, 1, 1]
    assert not m.in_range[0, :2, 3:].any()
    m_heard = world.measure()
    m_heard.in_range[0, :2, 0] = m_heard.broadcast_valid[0, :2] = True  # one step before
    tracking = TrackingController(
        NOISELESS, world.slots_m, TrackingParams(navigator_beyond_zone=beyond)
    )
    tracking.estimate_error(m_heard)
    e = tracking.estimate_error(m)[0, :2]
    if beyond:
        assert e == pytest.approx(world.tracking_error()[0, :2], abs=1e-9)
        assert (
            np.linalg.norm(e + world.slots_m[:2], axis=-1) >= NOISELESS.connection_zone_m
        ).all()
    else:
        assert e == pytest.approx(np.zeros((2, 2)), abs=1e-9)


def test_an_estimate_inside_the_zone_is_moved_out_to_its_edge():
    """Dead reckoning that puts the unheard navigator 3 m away is moved radially out to 7 m; one
    that puts it beyond the zone is kept."""
    slots = np.array([[2.1, 0.0]])
    e = np.array([[[0.9, 0.0]], [[-10.0, 1.0]]])  # (2, 1, 2): p_i - p_0 = (3, 0), (-7.9, 1)
    moved = outside_zone(e, slots, 7.0)
    assert moved[0, 0] == pytest.approx([7.0 - 2.1, 0.0])
    assert moved[1, 0] == pytest.approx(e[1, 0])


def test_an_estimate_beyond_the_navigators_reach_is_moved_back_to_it():
    """The navigator last known 8 m ahead (p_i - p_0 = (8, 0)) can have moved 3.5 m since: an
    estimate 5 m from there is moved back along the line to 3.5 m; one 2 m from there is kept."""
    slots = np.array([[2.1, 0.0]])
    anchor = np.array([[[8.0, 0.0]], [[8.0, 0.0]]])  # (2, 1, 2)
    e = np.array([[[8.0 - 2.1, 5.0]], [[8.0 - 2.1 + 2.0, 0.0]]])  # 5 m and 2 m off the anchor
    moved = within_reach(e, slots, anchor, np.full((2, 1), 3.5))
    assert moved[0, 0] + slots[0] - anchor[0, 0] == pytest.approx([0.0, 3.5])
    assert moved[1, 0] == pytest.approx(e[1, 0])


@pytest.mark.parametrize("reach", [False, True])
def test_a_lost_follower_cannot_push_the_navigator_beyond_its_reach(reach):
    """Follower 0, 10 m from the navigator (at rest) and hearing no one, drives at 0.5 m/s
    straight at where it was. Within 6 s it is 7 m from that place, and the zone's edge starts
    pushing the estimate ahead of it: without the bound the phantom recedes at the follower's
    own speed for as long as it drives (the chase that never ends); with it, no farther from
    the last known place than the navigator's top speed allows (0.35 m/s x 40 s = 14 m against
    17 m, and the gap grows by 0.15 m/s)."""
    world = World(NOISELESS, [0])
    world.obs_radius_m[:] = 0.0
    world.state[0, 0, :2] += 6.0  # p_i - p_0 = (8.1, 6): 10.06 m
    rel = world.state[0, 0, :2] - world.nav_state[0, :2]
    world.state[0, 0, ALPHA] = np.arctan2(-rel[1], -rel[0])
    world.state[0, 0, V] = 0.5
    m_heard = world.measure()
    m_heard.in_range[0, 0, 0] = m_heard.broadcast_valid[0, 0] = True  # the step before
    m = world.measure()
    assert not m.in_range[0, 0].any()
    tracking = TrackingController(
        NOISELESS, world.slots_m, TrackingParams(navigator_within_reach=reach)
    )
    anchor = tracking.estimate_error(m_heard)[0, 0] + world.slots_m[0]  # (8.1, 6) m
    steps = 400  # 40 s: 20 m driven
    for _ in range(steps):
        e = tracking.estimate_error(m)[0, 0]
    phantom_moved_m = np.linalg.norm(
        e + world.slots_m[0] - (anchor - 20.0 * rel / np.linalg.norm(rel))
    )
    if reach:  # where the two disagree, the navigator's reach wins: it cannot be farther
        since_s = (steps - 1) * NOISELESS.dt_s  # the first step alone is known: 0 s
        assert phantom_moved_m == pytest.approx(NOISELESS.nav_v_max_mps * since_s)
    else:
        assert np.linalg.norm(e + world.slots_m[0]) == pytest.approx(NOISELESS.connection_zone_m)
        assert phantom_moved_m == pytest.approx(20.0 - (np.linalg.norm(rel) - 7.0))


def test_goal_frame_offset_bends_round_a_cylinder_on_the_side_the_robot_is_on():
    r = np.array([[0.3, 0.3]])
    far, _ = goal_frame_offset(
        np.array([[[50.0, -5.0], [50.0, 5.0]]]), r, np.zeros((1, 1)), 0.4, 1.0, 1.0
    )
    assert far == pytest.approx(0.0, abs=1e-3)  # wide of c_bound, in an undisturbed flow
    # cylinder 1 m ahead on the goal line, just right of it: pass on the left (positive offset)
    right, right_side = goal_frame_offset(
        np.array([[[1.0, -0.05], [1.0, -0.05]]]), r, np.zeros((1, 1)), 0.4, 1.0, 1.0
    )
    left, left_side = goal_frame_offset(
        np.array([[[1.0, 0.05], [1.0, 0.05]]]), r, np.zeros((1, 1)), 0.4, 1.0, 1.0
    )
    assert (right > 0.1).all() and (left < -0.1).all()
    assert (right_side == 1).all() and (left_side == -1).all()
    assert right == pytest.approx(-left)
    # the same picture with the robot turned: the offset is relative to the goal, not the heading
    turn = 0.7
    c, s = np.cos(turn), np.sin(turn)
    turned = np.array(
        [[[c * 1.0 + s * 0.05, -s * 1.0 + c * 0.05]] * 2]
    )  # the centre seen after turning by +0.7
    assert goal_frame_offset(turned, r, np.full((1, 1), -turn), 0.4, 1.0, 1.0)[0] == pytest.approx(
        left
    )
    # once the cylinder is behind, only the flow bends the heading (no push to c_bound)
    behind, _ = goal_frame_offset(
        np.array([[[-1.0, 0.05], [-1.0, 0.05]]]), r, np.zeros((1, 1)), 0.4, 1.0, 1.0
    )
    assert np.abs(behind).max() < 0.1


def test_stream_controller_gets_round_obstacles_that_tracking_hits():
    """Noiseless, the navigator driven straight, a disc 4 m ahead of follower 0, just off its way
    or dead on it (one world per case). Tracking runs into most; the stream controller touches
    none and is back near its slot at the end."""
    cases = [
        (lat, r, v)
        for lat in (-0.2, -0.05, 0.0, 0.05, 0.2)
        for r in (0.1, 0.3, 0.5)
        for v in (0.2, 0.35)
    ]
    lat, r, v = (np.array(c) for c in zip(*cases))
    params = replace(NOISELESS, obstacles_min=1, obstacles_max=1)
    results = {}
    for name in ("tracking", "stream-controller"):
        world = World(params, [3] * len(cases))
        nav = world.nav_state.copy()
        nav[:, 2], nav[:, 3:] = v, 0.0  # straight along +x at v
        world.state[..., 3] = 0.0
        world.obs_centre_m[:, 0] = world.state[:, 0, :2] + np.stack(
            [np.full_like(lat, 4.0), lat], axis=-1
        )
        world.obs_radius_m[:, 0] = r
        controller = controller_factory(name, params)(FormationSetup.of_world(world))
        controller.reset()
        touched = np.zeros(len(cases), bool)
        for _ in range(500):
            u = controller.act(world.measure())
            nav[:, 0] += v * params.dt_s
            touched |= world.step(u, nav)[:, 0]
        results[name] = touched, np.linalg.norm(world.tracking_error()[:, 0], axis=-1)
    assert results["tracking"][0].mean() > 0.5
    touched, final_error_m = results["stream-controller"]
    assert not touched.any()
    assert final_error_m.max() < 0.5


def test_estimate_error_needs_no_reset_first():
    """A fresh controller estimates e at once, the navigator heard or not (it raised before)."""
    world = world_with_offset([0.3, 0.0], replace(NOISELESS, connection_zone_m=1.0))
    ctl = TrackingController(world.params, world.slots_m)
    e = ctl.estimate_error(world.measure())  # no follower hears the navigator 2.1 m away
    assert e.shape == (1, 4, 2) and np.isfinite(e).all()


def test_along_track_gain_sets_the_speed_and_position_gain_the_heading():
    """With the navigator driving along +x at 0.3 m/s: an error along x changes the desired
    speed by k_along per metre whatever k_pos is, and one across x turns the desired heading by
    atan(k_pos * error / speed) whatever k_along is."""
    world = world_with_offset([0.0, 0.0])
    m = world.measure()
    e = np.zeros((1, 4, 2))  # (W, F, 2)
    e[0, 0] = [-0.4, 0.0]  # follower 0 behind its slot
    e[0, 1] = [0.0, 0.5]  # follower 1 left of its slot
    for k_along, k_pos in [(0.15, 0.15), (0.3, 0.15), (0.15, 0.05)]:
        ctl = TrackingController(
            world.params, world.slots_m, TrackingParams(k_pos=k_pos, k_along=k_along)
        )
        ctl.nav_velocity.estimate_mps = np.tile([0.3, 0.0], (1, 4, 1))
        desired, _ = ctl.desired_velocity(m, e_m=e)
        assert desired[0, 0] == pytest.approx([0.3 + 0.4 * k_along, 0.0])
        assert np.arctan2(desired[0, 1, 1], desired[0, 1, 0]) == pytest.approx(
            np.arctan2(-k_pos * 0.5, 0.3)
        )


@pytest.mark.parametrize("backend", ["numba", "python"])
def test_residual_observer_base_block_is_stream_controllers_action(backend):
    """The observer shares its error estimator with its base controller (one estimate per
    step): the base block is still exactly what a stream-controller of its own does, in noisy
    worlds where some robots avoid and others do not (the controller skips the avoiding law
    only when none does)."""
    from formation_control.controllers.stream import StreamController
    from formation_control.policy.observer import Observer

    params = replace(WorldParams(), obstacles_min=6, obstacles_max=10)
    world = World(params, [0, 1, 2])
    setup = FormationSetup.of_world(world)
    observer = Observer(params, setup, backend=backend, base=True)
    alone = StreamController(
        params,
        setup.slots_m,
        setup.beam_angles_rad,
        backend=backend,
        formation_slots_m=setup.formation_slots_m,
    )
    observer.reset()
    alone.reset()
    limits = np.array([params.a_max_mps2, params.beta_max_radps2])
    mixed = 0
    for _ in range(300):
        m = world.measure()
        base_n = observer.observe(m).base_n
        u = alone.act(m)
        assert np.array_equal(base_n, np.clip(u / limits, -1.0, 1.0))
        avoiding = alone.avoidance.avoid.any(axis=-1)
        mixed += avoiding.any() and not avoiding.all()
        world.step(u)
    assert mixed > 0


def test_act_with_gain_reruns_the_last_step_with_other_gains_and_steps_nothing():
    """k_stream = the default everywhere gives act's own inputs; another k changes the
    inputs of avoiding followers only; and a run that asks act_with_gain every step is the run
    that never asks (nothing of the controller is stepped by it)."""
    params = WorldParams(obstacles_min=6, obstacles_max=10)
    runs = []
    for probe in (False, True):
        world = World(params, [11, 12])
        ctl = controller_factory("stream-controller", params)(FormationSetup.of_world(world))
        ctl.reset()
        inputs, changed, avoided = [], 0, 0
        for _ in range(300):
            u = ctl.act(world.measure())
            if probe:
                k0 = np.full(u.shape[:2], ctl.gains.k_stream)
                assert np.array_equal(ctl.act_with_gain(k0), u)
                other = ctl.act_with_gain(2.0 * k0)
                avoiding = ctl.avoidance.avoid.any(axis=-1)
                assert np.array_equal(other[~avoiding], u[~avoiding])
                changed += int(np.any(other[avoiding] != u[avoiding]))
                avoided += int(avoiding.any())
            inputs.append(u)
            world.step(u)
        runs.append(np.array(inputs))
    assert np.array_equal(runs[0], runs[1])
    assert avoided > 20 and changed > avoided // 2
