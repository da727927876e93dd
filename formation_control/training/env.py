"""The vectorised training environment: W worlds x F followers, one shared-policy agent per
follower.

numpy only (no torch, no ROS). Actions are the paper's inputs [a m/s^2, beta rad/s^2] per
follower; each follower's reward is -(tracking cost eq. 7 + the chosen avoidance cost +
``contact_cost`` while in contact + ``clearance_cost`` near obstacles), all at the state the
action led to, times ``reward_scale`` (a positive scale leaves the optimal policy unchanged and
keeps the critic's targets near 1).
With ``randomise``, each episode draws its noise profile and obstacle density
(``formation_control/profiles.py``) from the episode's own seed: the policy meets every world
of the robustness protocol in training, on other seeds. With ``park_fraction``, some worlds of
an episode are parked scenes (``training/parked.py``).

Episodes: every world is truncated after ``episode_steps`` (the paper's 250) and all worlds
restart together. The task has no terminal state (a collision does not end an episode, as
in the evaluation), so ``terminated`` is always False and the learner bootstraps through
truncation from ``info["final_obs"]``, as Stable-Baselines3 does with timeouts. Episode j
of a run with seed s uses world seeds 10^6 (s + 1) + j W + w: never the evaluation's 0..99.
A validation env (``validation=True``) replays the same worlds ``VALIDATION_SEED0 + w`` in every
episode, from the slots (no start jitter), so that successive validations compare.
"""

from __future__ import annotations

import numpy as np

from formation_control.avoidance.costs import (
    apf_cost,
    exponential_cost,
    stream_cost,
    tracking_cost,
)
from formation_control.avoidance.observation import (
    E_OBS_MAX_M,
    clip_norm,
    obs_width,
    to_robot_frame,
)
from formation_control.formation import FormationSetup
from formation_control.policy.observer import N_NEIGHBOURS, Observation, Observer
from formation_control.profiles import DENSITIES, NOISE_PROFILES, with_profile
from formation_control.training.config import EnvParams
from formation_control.training.parked import ParkedScenes, draw_parked
from sim_world.dynamics import ALPHA
from sim_world.params import WorldParams
from sim_world.world import World

VALIDATION_SEED0 = 900_000
PRIVILEGED_WIDTH = 6  # FormationVecEnv.privileged()


def train_world_seeds(seed: int, episode: int, n_worlds: int) -> list[int]:
    base = 10**6 * (seed + 1) + episode * n_worlds
    return list(range(base, base + n_worlds))


def avoidance_cost(
    env: EnvParams, world: WorldParams, ob: Observation, scan_m: np.ndarray, observer: Observer
) -> np.ndarray:
    """The chosen avoidance cost per follower (W, F)."""
    av = observer.avoidance_params
    if env.cost == "stream":
        return stream_cost(ob.avoid, ob.c, ob.c_desired, ob.cylinders, av.d_risk_m, av.min_ray_m)
    if env.cost == "apf-risk":
        return apf_cost(scan_m, world.d_risk_m, env.apf_gain, av.min_ray_m)
    if env.cost == "apf-stop":
        return apf_cost(scan_m, world.d_stop_m, env.apf_gain, av.min_ray_m)
    return exponential_cost(scan_m, world.lidar_range_max_m, env.exp_gain, env.exp_scale_m)


def clearance_cost(clearance_m: np.ndarray, env: EnvParams) -> np.ndarray:
    """``clearance_cost`` (1 - d / margin)^2 per follower (W, F) closer than the margin to an
    obstacle surface (d <= 0, in contact, costs the most): unlike the contact cost, it grows
    smoothly as a follower closes in, so the critic can learn it before contacts happen."""
    closeness = np.clip(1.0 - clearance_m / env.clearance_margin_m, 0.0, 1.0)
    return env.clearance_cost * closeness**2


class FormationVecEnv:
    """reset() -> obs (W, F, D); step(action (W, F, 2)) -> obs, reward, terminated, truncated,
    info. With ``privileged``, info["privileged"] holds ``privileged()`` of the state the action
    led to (at a truncation, of the final state, as info["final_obs"])."""

    def __init__(
        self,
        world: WorldParams,
        env: EnvParams,
        seed: int,
        validation: bool = False,
        privileged: bool = False,
    ) -> None:
        self.world_params, self.env, self.seed, self.validation = world, env, seed, validation
        self.with_privileged = privileged  # step's info["privileged"], for an asymmetric critic
        self.n_worlds, self.n_followers = env.n_worlds, world.n_followers
        self.obs_width = obs_width(N_NEIGHBOURS, env.base)
        self.episode = -1
        self._jitter_rng = np.random.default_rng([seed, 7])
        self._jitter_before = self._jitter_rng.bit_generator.state  # at the last reset
        self.profile = ("", "")  # the episode's (noise, density), when randomised
        self.world: World | None = None
        self._worlds: dict[WorldParams, World] = {}  # one per profile, reset in place
        self.observer: Observer | None = None
        self.parked: ParkedScenes | None = None  # the episode's parked worlds, if any

    def reset_state(self) -> dict:
        """What replays the last reset exactly (``replay_reset``): the episode before it and
        the start-jitter stream as it was then. Everything else a reset draws is a function
        of the seed and the episode."""
        return {"episode": self.episode - 1, "jitter": self._jitter_before}

    def replay_reset(self, state: dict) -> np.ndarray:
        """The reset ``state`` describes, again: the same worlds and observation."""
        self.episode = state["episode"]
        self._jitter_rng.bit_generator.state = state["jitter"]
        return self.reset()

    def reset(self) -> np.ndarray:
        self._jitter_before = self._jitter_rng.bit_generator.state
        self.episode += 1
        seeds = (
            range(VALIDATION_SEED0, VALIDATION_SEED0 + self.n_worlds)
            if self.validation
            else train_world_seeds(self.seed, self.episode, self.n_worlds)
        )
        params = self.world_params
        if self.env.randomise and not self.validation:
            profile_rng = np.random.default_rng([self.seed, 8, self.episode])
            weights = np.asarray(self.env.noise_weights) / np.sum(self.env.noise_weights)
            self.profile = (
                str(profile_rng.choice(list(NOISE_PROFILES), p=weights)),
                str(profile_rng.choice(list(DENSITIES))),
            )
            params = with_profile(params, *self.profile)
        w = self._worlds.get(params)
        if w is None:
            w = self._worlds[params] = World(params, seeds)
        else:
            w.reset_at(range(self.n_worlds), seeds)
        self.world = w
        if not self.validation:
            shape = (self.n_worlds, self.n_followers)
            r = self.env.start_jitter_m * np.sqrt(self._jitter_rng.random(shape))
            phi = 2 * np.pi * self._jitter_rng.random(shape)
            w.state[..., 0] += r * np.cos(phi)
            w.state[..., 1] += r * np.sin(phi)
            w.state[..., ALPHA] += np.deg2rad(
                self.env.start_heading_jitter_deg
            ) * self._jitter_rng.uniform(-1, 1, shape)
        self.parked = None
        if self.env.park_fraction > 0.0 and not self.validation:
            park_rng = np.random.default_rng([self.seed, 9, self.episode])
            self.parked = draw_parked(w, self.env.park_fraction, self.env.episode_steps, park_rng)
        if self.observer is None:
            self.observer = Observer(
                self.world_params, FormationSetup.of_world(w), base=self.env.base
            )
        self.observer.reset()
        self.steps = 0
        return self.observer.observe(w.measure()).obs

    def privileged(self) -> np.ndarray:
        """What the simulator knows of each follower and the follower does not, for an
        asymmetric critic (W, F, PRIVILEGED_WIDTH) float32, each entry about [0, 1]: the
        world's process-noise scale, lidar sigma / 0.2 m, obstacle count / 10, true clearance
        (at most 2 m) / 2 m, and the true tracking error e in the follower's frame / E_OBS_MAX_M
        (|e| clipped there, as the observation clips its own e). The value of a state depends on
        the world's noise, which no single observation shows: without these the critic has to
        average over worlds it cannot tell apart."""
        w, p = self.world, self.world.params
        e = to_robot_frame(clip_norm(w.tracking_error(), E_OBS_MAX_M), w.state[..., ALPHA])
        shape = (self.n_worlds, self.n_followers)
        n_obstacles = (w.obs_radius_m > 0.0).sum(axis=1)[:, None]  # (W, 1)
        return np.stack(
            [
                np.full(shape, p.noise_scale),
                np.full(shape, p.lidar_noise_std_m / 0.2),
                np.broadcast_to(n_obstacles / 10.0, shape),
                np.minimum(w.clearance_m(), 2.0) / 2.0,
                e[..., 0] / E_OBS_MAX_M,
                e[..., 1] / E_OBS_MAX_M,
            ],
            axis=-1,
        ).astype(np.float32)

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        w = self.world
        if self.parked is not None and self.parked.parked.any():
            contact = w.step(action, self.parked.navigator(w.navigators_next(), self.steps + 1))
        else:
            contact = w.step(action)
        m = w.measure()
        ob = self.observer.observe(m)
        e_true = w.tracking_error()  # (W, F, 2) the evaluation's e, from the simulator
        q = self.env.tracking_weight
        cost = (
            tracking_cost(e_true, (q, q))
            + avoidance_cost(self.env, self.world_params, ob, m.scan_m, self.observer)
            + self.env.contact_cost * contact
        )
        if self.env.clearance_cost > 0.0:
            cost = cost + clearance_cost(w.clearance_m(), self.env)
        reward = -self.env.reward_scale * cost
        self.steps += 1
        shape = (self.n_worlds, self.n_followers)
        terminated = np.zeros(shape, dtype=bool)
        truncated = np.full(shape, self.steps >= self.env.episode_steps)
        info = {"tracking_error_m": np.linalg.norm(e_true, axis=-1), "contact": contact}
        obs = ob.obs
        if self.with_privileged:  # of the state the action led to, before any reset
            info["privileged"] = self.privileged()
        if truncated.any():
            info["final_obs"] = obs
            obs = self.reset()
        return obs, reward, terminated, truncated, info
