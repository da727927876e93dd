"""A run's checkpoint: everything the loop needs to continue exactly where it was.

``checkpoint.pt`` (torch, weights-only loadable): the four networks and both optimisers, the
counters, the exploration Generator's and torch's RNG states, the state that replays the
environment's last reset, the best actor so far and the reference validation. ``replay.npz``
beside it: the replay buffer (~300 MB at the default 1 M transitions), written with every
checkpoint of an unfinished run and removed when the run finishes (a finished run does not
resume). Checkpoints are written at episode boundaries only, where every world has just
been reset, so no world is caught midway.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch

CHECKPOINT, REPLAY = "checkpoint.pt", "replay.npz"


def save(out: Path, state: dict, buffer=None) -> None:
    """Write ``state`` (and the replay ``buffer`` unless the run finished), each atomically,
    the replay first: a checkpoint on disk always has its replay."""
    if buffer is not None:
        buffer.save(out / REPLAY)
    tmp = out / (CHECKPOINT + ".tmp")
    torch.save(state, tmp)
    os.replace(tmp, out / CHECKPOINT)
    if buffer is None:
        (out / REPLAY).unlink(missing_ok=True)


def load(out: Path, run_config: dict) -> dict:
    """The checkpoint of the unfinished run in ``out`` whose config.json is ``run_config``
    (ValueError with the reason, one line, if it cannot be resumed)."""
    path = out / CHECKPOINT
    if not path.is_file():
        raise ValueError(f"nothing to resume in {out}: no {CHECKPOINT}")
    config_path = out / "config.json"
    saved = json.loads(config_path.read_text()) if config_path.is_file() else {}
    for key in ("ddpg", "world"):
        if saved.get(key) != run_config[key]:
            diff = _first_difference(saved.get(key), run_config[key])
            raise ValueError(f"cannot resume {out}: its config.json has another {key} ({diff})")
    state = torch.load(path, weights_only=True)
    if state.get("finished", True):
        raise ValueError(f"{out} holds a finished run: nothing to resume")
    if not (out / REPLAY).is_file():
        raise ValueError(f"cannot resume {out}: {REPLAY} is missing")
    return state


def _first_difference(a, b, where: str = "") -> str:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                return _first_difference(a.get(key), b.get(key), f"{where}{key}.")
    return f"{where.rstrip('.') or 'all'}: {a!r} there, {b!r} here"
