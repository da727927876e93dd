"""The training environment as a PettingZoo ``ParallelEnv``: one world, one agent per follower.

For users who train with other multi-agent libraries. Agents are ``robot_<i>``; each observes
the observation vector of ``avoidance/observation.py`` and acts with [a m/s^2, beta rad/s^2].
At truncation (``episode_steps``) every agent leaves and the final observation is returned, as
the PettingZoo API asks.
"""

from __future__ import annotations

import functools

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from formation_control.training.config import EnvParams
from formation_control.training.env import FormationVecEnv
from sim_world.params import WorldParams


class FormationParallelEnv(ParallelEnv):
    metadata = {"name": "formation_control_v0", "render_modes": []}

    def __init__(self, world: WorldParams | None = None, env: EnvParams | None = None) -> None:
        self.world_params = world or WorldParams()
        self.env_params = env or EnvParams()
        self.possible_agents = [f"robot_{i}" for i in range(self.world_params.n_followers)]
        self.agents: list[str] = []
        self._vec: FormationVecEnv | None = None
        self._limits = np.array(
            [self.world_params.a_max_mps2, self.world_params.beta_max_radps2], dtype=np.float32
        )

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Box:
        from formation_control.avoidance.observation import obs_width
        from formation_control.policy.observer import N_NEIGHBOURS

        return spaces.Box(
            -np.inf, np.inf, (obs_width(N_NEIGHBOURS, self.env_params.base),), np.float32
        )

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Box:
        return spaces.Box(-self._limits, self._limits, dtype=np.float32)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None or self._vec is None:
            env = EnvParams(**{**self.env_params.__dict__, "n_worlds": 1})
            self._vec = FormationVecEnv(self.world_params, env, 0 if seed is None else seed)
        obs = self._vec.reset()[0]  # (F, D)
        self.agents = list(self.possible_agents)
        return {a: obs[i] for i, a in enumerate(self.agents)}, {a: {} for a in self.agents}

    def step(self, actions: dict) -> tuple[dict, dict, dict, dict, dict]:
        act = np.zeros((1, len(self.possible_agents), 2))
        for i, a in enumerate(self.possible_agents):
            act[0, i] = np.clip(actions[a], -self._limits, self._limits)
        obs, reward, terminated, truncated, info = self._vec.step(act)
        obs = info.get("final_obs", obs)[0]
        agents = self.agents
        out = (
            {a: obs[i] for i, a in enumerate(agents)},
            {a: float(reward[0, i]) for i, a in enumerate(agents)},
            {a: bool(terminated[0, i]) for i, a in enumerate(agents)},
            {a: bool(truncated[0, i]) for i, a in enumerate(agents)},
            {
                a: {"tracking_error_m": float(info["tracking_error_m"][0, i])}
                for i, a in enumerate(agents)
            },
        )
        if truncated.any() or terminated.any():
            self.agents = []
        return out
