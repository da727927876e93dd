"""Canonical encounters: small scripted, noiseless scenes, one follower (two for the crossing),
that every avoiding method should pass with clearance to spare and then be back on its slot.

The navigator drives along +x at a scripted speed (it is virtual; its path is the scene's);
the follower's slot is 2.1 m ahead of it, so the follower drives straight along y = 0 into
the scene. A scene passes when the closest approach (footprint to obstacle surface, or
footprint to footprint) is at least ``MIN_CLEARANCE_M`` and the mean tracking error over the
last ``SETTLE_STEPS`` is under ``SLOT_TOLERANCE_M``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from formation_control.formation import FormationSetup
from sim_world.dynamics import ALPHA, V, X, Y
from sim_world.params import WorldParams
from sim_world.world import World

MIN_CLEARANCE_M = 0.1
SLOT_TOLERANCE_M = 0.3
SETTLE_STEPS = 50
NAV_SPEED_MPS = 0.3


@dataclass(frozen=True)
class Scene:
    name: str
    # ((x, y, radius) m, ...) in the world frame; the follower starts at (2.1, 0)
    discs: tuple = ()
    steps: int = 600
    nav_stop_s: tuple = ()  # (from, to) s: the navigator waits in between
    crossing: tuple = ()  # a second follower: (x, y, heading rad, speed m/s), driven straight
    notes: str = field(default="", compare=False)


SCENES = (
    Scene("head-on", ((5.1, 0.0, 0.3),), notes="a 0.3 m disc on the path, 3 m ahead"),
    Scene("off-path", ((5.1, 0.2, 0.3),), notes="the same disc 0.2 m to the left of the path"),
    Scene("small", ((5.1, 0.0, 0.15),), notes="a 0.15 m disc on the path"),
    Scene(
        "gap",
        ((5.6, 0.8, 0.3), (5.6, -0.8, 0.3)),
        notes="two 0.3 m discs, a 1 m gap centred on the path",
    ),
    Scene(
        "parked-on-slot",
        ((5.1, 0.0, 0.3),),
        steps=800,
        nav_stop_s=(10.0, 30.0),
        notes="the navigator waits 20 s with the follower's slot inside a 0.3 m disc, "
        "then drives on",
    ),
    Scene(
        "crossing",
        crossing=(5.1, -3.3, np.pi / 2, 0.3),
        notes="another follower crosses the path from the right at 0.3 m/s, just behind "
        "(tracking alone hits it)",
    ),
)


def scene_world(base: WorldParams, scene: Scene) -> World:
    """A noiseless world laid out as the scene: navigator at the origin heading +x, follower(s)
    at rest."""
    n = 2 if scene.crossing else 1
    params = replace(
        base,
        n_followers=n,
        slot_angles_deg=(0.0, 180.0)[:n],
        noise_scale=0.0,
        lidar_noise_std_m=0.0,
        obstacles_min=0,
        obstacles_max=max(len(scene.discs), 1),
        area_half_width_m=1000.0,
    )
    world = World(params, [0])
    world.nav_state[:] = 0.0
    world.state[0, :, :2] = world.slots_m
    world.state[0, :, 2:] = 0.0
    world.obs_centre_m[:] = 0.0
    world.obs_radius_m[:] = 0.0
    for k, (x, y, r) in enumerate(scene.discs):
        world.obs_centre_m[0, k], world.obs_radius_m[0, k] = (x, y), r
    if scene.crossing:
        x, y, heading, speed = scene.crossing
        world.state[0, 1, [X, Y, ALPHA, V]] = x, y, heading, speed
    return world


def navigator_speed(scene: Scene, t_s: float) -> float:
    if scene.nav_stop_s and scene.nav_stop_s[0] <= t_s < scene.nav_stop_s[1]:
        return 0.0
    return NAV_SPEED_MPS


def run_scene(base: WorldParams, scene: Scene, make_controller: Callable) -> dict:
    """Run one scene; returns {clearance_min_m, final_error_m, passed}."""
    world = scene_world(base, scene)
    controller = make_controller(FormationSetup.of_world(world))
    controller.reset()
    dt, body = world.params.dt_s, world.params.body_radius_m
    nav = world.nav_state.copy()  # (1, 5)
    closest, errors = np.inf, []
    m = world.measure()
    for k in range(scene.steps):
        u = controller.act(m)
        if scene.crossing:
            u[0, 1] = 0.0  # the crossing follower keeps its speed and heading
        v = navigator_speed(scene, k * dt)
        nav[0, X] += v * dt
        nav[0, V] = v
        world.step(u, nav_state=nav)
        if scene.crossing:
            world.state[0, 1, V] = scene.crossing[3]
        gaps = [world.clearance_m()[0, 0]]
        if scene.crossing:
            gaps.append(np.hypot(*(world.state[0, 0, :2] - world.state[0, 1, :2])) - 2 * body)
        closest = min(closest, *gaps)
        errors.append(float(np.hypot(*world.tracking_error()[0, 0])))
        m = world.measure()
    final = float(np.mean(errors[-SETTLE_STEPS:]))
    return {
        "clearance_min_m": round(float(closest), 4) + 0.0,
        "final_error_m": round(final, 4),
        "passed": bool(closest >= MIN_CLEARANCE_M and final <= SLOT_TOLERANCE_M),
    }


def run_encounters(
    base: WorldParams,
    methods: list[str],
    factory: Callable[[str, WorldParams], Callable],
    scenes: tuple[Scene, ...] = SCENES,
) -> dict:
    """{scene: {method: result}}; ``factory(method, params)`` -> the method's controller
    factory."""
    out: dict = {}
    for scene in scenes:
        params = scene_world(base, scene).params
        out[scene.name] = {m: run_scene(base, scene, factory(m, params)) for m in methods}
    return out
