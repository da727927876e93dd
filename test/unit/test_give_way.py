"""Give way (``avoidance/give_way.py``): brake for a moving neighbour on a collision course from
the right, and only then."""

from __future__ import annotations

import numpy as np
import pytest

from formation_control.avoidance.give_way import GiveWay
from formation_control.encounters import SCENES, run_scene, scene_world
from sim_world.params import WorldParams
from sim_world.sensing import Measurements

DT_S = 0.1


def measure(own_m, heading_rad, speed_mps, other_m) -> Measurements:
    """One follower (agent 1) seeing the navigator (agent 0, far away) and one neighbour
    (agent 2), noiselessly; the own entry is nan as in ``World.measure``."""
    d = np.asarray(other_m, dtype=float) - own_m
    return Measurements(
        scan_m=np.full((1, 1, 120), np.inf),
        speed_mps=np.array([[speed_mps]]),
        heading_rad=np.array([[heading_rad]]),
        yaw_rate_radps=np.zeros((1, 1)),
        range_m=np.array([[[20.0, np.nan, np.hypot(*d)]]]),
        bearing_rad=np.array([[[0.0, np.nan, np.arctan2(d[1], d[0]) - heading_rad]]]),
        in_range=np.array([[[False, False, True]]]),
        broadcast_bearing_rad=np.zeros((1, 1)),
        broadcast_valid=np.zeros((1, 1), dtype=bool),
    )


def run(
    other_start_m, other_velocity_mps, steps=120, confirm_steps=1, own_accel_mps2=0.0
) -> list[bool]:
    """The robot drives along +x from the origin at 0.3 m/s, or from 0.5 m/s braking at
    ``own_accel`` < 0 to a stop; the neighbour moves straight. Returns the per-step answers."""
    rule = GiveWay(
        DT_S,
        range_m=3.0,
        horizon_s=8.0,
        miss_m=0.5,
        min_speed_mps=0.1,
        velocity_filter=0.2,
        confirm_steps=confirm_steps,
    )
    own_speed_mps = 0.3 if own_accel_mps2 == 0.0 else 0.5
    own, other = np.zeros(2), np.asarray(other_start_m, dtype=float)
    answers = []
    for _ in range(steps):
        answers.append(bool(rule.update(measure(own, 0.0, own_speed_mps, other))[0, 0]))
        own = own + [own_speed_mps * DT_S, 0.0]
        other = other + np.asarray(other_velocity_mps) * DT_S
        own_speed_mps = max(own_speed_mps + own_accel_mps2 * DT_S, 0.0)
    return answers


def test_gives_way_to_a_crosser_from_the_right_until_it_has_crossed():
    """Both reach (3, 0) at 10 s, the neighbour at a constant bearing of -45 deg: the robot
    gives way once within range_m (3 m, from 2.9 s on) and holds it while the range falls
    (here, the robot driving on regardless, until they meet)."""
    answers = run([3.0, -3.0], [0.0, 0.3])
    first = answers.index(True)
    assert 28 <= first <= 32
    assert all(answers[first:95])
    assert not any(answers[105:])  # past each other: the range grows
    confirmed = run([3.0, -3.0], [0.0, 0.3], confirm_steps=10)
    assert confirmed.index(True) == first + 9


@pytest.mark.parametrize(
    "start, velocity, accel, why",
    [
        ([3.0, 3.0], [0.0, -0.3], 0.0, "from the left: the other gives way"),
        ([2.0, -0.3], [0.0, 0.0], 0.0, "standing: the lidar avoidance's"),
        ([0.6, -0.3], [0.0, 0.0], -0.3125, "standing, while the robot brakes hard"),
        ([0.0, -0.6], [0.3, 0.0], 0.0, "abeam, the same velocity: no closing"),
        ([3.0, -3.0], [0.0, -0.3], 0.0, "on the right, moving away"),
    ],
)
def test_does_not_give_way_otherwise(start, velocity, accel, why):
    assert not any(run(start, velocity, own_accel_mps2=accel)), why


def test_a_fast_tracking_law_passes_the_crossing_only_by_giving_way():
    """k_along 0.3 keeps the follower close enough to its slot to meet the crosser (session
    23's finding); giving way within 1.5 m (a course held 5 steps) passes the encounter."""
    from formation_control.controllers.stream import StreamController, StreamControllerParams
    from formation_control.controllers.tracking import TrackingParams

    scene = next(s for s in SCENES if s.name == "crossing")

    def factory(give_way_range_m):
        def make(setup):
            return StreamController(
                world,
                setup.slots_m,
                setup.beam_angles_rad,
                gains=StreamControllerParams(give_way_range_m=give_way_range_m),
                tracking=TrackingParams(k_along=0.3),
                formation_slots_m=setup.formation_slots_m,
            )

        return make

    world = scene_world(WorldParams(), scene).params
    without = run_scene(WorldParams(), scene, factory(0.0))
    with_rule = run_scene(WorldParams(), scene, factory(1.5))
    assert not without["passed"] and without["clearance_min_m"] < 0.1
    assert with_rule["passed"] and with_rule["clearance_min_m"] > 0.3


class PlainGiveWay:
    """The rule written plainly, one follower and one neighbour at a time, from the stacked
    world-frame vectors (``Measurements.agent_offsets_m``, ``own_velocity_mps``)."""

    def __init__(self, rule: GiveWay) -> None:
        self.rule = rule
        self.prev: dict = {}  # (w, f, k) -> (relative position, own velocity) last step
        self.velocity: dict = {}  # (w, f, k) -> the neighbour's estimated velocity
        self.steps: dict = {}  # (w, f, k) -> steps the course has held
        self.giving: dict = {}  # (w, f, k) -> giving way

    def update(self, m: Measurements) -> np.ndarray:
        g = self.rule
        offsets, own_all = m.agent_offsets_m(), m.own_velocity_mps()
        n_worlds, n_followers, n_agents = m.range_m.shape
        out = np.zeros((n_worlds, n_followers), dtype=bool)
        for key in np.ndindex(n_worlds, n_followers, n_agents - 1):
            w, f, k = key
            heard = bool(m.in_range[w, f, k + 1])
            r = float(m.range_m[w, f, k + 1]) if heard else np.nan
            rel = offsets[w, f, k + 1] if heard else np.full(2, np.nan)
            own = own_all[w, f]
            if key in self.prev:
                sample = (rel - self.prev[key][0]) / g.dt_s + self.prev[key][1]
                v = self.velocity[key]
                self.velocity[key] = np.where(
                    np.isfinite(sample), v + g.weight * (sample - v), 0.0
                )
            else:
                self.velocity[key], self.steps[key], self.giving[key] = np.zeros(2), 0, False
            self.prev[key] = (rel, own)
            v = self.velocity[key] - own
            moving = np.linalg.norm(self.velocity[key]) > g.min_speed_mps
            closing = rel @ v
            t_cpa = -closing / max(v @ v, 1e-9)
            miss = np.linalg.norm(rel + v * t_cpa)
            bearing = m.bearing_rad[w, f, k + 1]
            held = r < g.range_m and moving and closing < 0.0
            course = held and -np.radians(112.5) <= bearing < 0.0 and t_cpa < g.horizon_s
            self.steps[key] = self.steps[key] + 1 if course and miss < g.miss_m else 0
            self.giving[key] = self.steps[key] >= g.confirm_steps or (self.giving[key] and held)
            out[w, f] |= self.giving[key]
        return out


def test_the_vectorised_rule_gives_the_plain_rules_answers():
    """Over a run of 4 worlds x 4 followers under the paper's noise, every answer of every step
    is the plain rule's, and the rule gave way often (a wider range and a shorter confirmation
    than the defaults', for more of its branches)."""
    from formation_control.controllers.stream import StreamController, StreamControllerParams
    from formation_control.formation import FormationSetup
    from sim_world.world import World

    params = WorldParams()
    world = World(params, list(range(4)))
    setup = FormationSetup.of_world(world)
    gains = StreamControllerParams(give_way_range_m=3.0, give_way_confirm_steps=2)
    controller = StreamController(
        params,
        setup.slots_m,
        setup.beam_angles_rad,
        gains=gains,
        formation_slots_m=setup.formation_slots_m,
    )
    controller.reset()
    plain = PlainGiveWay(controller.give_way)
    yielded = 0
    for _ in range(400):
        m = world.measure()
        inputs = controller.act(m)
        np.testing.assert_array_equal(controller.give_way.yielding, plain.update(m))
        yielded += int(controller.give_way.yielding.sum())
        world.step(inputs)
    assert yielded > 100, yielded  # follower-steps given way (181 when written)
