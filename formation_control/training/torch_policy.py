"""A trained actor through torch instead of ONNX Runtime, for users who train with torch and
want to run what they trained without exporting to ONNX first.

It runs the trainer's own network (``training/networks.py``) from ``actor.pt``, which the
export writes beside ``actor.onnx`` (the same selected actor, with what it takes to rebuild
it). Needs torch (``pip install '.[train]'``); ONNX Runtime stays the default and the
deployment path, and nothing else here imports torch.
"""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np

from formation_control.policy.onnx_policy import (
    CONFIG_FILE,
    ModelError,
    check_compatible,
    gain_of,
    read_policy_config,
)

TORCH_FILE = "actor.pt"


class TorchPolicy:
    """obs (N, D) float32 -> [a, beta] (N, 2) (a gain policy's: u (N, n)), the torch actor on
    one thread."""

    def __init__(self, model_dir: str | Path, a_max_mps2: float, beta_max_radps2: float) -> None:
        self.config = read_policy_config(model_dir)
        check_compatible(self.config, a_max_mps2, beta_max_radps2, model_dir)
        path = Path(model_dir) / TORCH_FILE
        if not path.is_file():
            raise ModelError(
                f"no torch actor at {path} (the export writes it; models exported before it, "
                "models/previous/stream among them, have only actor.onnx: use actor_runtime "
                "'onnx')"
            )
        try:
            import torch
        except ImportError:
            raise ModelError("the torch actor needs torch: pip install '.[train]'") from None
        from formation_control.training.networks import Actor, ScaledActor

        torch.set_num_threads(1)
        try:
            saved = torch.load(path, weights_only=True)
            actor = Actor(
                saved["obs_width"],
                tuple(saved["hidden"]),
                saved["head"],
                saved["residual_scale"],
                saved.get("gain_channel", "none"),  # actors saved before gain policies: none
            )
            actor.load_state_dict(saved["state_dict"])
        except (KeyError, RuntimeError, ValueError, TypeError, pickle.UnpicklingError) as exc:
            raise ModelError(f"cannot load {path}: {str(exc).splitlines()[0]}") from None
        action = self.config["action"]
        self.gain = gain_of(self.config)
        said = (action["head"], self.gain.residual_scale, self.gain.channel)
        if (
            saved["head"] != said[0]
            or not math.isclose(saved["residual_scale"], said[1])
            or actor.gain_channel != said[2]
        ):
            raise ModelError(
                f"{path} holds a {saved['head']} actor of residual scale "
                f"{saved['residual_scale']} and gain channel {actor.gain_channel}, but "
                f"{CONFIG_FILE} says {', '.join(map(str, said))}"
            )
        self.width = self.config["observation"]["width"]
        if saved["obs_width"] != self.width:
            raise ModelError(f"{path} takes {saved['obs_width']} inputs, its config {self.width}")
        self.base: str | None = self.config["observation"].get("base")
        self.torch = torch
        self.net = (
            ScaledActor(actor, action["a_max_mps2"], action["beta_max_radps2"])
            if actor.gain_channel == "none"
            else actor
        ).eval()
        self.n_out = 2 if actor.gain_channel == "none" else actor.net[-1].out_features

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        flat = np.ascontiguousarray(obs.reshape(-1, self.width), dtype=np.float32)
        with self.torch.no_grad():
            out = self.net(self.torch.from_numpy(flat)).numpy()
        return out.reshape(*obs.shape[:-1], self.n_out).astype(np.float64)
