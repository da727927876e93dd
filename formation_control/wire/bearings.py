"""``/navigator/antenna`` (what the navigator's antenna array measures) and
``/navigator/bearings`` (the navigator's broadcast of it to the followers).

A PointCloud2 in ``map``, stamped with the time of the measurement, one point per follower
heard (an absent follower was not heard). Columns: ``agent`` (follower j - 1 is agent j) and
``bearing`` [rad]: the bearing theta_0j of agent j from the navigator, measured in the axes of
``map`` (REP 103: counter-clockwise from x). A bearing is no position, so the cloud has no
``x, y, z`` and RViz shows nothing of it.
"""

from __future__ import annotations

import numpy as np

from formation_control.wire.cloud import agents_problem, unpack
from formation_control.wire.cloud import read as cloud_read

DTYPE = np.dtype([("agent", "<u4"), ("bearing", "<f8")])


def encode(agent: np.ndarray, bearing_rad: np.ndarray) -> np.ndarray:
    """Rows (N,) for followers heard, ``agent`` (N,) at ``bearing_rad`` (N,)."""
    rows = np.zeros(len(agent), DTYPE)
    rows["agent"], rows["bearing"] = agent, bearing_rad
    return rows


def decode(msg) -> tuple[np.ndarray, np.ndarray]:
    """agent (N,) int64, bearing [rad] (N,) (WireError if the message is not this format)."""
    rows = unpack(msg, DTYPE)
    return rows["agent"].astype(np.int64), rows["bearing"].copy()


def check(agent: np.ndarray, bearing_rad: np.ndarray, n_agents: int) -> str | None:
    """Why decoded rows cannot be used, or None: an agent that is no follower or appears
    twice, a bearing that is not finite."""
    reason = agents_problem(agent, 1, n_agents - 1)
    if reason:
        return reason
    bad = np.flatnonzero(~np.isfinite(bearing_rad))
    return f"agent {agent[bad[0]]}: bearing {bearing_rad[bad[0]]} rad" if len(bad) else None


def read(msg, n_agents: int) -> tuple[tuple | None, str | None]:
    """The decoded columns of a received message and why they cannot be used (not this
    format, or ``check``), None when they can."""
    return cloud_read(msg, decode, check, n_agents)


def problem(msg, n_agents: int) -> str | None:
    """Why a received message cannot be used, or None."""
    return read(msg, n_agents)[1]
