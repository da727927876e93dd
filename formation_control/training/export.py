"""Export the actor alone to ONNX, write policy.json beside it, and check ONNX Runtime == torch."""

from __future__ import annotations

import json
import logging
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import torch

from formation_control.avoidance.observation import OBS_LAYOUT_VERSION, obs_layout, obs_width
from formation_control.policy.gain import GainMapping
from formation_control.policy.observer import N_NEIGHBOURS, observation_params
from formation_control.policy.onnx_policy import (
    BASE_CONTROLLER,
    CONFIG_FILE,
    MODEL_FILE,
    POLICY_FORMAT,
    OnnxPolicy,
    actor_metadata,
)
from formation_control.training.networks import Actor, ScaledActor
from formation_control.training.torch_policy import TORCH_FILE
from sim_world.params import WorldParams


def action_mapping(head: str, residual_scale: float, gain_channel: str = "none") -> str:
    if gain_channel == "only":
        return (
            "[a, beta] = clip(b_k, -1, 1) [a_max, beta_max], b_k = stream-controller's "
            "normalised action with k_stream = default x 2^(gain_octaves u0), u0 >= 0 if "
            "gain_one_sided, u = tanh(z) (policy/gain.py)"
        )
    if gain_channel == "add":
        return (
            f"[a, beta] = clip(b_k + {residual_scale:g} (u0, u1), -1, 1) [a_max, beta_max], "
            "b_k = stream-controller's normalised action with k_stream = default x "
            "2^(gain_octaves u2), u2 >= 0 if gain_one_sided, u = tanh(z) (policy/gain.py)"
        )
    if head == "softmax":
        return "a = (2 u0 - 1) a_max, beta = (u1 - u2) beta_max, u = softmax(z)"
    if residual_scale > 0.0:
        return (
            f"[a, beta] = clip(b + {residual_scale:g} tanh(z), -1, 1) [a_max, beta_max], "
            "b = the base controller's normalised action (the observation's 'base' block)"
        )
    return "a = tanh(z0) a_max, beta = tanh(z1) beta_max"


def policy_config(
    actor: Actor,
    world: WorldParams,
    training: dict,
    command: str,
    gain: GainMapping,
) -> dict:
    base = BASE_CONTROLLER if actor.residual_scale > 0.0 else None
    is_gain = actor.gain_channel != "none"
    outputs = ["a_mps2", "beta_radps2"]
    if is_gain:
        outputs = ["u_a", "u_beta", "u_gain"] if actor.gain_channel == "add" else ["u_gain"]
    return {
        "format": POLICY_FORMAT,
        "observation": {
            "layout_version": OBS_LAYOUT_VERSION,
            "width": obs_width(N_NEIGHBOURS, base is not None),
            "n_neighbours": N_NEIGHBOURS,
            "blocks": obs_layout(N_NEIGHBOURS, base is not None),
            "base": base,
            "params": observation_params(),
        },
        "action": {
            "outputs": outputs,
            "head": actor.head,
            "residual_scale": actor.residual_scale,
            "gain_channel": actor.gain_channel,
            "gain_octaves": gain.octaves,
            "gain_one_sided": gain.one_sided,
            "mapping": action_mapping(actor.head, actor.residual_scale, actor.gain_channel),
            "a_max_mps2": world.a_max_mps2,
            "beta_max_radps2": world.beta_max_radps2,
        },
        "onnx": {"file": MODEL_FILE, "input": "obs", "output": "u" if is_gain else "action"},
        "training": training,
        "command": command,
    }


def stamp_actor(path: Path, actor: Actor) -> None:
    """Write the actor's head and residual scale into the ONNX file's metadata, so that a
    policy.json that does not describe this actor is refused at load (``onnx_policy``)."""
    import onnx

    model = onnx.load(str(path))
    onnx.helper.set_model_props(
        model, actor_metadata(actor.head, actor.residual_scale, actor.gain_channel)
    )
    onnx.save(model, str(path))


def save_torch_actor(path: Path, actor: Actor, width: int) -> None:
    """The actor's weights and what rebuilds it, for ``TorchPolicy``."""
    hidden = [m.out_features for m in actor.net if isinstance(m, torch.nn.Linear)][:-1]
    torch.save(
        {
            "state_dict": actor.state_dict(),
            "obs_width": width,
            "hidden": hidden,
            "head": actor.head,
            "residual_scale": actor.residual_scale,
            "gain_channel": actor.gain_channel,
        },
        path,
    )


@contextmanager
def quiet_exporter() -> Iterator[None]:
    """Silence what torch's ONNX exporter says about itself on every export (torch 2.13): a
    warning per torchvision operator it cannot register (torchvision is not installed, nor
    needed) and a FutureWarning from its own pytree use. Nothing about the exported graph."""
    registration = logging.getLogger("torch.onnx._internal.exporter._registration")
    level = registration.level
    registration.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*LeafSpec.*", category=FutureWarning)
            yield
    finally:
        registration.setLevel(level)


def export_policy(
    actor: Actor,
    world: WorldParams,
    out_dir: Path,
    training: dict,
    command: str,
    rng: np.random.Generator,
    gain: GainMapping | None = None,
) -> float:
    """Write actor.onnx, policy.json and actor.pt (the same actor for the torch runtime) to
    ``out_dir``; return max |ONNX - torch| over random observations (of a gain actor: of u).
    ``gain``: how the actor's outputs become [a, beta] (the trainer's ``gain_mapping``; by
    default the actor's own channel at 1 octave, two-sided)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    scaled = (
        ScaledActor(actor, world.a_max_mps2, world.beta_max_radps2)
        if actor.gain_channel == "none"
        else actor
    ).eval()
    width = obs_width(N_NEIGHBOURS, actor.residual_scale > 0.0)
    example = torch.zeros(2, width)
    with quiet_exporter():
        torch.onnx.export(
            scaled,
            (example,),
            str(out_dir / MODEL_FILE),
            input_names=["obs"],
            output_names=["action" if actor.gain_channel == "none" else "u"],
            dynamic_shapes={"obs": {0: torch.export.Dim("batch")}},
            external_data=False,
            verbose=False,
        )
    stamp_actor(out_dir / MODEL_FILE, actor)
    save_torch_actor(out_dir / TORCH_FILE, actor, width)
    gain = gain or GainMapping(actor.gain_channel, residual_scale=actor.residual_scale)
    if gain.channel != actor.gain_channel or gain.residual_scale != actor.residual_scale:
        raise ValueError(f"the gain mapping {gain} does not describe this actor")
    config = policy_config(actor, world, training, command, gain)
    (out_dir / CONFIG_FILE).write_text(json.dumps(config, indent=2) + "\n")
    obs = rng.normal(0.0, 2.0, size=(256, width)).astype(np.float32)
    with torch.no_grad():
        ref = scaled(torch.from_numpy(obs)).numpy()
    got = OnnxPolicy(out_dir, world.a_max_mps2, world.beta_max_radps2)(obs)
    return float(np.max(np.abs(got - ref)))
