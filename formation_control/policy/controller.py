"""A trained policy as a controller: observer -> ONNX actor -> inputs [a, beta]."""

from __future__ import annotations

import numpy as np

from formation_control.policy.observer import Observer
from formation_control.policy.onnx_policy import OnnxPolicy
from sim_world.sensing import Measurements


class PolicyController:
    def __init__(self, observer: Observer, policy: OnnxPolicy) -> None:
        self.observer, self.policy = observer, policy
        self.cylinders = None  # the last step's (Cylinders, avoid flags (W, F, 2)), for display

    def reset(self) -> None:
        self.observer.reset()

    def act(self, m: Measurements) -> np.ndarray:
        ob = self.observer.observe(m)
        self.cylinders = (ob.cylinders, ob.avoid)
        return self.policy(ob.obs)
