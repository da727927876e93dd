"""Parked scenes in training (``EnvParams.park_fraction``): issue 12's ``parked-on-slot``
encounter on random layouts.

In a parked world the navigator drives straight along its start heading at its cruise speed,
stops once a chosen follower's slot lies inside an obstacle added for the scene, waits there,
then drives on; the world's noise and respawns stay as they are, and so do its obstacles,
but where the world already holds its maximum the disc takes the last one's place. Why: the random
navigator never stops, so a policy trained on it never meets a slot that stays inside an
obstacle for seconds, the one canonical encounter most learned policies failed (docs/TRAINING.md,
sessions 20-21). numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_world.contact import obstacle_clearance
from sim_world.dynamics import ALPHA, OMEGA, V, X, Y
from sim_world.world import World

AHEAD_M = (2.0, 4.0)  # the slot's travel before the stop, uniform [m]
PAUSE_STEPS = (50, 150)  # the wait, uniform (5-15 s at dt 0.1 s), cut by the episode's end
CENTRE_OFFSET = 0.5  # the disc's centre lies within this x its radius of the stopped slot
START_CLEARANCE_M = 0.3  # no follower starts closer than this to the added disc's surface


@dataclass(frozen=True)
class ParkedScenes:
    """The parked worlds of one episode: their scripted navigators, as of the reset."""

    parked: np.ndarray  # (W,) bool
    start_m: np.ndarray  # (W, 2) navigator position at the reset
    heading_rad: np.ndarray  # (W,) its (fixed) heading
    speed_mps: float  # cruise speed
    dt_s: float
    stop_step: np.ndarray  # (W,) steps driven before the stop
    resume_step: np.ndarray  # (W,) step at which it drives on

    def navigator(self, nav_next: np.ndarray, step: int) -> np.ndarray:
        """Every world's navigator after ``step`` steps (W, 5): the parked worlds' scripted,
        the others' as given in ``nav_next`` (World.navigators_next())."""
        nav = np.array(nav_next, dtype=np.float64)
        p = self.parked
        driven = np.minimum(step, self.stop_step[p]) + np.maximum(step - self.resume_step[p], 0)
        at_rest = (self.stop_step[p] <= step) & (step < self.resume_step[p])
        along = self.speed_mps * self.dt_s * driven  # (P,) m
        heading = self.heading_rad[p]
        nav[p, X] = self.start_m[p, 0] + along * np.cos(heading)
        nav[p, Y] = self.start_m[p, 1] + along * np.sin(heading)
        nav[p, V] = np.where(at_rest, 0.0, self.speed_mps)
        nav[p, ALPHA] = heading
        nav[p, OMEGA] = 0.0
        return nav


def draw_parked(
    world: World, fraction: float, episode_steps: int, rng: np.random.Generator
) -> ParkedScenes:
    """Choose the episode's parked worlds (each with probability ``fraction``) of a freshly
    reset ``world`` and add each one's disc, in place; a world whose disc would lie within
    START_CLEARANCE_M of a follower's start is left unparked. Every draw is made for every
    world, so which worlds park does not change what the others draw."""
    p = world.params
    W, F = world.n_worlds, world.n_followers
    chosen = rng.random(W) < fraction
    follower = rng.integers(0, F, W)
    ahead_m = rng.uniform(*AHEAD_M, W)
    pause = rng.integers(PAUSE_STEPS[0], PAUSE_STEPS[1] + 1, W)
    radius_m = rng.uniform(p.obstacle_radius_min_m, p.obstacle_radius_max_m, W)
    offset_r = CENTRE_OFFSET * radius_m * np.sqrt(rng.random(W))
    offset_phi = 2 * np.pi * rng.random(W)
    speed = p.nav_v_max_mps
    stop_step = np.ceil(ahead_m / (speed * p.dt_s)).astype(int) if speed > 0 else np.zeros(W, int)
    start_m = world.nav_state[:, [X, Y]].copy()
    heading = world.nav_state[:, ALPHA].copy()
    direction = np.stack([np.cos(heading), np.sin(heading)], axis=-1)  # (W, 2)
    stopped_nav = start_m + speed * p.dt_s * stop_step[:, None] * direction
    centre = (
        stopped_nav
        + world.slots_m[follower]
        + offset_r[:, None] * np.stack([np.cos(offset_phi), np.sin(offset_phi)], axis=-1)
    )  # (W, 2)
    gap = obstacle_clearance(
        world.state[..., :2], centre[:, None, :], radius_m[:, None], p.body_radius_m
    )  # (W, F) m, each footprint to the added disc's surface
    parked = chosen & (speed > 0) & (gap.min(axis=1) >= START_CLEARANCE_M)
    for w in np.flatnonzero(parked):
        free = np.flatnonzero(world.obs_radius_m[w] == 0.0)
        k = free[0] if free.size else world.obs_radius_m.shape[1] - 1
        world.obs_centre_m[w, k], world.obs_radius_m[w, k] = centre[w], radius_m[w]
    return ParkedScenes(
        parked=parked,
        start_m=start_m,
        heading_rad=heading,
        speed_mps=speed,
        dt_s=p.dt_s,
        stop_step=stop_step,
        resume_step=np.minimum(stop_step + pause, episode_steps),
    )
