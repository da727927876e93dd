"""A trained policy as a controller: observer -> actor (ONNX Runtime or torch) -> [a, beta]."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from formation_control.policy.observer import Observer
from sim_world.sensing import Measurements


class Actor(Protocol):
    """``OnnxPolicy`` or ``TorchPolicy``: obs (..., D) -> [a, beta] (..., 2)."""

    def __call__(self, obs: np.ndarray) -> np.ndarray: ...


class PolicyController:
    def __init__(self, observer: Observer, policy: Actor) -> None:
        self.observer, self.policy = observer, policy
        self.cylinders = None  # the last step's (Cylinders, avoid flags (W, F, 2)), for display

    def reset(self) -> None:
        self.observer.reset()

    def act(self, m: Measurements) -> np.ndarray:
        ob = self.observer.observe(m)
        self.cylinders = (ob.cylinders, ob.avoid)
        return self.policy(ob.obs)
