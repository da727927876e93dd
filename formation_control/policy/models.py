"""Where the shipped policies live: ``models/<cost>/`` under the package's share directory
(colcon, via the ament index), the source tree, or a pip install's prefix
(``formation_control/resources.py``)."""

from __future__ import annotations

from pathlib import Path

from formation_control.avoidance.costs import COSTS
from formation_control.policy.onnx_policy import CONFIG_FILE, ModelError
from formation_control.resources import share_dirs

POLICY_PREFIX = "ddpg-"
POLICY_METHODS = tuple(POLICY_PREFIX + c for c in COSTS)


def model_dirs() -> list[Path]:
    return [root / "models" for root in share_dirs()]


def shipped_model_dir(method: str) -> Path:
    """``ddpg-<cost>`` -> the directory of that shipped model."""
    cost = method.removeprefix(POLICY_PREFIX)
    if not method.startswith(POLICY_PREFIX) or cost not in COSTS:
        raise ModelError(f"'{method}' is not a shipped policy ({', '.join(POLICY_METHODS)})")
    for root in model_dirs():
        if (root / cost / CONFIG_FILE).is_file():
            return root / cost
    raise ModelError(
        f"no shipped model for '{method}' in {' or '.join(str(r) for r in model_dirs())}"
    )
