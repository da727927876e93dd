"""Actor and critic of the paper: FC (64, 128, 128) with ReLU, one of each shared by all followers.

The actor outputs a normalised action in [-1, 1]^2, (a / a_max, beta / beta_max):
- ``softmax`` head (the paper): u = softmax(z), z in R^3; a_n = 2 u0 - 1, beta_n = u1 - u2.
  The paper maps a = u0 and beta = u1 - u2 "to a proper value"; centring a makes braking
  reachable. The simplex couples the two: |beta_n| <= (1 - a_n) / 2.
- ``tanh`` head: (a_n, beta_n) = tanh(z), z in R^2.
A residual actor (``residual_scale`` s > 0, tanh head) outputs clip(b + s tanh(z), -1, 1), b the
base controller's normalised action (the observation's last two entries); its last layer starts
at zero, so before training it acts exactly as the base controller.
A gain actor (``gain_channel`` add or only, ``policy/gain.py``) outputs u = tanh(z), 3 or 1
values, which the controller maps to [a, beta] through ``stream-controller``'s law; its last
layer starts at zero too (u = 0 is the base controller), and u is what its critic scores.
``ScaledActor`` multiplies by the limits; that is the graph exported to ONNX (a gain actor's is
the actor itself: the mapping needs the base controller, outside the graph).
"""

from __future__ import annotations

import torch
from torch import nn

from formation_control.policy.gain import actor_outputs
from formation_control.policy.onnx_policy import HEADS


def mlp(n_in: int, hidden: tuple[int, ...], n_out: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(n_in, h), nn.ReLU()]
        n_in = h
    layers.append(nn.Linear(n_in, n_out))
    return nn.Sequential(*layers)


class Actor(nn.Module):
    def __init__(
        self,
        obs_width: int,
        hidden: tuple[int, ...],
        head: str,
        residual_scale: float = 0.0,
        gain_channel: str = "none",
    ) -> None:
        super().__init__()
        if head not in HEADS:
            raise ValueError(f"head must be one of {', '.join(HEADS)}, got '{head}'")
        if residual_scale > 0.0 and head != "tanh":
            raise ValueError(
                "a residual actor needs the tanh head (its zero output is the base action)"
            )
        self.head, self.residual_scale = head, float(residual_scale)
        self.obs_width = obs_width  # an asymmetric critic's inputs follow in the replay rows
        if gain_channel != "none" and head != "tanh":
            raise ValueError("a gain actor needs the tanh head")
        self.gain_channel = gain_channel
        self.net = mlp(obs_width, hidden, actor_outputs(gain_channel, head))
        if self.residual_scale > 0.0 or gain_channel != "none":
            nn.init.zeros_(self.net[-1].weight)
            nn.init.zeros_(self.net[-1].bias)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.act_and_residual(obs)[0]

    def act_and_residual(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The normalised action and, for a residual actor, tanh(z) (else zeros); a gain actor's
        action is u = tanh(z) (``policy/gain.py``), all of it residual."""
        z = self.net(obs)
        if self.gain_channel != "none":
            u = torch.tanh(z)
            return u, u
        if self.head == "tanh":
            r = torch.tanh(z)
            if self.residual_scale > 0.0:
                return torch.clamp(obs[..., -2:] + self.residual_scale * r, -1.0, 1.0), r
            return r, torch.zeros_like(r)
        u = torch.softmax(z, dim=-1)
        a = torch.stack([2.0 * u[..., 0] - 1.0, u[..., 1] - u[..., 2]], dim=-1)
        return a, torch.zeros_like(a)


class Critic(nn.Module):
    """Q(o, a_n) for one follower (o with the privileged inputs of an asymmetric critic)."""

    def __init__(self, obs_width: int, hidden: tuple[int, ...], n_action: int = 2) -> None:
        super().__init__()
        self.net = mlp(obs_width + n_action, hidden, 1)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs, action], dim=-1)).squeeze(-1)


class ScaledActor(nn.Module):
    """obs -> [a m/s^2, beta rad/s^2]: the actor times the limits (what the node runs)."""

    def __init__(self, actor: Actor, a_max_mps2: float, beta_max_radps2: float) -> None:
        super().__init__()
        self.actor = actor
        self.register_buffer(
            "scale", torch.tensor([a_max_mps2, beta_max_radps2], dtype=torch.float32)
        )

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor(obs) * self.scale
