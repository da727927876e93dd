"""The vectorised world: ``W`` independent worlds of ``F`` followers, one navigator each.

One ``World`` serves training, evaluation and the ROS ``sim_world`` node. Step order:
clip inputs -> integrate followers (eq. 5) + process noise -> limits -> navigator ->
contacts -> navigator goals -> obstacle respawn.
"""

from __future__ import annotations

from functools import partial
from typing import Iterable, Sequence

import numpy as np

from sim_world import lidar, scenario
from sim_world.beams import BeamGeometry
from sim_world.bitgen import Streams
from sim_world.contact import obstacle_clearance
from sim_world.dynamics import ALPHA, X, Y
from sim_world.kernels import (
    first_nan,
    follower_step,
    measure_agents,
    navigator_advance,
    resolve_contacts,
    respawn_obstacles,
)
from sim_world.navigator import Navigators
from sim_world.noise import BlockNormal, Zeros
from sim_world.params import WorldParams
from sim_world.rng import world_generators
from sim_world.sensing import Measurements


def block_normal(
    gens: list[dict[str, np.random.Generator]], stream: str, shape: tuple[int, ...], noisy: bool
) -> BlockNormal | Zeros:
    """The per-step draws of ``stream`` in every world, or ``Zeros`` where its noise is off."""
    if noisy:
        return BlockNormal([g[stream] for g in gens], shape)
    return Zeros(len(gens), shape)


def checked_seeds(seeds: object) -> list[int]:
    """``seeds`` as a list of ints, or a one-line ValueError: world seeds are non-negative
    integers (numpy's SeedSequence takes no other)."""
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Iterable):
        raise ValueError(f"seeds must be a sequence of integers, got {seeds!r}")
    seeds = list(seeds)
    if not all(
        isinstance(s, (int, np.integer)) and not isinstance(s, bool) and s >= 0 for s in seeds
    ):
        raise ValueError(f"seeds must be non-negative integers, got {seeds}")
    return [int(s) for s in seeds]


class World:
    """Batched world state; every random draw of world ``w`` comes from ``seeds[w]``."""

    def __init__(self, params: WorldParams, seeds: Sequence[int]) -> None:
        p = self.params = params
        self.seeds = checked_seeds(seeds)
        W = self.n_worlds = len(self.seeds)
        F = self.n_followers = params.n_followers
        self.geom = BeamGeometry.from_params(params)
        self.slots_m = scenario.formation_slots(params)  # (F, 2)
        self._noise_std = params.noise_scale * np.sqrt(params.process_noise_cov)  # (5,)
        gens = [world_generators(s) for s in self.seeds]
        self._scenario = Streams([g["scenario"] for g in gens])  # placements and respawns
        self.navigators = Navigators(p, [g["navigator"] for g in gens])
        # the same generators as the navigators', for their kernel
        self._navigator = Streams(self.navigators.generators)
        self._process = block_normal(gens, "process", (F, 5), np.any(self._noise_std > 0))
        self._lidar = Streams([g["lidar"] for g in gens])
        self._sensing = block_normal(
            gens,
            "sensing",
            (F, 2 * (F + 1) + 1),
            p.range_noise_std_m > 0 or p.bearing_noise_std_rad > 0,
        )
        self.nav_state = self.navigators.state.copy()  # (W, 5) navigator [x, y, v, alpha, omega]
        self.state = np.zeros((W, F, 5))  # (W, F, 5) followers
        self.obs_centre_m = np.zeros((W, p.obstacles_max, 2))  # (W, O, 2)
        self.obs_radius_m = np.zeros((W, p.obstacles_max))  # (W, O), 0 = absent
        self.contact = np.zeros((W, F), dtype=bool)  # (W, F) with an obstacle or another follower
        self.obstacle_contact = np.zeros((W, F), dtype=bool)  # (W, F)
        self.pair_contact = np.zeros((W, F), dtype=bool)  # (W, F)
        self._place(range(W))

    def reset(self) -> None:
        """Start every world afresh from its seed: followers on their slots, at rest.

        Nothing is measured here: every ``measure()`` draws noise, so a run's first
        measurement is the caller's, offline and in the ROS simulator alike.
        """
        self.reset_at(range(self.n_worlds))

    def reset_at(self, worlds: Iterable[int], seeds: Sequence[int] | None = None) -> None:
        """Start ``worlds`` afresh, each from its seed (or from ``seeds``, one per world, which
        become theirs), while the others run on: afterwards world ``w`` draws exactly what a
        new ``World`` of seed ``seeds[w]`` would."""
        if not isinstance(worlds, Iterable):
            raise ValueError(f"worlds must be a sequence of indices, got {worlds!r}")
        given = np.asarray(list(worlds))
        if given.size and given.dtype.kind not in "iu":
            raise ValueError(
                f"worlds must be indices (np.flatnonzero of a mask), got dtype {given.dtype}"
            )
        worlds = [int(w) for w in given]
        bad = [w for w in worlds if not 0 <= w < self.n_worlds]
        if bad:
            raise ValueError(f"no world {bad[0]} to reset: worlds are 0..{self.n_worlds - 1}")
        if len(set(worlds)) != len(worlds):
            raise ValueError(f"a world is named twice in {worlds}")
        if seeds is not None:
            seeds = checked_seeds(seeds)
            if len(seeds) != len(worlds):
                raise ValueError(f"{len(worlds)} worlds to reset but {len(seeds)} seeds")
            for w, s in zip(worlds, seeds):
                self.seeds[w] = int(s)
        gens = [world_generators(self.seeds[w]) for w in worlds]
        for w, g in zip(worlds, gens):
            self._scenario.reseed(w, g["scenario"])
            self._process.reseed(w, g["process"])
            self._lidar.reseed(w, g["lidar"])
            self._sensing.reseed(w, g["sensing"])
            self._navigator.reseed(w, g["navigator"])
        self.navigators.reset_at(worlds, [g["navigator"] for g in gens])
        self._place(worlds)

    def _place(self, worlds: Iterable[int]) -> None:
        """Followers of ``worlds`` on their slots at rest, facing the navigator's heading, and
        the episode's obstacles, from the scenario streams."""
        p = self.params
        for w in worlds:
            self.nav_state[w] = self.navigators.state[w]
            self.state[w] = 0.0
            self.state[w, :, :2] = self.slots_m
            self.state[w, :, ALPHA] = self.nav_state[w, ALPHA]
            self.obs_centre_m[w], self.obs_radius_m[w] = scenario.sample_obstacles(
                p,
                self._scenario.generators[w],
                self.nav_state[w, :2],
                self.slots_m + self.nav_state[w, :2],
            )
            self.contact[w] = self.obstacle_contact[w] = self.pair_contact[w] = False

    def step(self, accel: np.ndarray, nav_state: np.ndarray | None = None) -> np.ndarray:
        """Advance one dt with follower inputs ``accel`` (W, F, 2) = [a, beta]; returns contacts
        (W, F).

        ``nav_state`` (W, 5), if given, is the navigator's next state from elsewhere (the ROS
        navigator node); otherwise the batched ``Navigators`` advance it.
        """
        p = self.params
        accel = np.asarray(accel, dtype=np.float64)
        if accel.shape != (self.n_worlds, self.n_followers, 2):
            raise ValueError(
                f"accel must be (W, F, 2) = ({self.n_worlds}, {self.n_followers}, 2) [a, beta], "
                f"got {accel.shape}"
            )
        w, f = first_nan(accel)  # +-inf is a saturated command, clipped to the limits below
        if w >= 0:
            raise ValueError(f"accel is NaN (first at world {w}, follower {f}): nothing stepped")
        self.state = follower_step(
            self.state,
            accel,
            self._noise_std,
            self._process.draw(),
            p.dt_s,
            p.a_max_mps2,
            p.beta_max_radps2,
            p.v_max_mps,
            p.omega_max_radps,
        )
        if nav_state is None:
            nav_state = self.navigators_next()
        elif np.shape(nav_state) != (self.n_worlds, 5):
            raise ValueError(
                f"nav_state must be (W, 5) = ({self.n_worlds}, 5) [x, y, v, alpha, omega], "
                f"got {np.shape(nav_state)}"
            )
        self.nav_state = np.array(nav_state, dtype=np.float64)
        self.obstacle_contact, self.pair_contact = resolve_contacts(
            self.state, self.obs_centre_m, self.obs_radius_m, p.body_radius_m
        )
        self.contact = self.obstacle_contact | self.pair_contact
        respawn_obstacles(
            p,
            self._scenario.bits,
            self.obs_centre_m,
            self.obs_radius_m,
            self.nav_state,
            self.state[..., :2],
        )
        return self.contact

    def navigators_next(self) -> np.ndarray:
        """Advance the batched navigators one dt and return their new state (W, 5), what
        ``step`` does without a ``nav_state``: for a caller that scripts some worlds'
        navigators and lets the others drive on (``step(accel, nav_state=...)``)."""
        return self.navigators.step(partial(navigator_advance, bitgens=self._navigator.bits))

    @property
    def goal_m(self) -> np.ndarray:
        """Current navigator goal of every world: (W, 2)."""
        return self.navigators.goal_m.copy()

    def tracking_error(self) -> np.ndarray:
        """True e_i = p_i - p_0 - eta_i (eq. 6): (W, F, 2)."""
        return self.state[..., [X, Y]] - self.nav_state[:, None, [X, Y]] - self.slots_m[None]

    def clearance_m(self) -> np.ndarray:
        """Distance from every footprint to the nearest obstacle surface (W, F), +inf without
        obstacles."""
        return obstacle_clearance(
            self.state[..., :2], self.obs_centre_m, self.obs_radius_m, self.params.body_radius_m
        )

    def scan(self) -> np.ndarray:
        """Noisy lidar of every follower: (W, F, B), +inf = no return."""
        return lidar.scan(
            self.state[..., :2],
            self.state[..., ALPHA],
            self.obs_centre_m,
            self.obs_radius_m,
            self.params.body_radius_m,
            self.geom,
            self.params.lidar_noise_std_m,
            self._lidar.bits,
        )

    def measure(self) -> Measurements:
        """Everything the followers sense at the current step."""
        p = self.params
        agents = measure_agents(
            self.nav_state[:, :2],
            self.state[..., :2],
            self.state[..., ALPHA],
            p.connection_zone_m,
            p.range_noise_std_m,
            p.bearing_noise_std_rad,
            self._sensing.draw(),
        )
        return Measurements(
            scan_m=self.scan(),
            speed_mps=self.state[..., 2].copy(),
            heading_rad=self.state[..., ALPHA].copy(),
            yaw_rate_radps=self.state[..., 4].copy(),
            **agents,
        )
