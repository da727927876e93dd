"""A trained policy as a controller: observer -> actor (ONNX Runtime or torch) -> [a, beta]."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from formation_control.policy.gain import GainMapping
from formation_control.policy.observer import Observer
from sim_world.sensing import Measurements


class Actor(Protocol):
    """``OnnxPolicy`` or ``TorchPolicy``: obs (..., D) -> [a, beta] (..., 2), or a gain
    policy's u (..., n), which ``gain`` maps to [a, beta]."""

    gain: GainMapping

    def __call__(self, obs: np.ndarray) -> np.ndarray: ...


class PolicyController:
    def __init__(self, observer: Observer, policy: Actor) -> None:
        self.observer, self.policy = observer, policy
        w = observer.world
        self.limits = np.array([w.a_max_mps2, w.beta_max_radps2])
        self.cylinders = None  # the last step's (Cylinders, avoid flags (W, F, 2)), for display

    def reset(self) -> None:
        self.observer.reset()

    def act(self, m: Measurements) -> np.ndarray:
        ob = self.observer.observe(m)
        self.cylinders = (ob.cylinders, ob.avoid)
        out = self.policy(ob.obs)
        if self.policy.gain.channel == "none":
            return out
        return self.policy.gain.inputs(out, self.observer.base, self.limits)
