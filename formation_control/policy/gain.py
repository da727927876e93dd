"""A gain policy's output -> [a, beta]: the actor chooses ``stream-controller``'s k_stream per
follower and step, and (``add``) a residual on the action that gain gives.

u = the actor's tanh outputs in [-1, 1]: ``only`` u = (g,), ``add`` u = (r_a, r_beta, g).
k_stream = the controller's default x 2^(octaves g) (``one_sided``: 2^(octaves max(g, 0)), so
never below the default: the actor can only add to the base's push), and [a, beta] =
clip(b_k + s r, -1, 1) [a_max, beta_max], b_k the controller's normalised action with that gain
(r = 0 for ``only``). With u = 0 the policy is ``stream-controller`` exactly, as a residual
policy's is.

Why (docs/TRAINING.md, session 20): DDPG's residual on the action never learned to collide
less than its base, although a larger k_stream alone does in most cells; an actor whose output
is the gain moves the controller through its own gain, not through arbitrary accelerations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_control.controllers.stream import StreamController

GAIN_CHANNELS = ("none", "add", "only")  # none: the actor outputs the action (or a residual)


def actor_outputs(gain_channel: str, head: str) -> int:
    """Width of the actor's output for a gain channel and head."""
    if gain_channel not in GAIN_CHANNELS:
        raise ValueError(
            f"gain channel must be one of {', '.join(GAIN_CHANNELS)}, got '{gain_channel}'"
        )
    return {"none": 3 if head == "softmax" else 2, "add": 3, "only": 1}[gain_channel]


@dataclass(frozen=True)
class GainMapping:
    """How a policy's outputs become [a, beta]: ``channel`` none (they are [a, beta]), add or
    only, and the octaves, residual scale and one-sidedness of the gain."""

    channel: str = "none"
    octaves: float = 1.0
    residual_scale: float = 0.0
    one_sided: bool = False

    def inputs(self, u: np.ndarray, base: StreamController, limits: np.ndarray) -> np.ndarray:
        """[a, beta] in SI units (W, F, 2) from the actor's outputs ``u`` (W, F, n), through
        ``base``, which has just acted on this step's measurements; ``limits`` [a_max,
        beta_max]."""
        g = u[..., -1]  # (W, F)
        if self.one_sided:
            g = np.maximum(g, 0.0)
        k = base.gains.k_stream * 2.0 ** (self.octaves * g)
        b = np.clip(base.act_with_gain(k) / limits, -1.0, 1.0)  # (W, F, 2)
        if self.channel == "add":
            b = np.clip(b + self.residual_scale * u[..., :2], -1.0, 1.0)
        return b * limits
