"""The vectorised world: ``W`` independent worlds of ``F`` followers, one navigator each.

One ``World`` serves training, evaluation and the ROS ``sim_world`` node. Step order:
clip inputs -> integrate followers (eq. 5) + process noise -> limits -> navigator ->
contacts -> navigator goals -> obstacle respawn.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from sim_world import lidar, scenario
from sim_world.beams import BeamGeometry
from sim_world.contact import obstacle_clearance, resolve_contacts
from sim_world.dynamics import ALPHA, X, Y, apply_limits, clip_inputs, process_noise, unicycle_step
from sim_world.navigator import NavigatorPlan
from sim_world.params import WorldParams
from sim_world.rng import BlockNormal, NormalPool, world_generators
from sim_world.sensing import Measurements, measure_agents


class World:
    """Batched world state; every random draw of world ``w`` comes from ``seeds[w]``."""

    def __init__(self, params: WorldParams, seeds: Sequence[int]) -> None:
        self.params = params
        self.seeds = [int(s) for s in seeds]
        self.n_worlds = len(self.seeds)
        self.n_followers = params.n_followers
        self.geom = BeamGeometry.from_params(params)
        self.slots_m = scenario.formation_slots(params)  # (F, 2)
        self._noise_std = params.noise_scale * np.sqrt(params.process_noise_cov)  # (5,)
        self.reset()

    def reset(self) -> None:
        """Start every world afresh from its seed: followers on their slots, at rest.

        Nothing is measured here: every ``measure()`` draws noise, so a run's first
        measurement is the caller's, offline and in the ROS simulator alike.
        """
        p, W, F = self.params, self.n_worlds, self.n_followers
        gens = [world_generators(s) for s in self.seeds]
        self._scenario_rng = [g["scenario"] for g in gens]
        self._navigators = [NavigatorPlan(p, g["navigator"]) for g in gens]
        self._process = BlockNormal([g["process"] for g in gens], (F, 5))
        self._lidar = NormalPool([g["lidar"] for g in gens])
        self._sensing = BlockNormal([g["sensing"] for g in gens], (F, 2 * (F + 1) + 1))
        self.step_count = 0
        self.nav_state = np.stack(
            [nav.state for nav in self._navigators]
        )  # (W, 5) navigator [x, y, v, alpha, omega]
        self.state = np.zeros((W, F, 5))  # (W, F, 5) followers
        self.state[..., :2] = self.slots_m[None]
        self.state[..., ALPHA] = self.nav_state[:, None, ALPHA]
        self.obs_centre_m = np.zeros((W, p.obstacles_max, 2))  # (W, O, 2)
        self.obs_radius_m = np.zeros((W, p.obstacles_max))  # (W, O), 0 = absent
        for w, rng in enumerate(self._scenario_rng):
            self.obs_centre_m[w], self.obs_radius_m[w] = scenario.sample_obstacles(
                p, rng, self.nav_state[w, :2], self.slots_m + self.nav_state[w, :2]
            )
        self.contact = np.zeros((W, F), dtype=bool)  # (W, F) with an obstacle or another follower
        self.obstacle_contact = np.zeros((W, F), dtype=bool)  # (W, F)
        self.pair_contact = np.zeros((W, F), dtype=bool)  # (W, F)

    def step(self, accel: np.ndarray, nav_state: np.ndarray | None = None) -> np.ndarray:
        """Advance one dt with follower inputs ``accel`` (W, F, 2) = [a, beta]; returns contacts
        (W, F).

        ``nav_state`` (W, 5), if given, is the navigator's next state from elsewhere (the ROS
        navigator node); otherwise each world's own ``NavigatorPlan`` advances it.
        """
        p = self.params
        u = clip_inputs(np.asarray(accel, dtype=np.float64), p.a_max_mps2, p.beta_max_radps2)
        nxt = unicycle_step(self.state, u, p.dt_s)
        nxt += process_noise(self.state, self._noise_std, self._process.draw())
        apply_limits(nxt, p.v_max_mps, p.omega_max_radps)
        self.state = nxt
        if nav_state is None:
            nav_state = np.stack([nav.step() for nav in self._navigators])
        self.nav_state = np.asarray(nav_state, dtype=np.float64).copy()
        self.obstacle_contact, self.pair_contact = resolve_contacts(
            self.state, self.obs_centre_m, self.obs_radius_m, p.body_radius_m
        )
        self.contact = self.obstacle_contact | self.pair_contact
        out = scenario.outside_square(
            self.obs_centre_m, self.obs_radius_m, self.nav_state[:, :2], p.area_half_width_m
        )
        for w, o in zip(*np.nonzero(out)):
            self.obs_centre_m[w, o], self.obs_radius_m[w, o] = scenario.respawn_obstacle(
                p,
                self._scenario_rng[w],
                self.nav_state[w, :2],
                self.nav_state[w, ALPHA],
                self.state[w, :, :2],
            )
        self.step_count += 1
        return self.contact

    @property
    def goal_m(self) -> np.ndarray:
        """Current navigator goal of every world: (W, 2)."""
        return np.stack([nav.goal_m for nav in self._navigators])

    def tracking_error(self) -> np.ndarray:
        """True e_i = p_i - p_0 - eta_i (eq. 6): (W, F, 2)."""
        return self.state[..., [X, Y]] - self.nav_state[:, None, [X, Y]] - self.slots_m[None]

    def clearance_m(self) -> np.ndarray:
        """Distance from every footprint to the nearest obstacle surface (W, F), +inf without
        obstacles."""
        return obstacle_clearance(
            self.state[..., :2], self.obs_centre_m, self.obs_radius_m, self.params.body_radius_m
        )

    def agent_positions(self) -> np.ndarray:
        """(W, F + 1, 2), navigator first."""
        return np.concatenate([self.nav_state[:, None, :2], self.state[..., :2]], axis=1)

    def scan(self) -> np.ndarray:
        """Noisy lidar of every follower: (W, F, B), +inf = no return."""
        ranges = lidar.cast(
            self.state[..., :2],
            self.state[..., ALPHA],
            self.obs_centre_m,
            self.obs_radius_m,
            self.params.body_radius_m,
            self.geom,
        )
        lidar.add_noise_inplace(ranges, self.params.lidar_noise_std_m, self.geom, self._lidar)
        # a LaserScan carries float32 ranges: round here so offline and ROS runs read the same
        # numbers
        return ranges.astype(np.float32).astype(np.float64)

    def measure(self) -> Measurements:
        """Everything the followers sense at the current step."""
        p, F = self.params, self.n_followers
        n = self._sensing.draw()  # (W, F, 2N + 1)
        agents = measure_agents(
            self.agent_positions(),
            self.state[..., ALPHA],
            p.connection_zone_m,
            p.range_noise_std_m * n[..., : F + 1],
            p.bearing_noise_std_rad * n[..., F + 1 : 2 * F + 2],
            p.bearing_noise_std_rad * n[..., -1],
        )
        return Measurements(
            scan_m=self.scan(),
            speed_mps=self.state[..., 2].copy(),
            heading_rad=self.state[..., ALPHA].copy(),
            yaw_rate_radps=self.state[..., 4].copy(),
            **agents,
        )
