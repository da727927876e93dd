"""Named methods: ``name -> factory(setup) -> controller`` for simulate, evaluate and the node.

A name is a controller that needs no training (``CONTROLLERS``), a shipped policy
(``ddpg-<cost>``, from ``models/<cost>/``), or the path of a model directory (policy.json +
actor.onnx, e.g. a training run's output).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Callable

from formation_control.policy.models import POLICY_METHODS, POLICY_PREFIX, shipped_model_dir
from formation_control.policy.onnx_policy import CONFIG_FILE
from sim_world.params import WorldParams

if TYPE_CHECKING:  # the controller node imports this module and must not load the numba world
    from formation_control.formation import FormationSetup
    from formation_control.rollout import Controller

CONTROLLERS = ("tracking", "apf-controller", "stream-controller")
METHODS = CONTROLLERS + POLICY_METHODS
RUNTIMES = ("onnx", "torch")  # what runs a policy's actor


def is_model_dir(name: str) -> bool:
    return (Path(name) / CONFIG_FILE).is_file()


def is_method(name: str) -> bool:
    return name in METHODS or is_model_dir(name)


def controller_factory(
    name: str,
    params: WorldParams,
    model_dir: str | Path | None = None,
    backend: str = "numba",
    runtime: str = "onnx",
) -> Callable[[FormationSetup], Controller]:
    """The factory of a named controller, ``factory(setup) -> controller``; a policy's model is
    loaded (and checked) here, once. ``backend`` of the stream avoidance: 'numba' for batches,
    'python' for one robot (the node's default). ``runtime`` of a policy's actor: 'onnx' (ONNX
    Runtime, actor.onnx) or 'torch' (the trainer's network, actor.pt; needs torch)."""
    if runtime not in RUNTIMES:
        raise ValueError(f"actor runtime must be one of {', '.join(RUNTIMES)}, got '{runtime}'")
    if name == "tracking":
        from formation_control.controllers.tracking import TrackingController

        return lambda setup: TrackingController(
            params, setup.slots_m, formation_slots_m=setup.formation_slots_m
        )
    if name == "apf-controller":
        from formation_control.controllers.apf import ApfController

        return lambda setup: ApfController(
            params,
            setup.slots_m,
            setup.beam_angles_rad,
            formation_slots_m=setup.formation_slots_m,
        )
    if name == "stream-controller":
        from formation_control.controllers.stream import StreamController

        return lambda setup: StreamController(
            params,
            setup.slots_m,
            setup.beam_angles_rad,
            backend=backend,
            formation_slots_m=setup.formation_slots_m,
        )
    if name.startswith(POLICY_PREFIX) or is_model_dir(name):
        from formation_control.policy.controller import PolicyController
        from formation_control.policy.observer import Observer
        from formation_control.policy.onnx_policy import OnnxPolicy

        path = model_dir or (shipped_model_dir(name) if name.startswith(POLICY_PREFIX) else name)
        if runtime == "torch":
            from formation_control.training.torch_policy import TorchPolicy

            policy = TorchPolicy(path, params.a_max_mps2, params.beta_max_radps2)
        else:
            policy = OnnxPolicy(path, params.a_max_mps2, params.beta_max_radps2)
        return lambda setup: PolicyController(
            Observer(params, setup, backend=backend, base=policy.base is not None), policy
        )
    if "/" in name or Path(name).exists():
        raise ValueError(
            f"no model directory at '{name}' (one holds {CONFIG_FILE} and actor.onnx)"
        )
    raise ValueError(
        f"unknown method '{name}' (choose from {', '.join(METHODS)}, or a model directory)"
    )
