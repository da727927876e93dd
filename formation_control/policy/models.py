"""Where the shipped policies live: ``models/<cost>/`` in the source tree, or
``share/formation_control/models/<cost>/`` in an installed (pip or colcon) prefix."""

from __future__ import annotations

import sys
from pathlib import Path

from formation_control.avoidance.costs import COSTS
from formation_control.policy.onnx_policy import CONFIG_FILE, ModelError

POLICY_PREFIX = "ddpg-"
POLICY_METHODS = tuple(POLICY_PREFIX + c for c in COSTS)


def model_dirs() -> list[Path]:
    return [
        Path(__file__).resolve().parents[2] / "models",
        Path(sys.prefix) / "share" / "formation_control" / "models",
    ]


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
