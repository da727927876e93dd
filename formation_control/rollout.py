"""Offline rollouts: a controller in the batched world, metrics and an optional recording."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import numpy as np

from formation_control.formation import FormationSetup
from sim_world.metrics import MetricsAccumulator
from sim_world.params import WorldParams
from sim_world.sensing import Measurements
from sim_world.world import World


class Controller(Protocol):
    def reset(self) -> None: ...
    def act(self, m: Measurements) -> np.ndarray: ...


@dataclass
class Recording:
    """One world's episode, for plots: T steps, F followers, O obstacle slots."""

    slots_m: np.ndarray  # (F, 2)
    followers_m: list = field(default_factory=list)  # T+1 x (F, 2)
    navigator_m: list = field(default_factory=list)  # T+1 x (2,)
    obstacles: list = field(default_factory=list)  # T+1 x (O, 3): x, y, radius
    contact: list = field(default_factory=list)  # T x (F,)
    error_m: list = field(default_factory=list)  # T x (F,)

    def capture(self, world: World, w: int) -> None:
        self.followers_m.append(world.state[w, :, :2].copy())
        self.navigator_m.append(world.nav_state[w, :2].copy())
        self.obstacles.append(np.column_stack([world.obs_centre_m[w], world.obs_radius_m[w]]))

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            k: np.asarray(getattr(self, k))
            for k in ("followers_m", "navigator_m", "obstacles", "contact", "error_m")
        }


def run_episodes(
    params: WorldParams,
    make_controller: Callable[[FormationSetup], Controller],
    seeds: Sequence[int],
    steps: int,
    record_world: int | None = None,
    on_step: Callable[[], None] | None = None,
) -> tuple[MetricsAccumulator, Recording | None]:
    """Run one episode per seed, all in one batch. Returns the metrics and, if asked, a
    recording."""
    world = World(params, seeds)
    controller = make_controller(FormationSetup.of_world(world))
    controller.reset()
    metrics = MetricsAccumulator(world.n_worlds, world.n_followers)
    rec = Recording(world.slots_m) if record_world is not None else None
    m = world.measure()
    if rec is not None:
        rec.capture(world, record_world)
    for _ in range(steps):
        contact = world.step(controller.act(m))
        err = np.linalg.norm(world.tracking_error(), axis=-1)  # (W, F)
        metrics.add(err, world.obstacle_contact, world.pair_contact, world.clearance_m())
        if rec is not None:
            rec.capture(world, record_world)
            rec.contact.append(contact[record_world].copy())
            rec.error_m.append(err[record_world])
        m = world.measure()
        if on_step is not None:
            on_step()
    return metrics, rec
