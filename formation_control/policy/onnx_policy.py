"""A trained actor through ONNX Runtime (no torch), and the checks that refuse a mismatched model.

A model directory holds ``actor.onnx`` and ``policy.json`` (written by the trainer's export):
the observation layout version and width the actor was trained on, and the action mapping
(the ONNX graph already outputs [a m/s^2, beta rad/s^2] within the limits named there; a gain
policy's outputs u, which ``PolicyController`` maps through its base, ``policy/gain.py``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from formation_control.avoidance.observation import OBS_LAYOUT_VERSION, obs_width
from formation_control.policy.gain import GAIN_CHANNELS, GainMapping, actor_outputs
from formation_control.policy.observer import observation_params

POLICY_FORMAT = "formation_control.policy/1"
MODEL_FILE, CONFIG_FILE = "actor.onnx", "policy.json"
# what deployment reads from policy.json: key -> type, or a nested schema
SCHEMA = {
    "format": str,
    "observation": {"layout_version": int, "width": int, "n_neighbours": int},
    "action": {"head": str, "a_max_mps2": float, "beta_max_radps2": float},
    "onnx": {"input": str, "output": str},
}
KIND_NAMES = {int: "an integer", float: "a number", str: "a string"}
HEADS = ("softmax", "tanh")  # the actor heads the trainer builds (training/networks.py)
BASE_CONTROLLER = "stream-controller"  # the one base a residual policy may name (observation.base)


class ModelError(ValueError):
    """A model that is missing or does not fit this code or these robot limits (one-line
    message)."""


def read_policy_config(model_dir: str | Path) -> dict:
    path = Path(model_dir) / CONFIG_FILE
    if not path.is_file():
        raise ModelError(f"no policy config at {path}")
    try:
        config = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ModelError(f"{path} is not valid JSON ({exc.msg}, line {exc.lineno})") from None
    problem = schema_problem(config, SCHEMA)
    if problem:
        raise ModelError(f"{path}: {problem}")
    if config["format"] != POLICY_FORMAT:
        raise ModelError(f"{path}: format '{config['format']}' is not '{POLICY_FORMAT}'")
    if config["action"]["head"] not in HEADS:
        raise ModelError(f"{path}: action.head '{config['action']['head']}' is not one of {HEADS}")
    gain = config["action"].get("gain_channel", "none")  # models before gain policies: none
    if gain not in GAIN_CHANNELS:
        raise ModelError(f"{path}: action.gain_channel '{gain}' is not one of {GAIN_CHANNELS}")
    if gain != "none" and config["observation"].get("base") != BASE_CONTROLLER:
        raise ModelError(f"{path}: a gain policy acts through '{BASE_CONTROLLER}' as its base")
    return config


def schema_problem(value, schema: dict, where: str = "") -> str | None:
    """The first key of ``schema`` missing from ``value`` or of the wrong type, as a phrase."""
    if not isinstance(value, dict):
        return f"{where.rstrip('.') or 'the file'} is not an object"
    for key, kind in schema.items():
        name = f"{where}{key}"
        if key not in value:
            return f"missing key '{name}'"
        if isinstance(kind, dict):
            problem = schema_problem(value[key], kind, f"{name}.")
            if problem:
                return problem
        elif isinstance(value[key], bool) or not isinstance(
            value[key], (int, float) if kind is float else kind
        ):
            return f"'{name}' is {value[key]!r}, expected {KIND_NAMES[kind]}"
    return None


def check_compatible(
    config: dict, a_max_mps2: float, beta_max_radps2: float, model_dir: str | Path
) -> None:
    """Raise ModelError, naming ``model_dir`` (a user may load several), unless the model's
    observation layout and action limits match ours."""
    try:
        _check_compatible(config, a_max_mps2, beta_max_radps2)
    except ModelError as exc:
        raise ModelError(f"{model_dir}: {exc}") from None


def _check_compatible(config: dict, a_max_mps2: float, beta_max_radps2: float) -> None:
    obs = config["observation"]
    if obs["layout_version"] != OBS_LAYOUT_VERSION:
        raise ModelError(
            f"model observation layout v{obs['layout_version']}, "
            f"this code builds v{OBS_LAYOUT_VERSION}"
        )
    base = obs.get("base")
    if base not in (None, BASE_CONTROLLER):
        raise ModelError(f"model's base controller '{base}' is not '{BASE_CONTROLLER}'")
    width = obs_width(obs["n_neighbours"], base is not None)
    if obs["width"] != width:
        raise ModelError(
            f"model observation width {obs['width']} != {width} of layout v{OBS_LAYOUT_VERSION}"
        )
    if "params" in obs:
        problem = params_problem(obs["params"], observation_params())
        if problem:
            raise ModelError(f"{problem}: the model must be retrained for this code")
    elif base is not None:  # its base controller's gains are unknown (exported before the
        # record); a policy without a base sees only what test_shipped_models pins
        raise ModelError(
            "model has no observation.params (exported before they were recorded), so its "
            "base controller's gains are unknown: the model must be retrained for this code"
        )
    act = config["action"]
    for name, ours in (("a_max_mps2", a_max_mps2), ("beta_max_radps2", beta_max_radps2)):
        if not math.isclose(act[name], ours, rel_tol=1e-6):
            raise ModelError(f"model trained for {name} = {act[name]}, this robot has {ours}")


# Observation parameters added to the code after models were exported, each with the value
# that gives the code before it: a record made then lacks the key and was trained with that
# (give way is off at range 0, whatever its other settings).
ADDED_OBSERVATION_PARAMS = {
    "tracking": {"k_along": 0.15, "navigator_beyond_zone": False, "navigator_within_reach": False},
    "stream_controller": {
        "give_way_range_m": 0.0,
        "give_way_horizon_s": 8.0,
        "give_way_miss_m": 0.5,
        "give_way_min_speed_mps": 0.1,
        "neighbour_velocity_filter": 0.2,
        "give_way_confirm_steps": 5,
    },
}


def with_added_params(trained: dict) -> dict:
    """A model's recorded ``observation.params`` with the parameters added since
    (``ADDED_OBSERVATION_PARAMS``) filled in where the record lacks them."""
    return {
        group: {**ADDED_OBSERVATION_PARAMS.get(group, {}), **trained.get(group, {})}
        for group in sorted(set(trained) | set(ADDED_OBSERVATION_PARAMS))
    }


def params_problem(trained: dict, ours: dict) -> str | None:
    """The first parameter (``group.name``) whose trained value is not this code's, as a
    phrase, or None; a parameter added since the record was made counts at its old value."""
    recorded, trained = trained, with_added_params(trained)
    for group in sorted(set(trained) | set(ours)):
        a, b = trained.get(group, {}), ours.get(group, {})
        for name in sorted(set(a) | set(b)):
            if name in a and name not in recorded.get(group, {}) and a[name] != b.get(name):
                return (
                    f"model predates {group}.{name} (so was trained as with {a[name]!r}), "
                    f"this code has {b.get(name)!r}"
                )
            if name not in b:
                return (
                    f"model trained with {group}.{name} = {a[name]!r}, "
                    "a parameter this code does not have"
                )
            if name not in a:
                return f"model records no {group}.{name}, this code has {b[name]!r}"
            if a[name] != b[name]:
                return (
                    f"model trained with {group}.{name} = {a[name]!r}, this code has {b[name]!r}"
                )
    return None


def actor_metadata(head: str, residual_scale: float, gain_channel: str) -> dict[str, str]:
    """What the exporter writes into actor.onnx's metadata and the loader compares with
    policy.json's ``action``."""
    return {
        "head": head,
        "residual_scale": repr(float(residual_scale)),
        "gain_channel": gain_channel,
    }


def gain_of(config: dict) -> GainMapping:
    """The output mapping a policy.json describes (models before gain policies: none)."""
    action = config["action"]
    return GainMapping(
        action.get("gain_channel", "none"),
        float(action.get("gain_octaves", 1.0)),
        float(action.get("residual_scale", 0.0)),
        bool(action.get("gain_one_sided", False)),
    )


class OnnxPolicy:
    """obs (N, D) float32 -> [a, beta] (N, 2) (a gain policy's: u (N, n)), one ONNX Runtime
    session on one thread."""

    def __init__(self, model_dir: str | Path, a_max_mps2: float, beta_max_radps2: float) -> None:
        import onnxruntime as ort

        self.config = read_policy_config(model_dir)
        check_compatible(self.config, a_max_mps2, beta_max_radps2, model_dir)
        path = Path(model_dir) / MODEL_FILE
        if not path.is_file():
            raise ModelError(f"no ONNX model at {path}")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = opts.inter_op_num_threads = 1
        try:
            self.session = ort.InferenceSession(
                str(path), opts, providers=["CPUExecutionProvider"]
            )
        except Exception as exc:  # onnxruntime raises its own untyped errors for a corrupt file
            raise ModelError(f"cannot load {path}: {str(exc).splitlines()[0]}") from None
        stamped = self.session.get_modelmeta().custom_metadata_map  # {} before the stamp
        action = self.config["action"]
        # models exported before residual policies say no residual_scale: theirs is 0
        self.gain = gain_of(self.config)
        said_meta = actor_metadata(action["head"], self.gain.residual_scale, self.gain.channel)
        for key, said in said_meta.items():
            if key in stamped and stamped[key] != said:
                raise ModelError(
                    f"{path} was exported with {key} {stamped[key]}, "
                    f"but {CONFIG_FILE} says action.{key} {said}"
                )
        (inp,) = self.session.get_inputs()
        width = self.config["observation"]["width"]
        if inp.shape[-1] != width:
            raise ModelError(f"{path} takes {inp.shape[-1]} inputs, its config says {width}")
        self.input_name = inp.name
        self.width = width
        self.base: str | None = self.config["observation"].get(
            "base"
        )  # a residual policy's base controller
        self.n_out = 2 if self.gain.channel == "none" else actor_outputs(self.gain.channel, "tanh")

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        flat = np.ascontiguousarray(obs.reshape(-1, self.width), dtype=np.float32)
        (out,) = self.session.run(None, {self.input_name: flat})
        return out.reshape(*obs.shape[:-1], self.n_out).astype(np.float64)
