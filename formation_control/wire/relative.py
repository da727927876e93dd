"""``robot_<i>/relative_agents``: range/bearing measurements of the other agents.

A PointCloud2 in the measuring robot's ``robot_<i>/base_link``, stamped with the time of the
measurement, one point per agent measured (in the connection zone); an agent not in the cloud
was not measured. Columns: ``agent`` (0 = the navigator, j = follower j - 1), ``range`` [m]
and ``bearing`` [rad, REP 103: counter-clockwise from x forward] as measured (float64, so the
simulator's trial gives the offline numbers exactly), and ``x, y, z`` (float32, m: range
(cos, sin)(bearing), 0) so RViz shows the points where the robot sees its neighbours.
"""

from __future__ import annotations

import numpy as np

from formation_control.wire.cloud import agents_problem, unpack
from formation_control.wire.cloud import read as cloud_read

DTYPE = np.dtype(
    [
        ("x", "<f4"),
        ("y", "<f4"),
        ("z", "<f4"),
        ("agent", "<u4"),
        ("range", "<f8"),
        ("bearing", "<f8"),
    ]
)


def encode(agent: np.ndarray, range_m: np.ndarray, bearing_rad: np.ndarray) -> np.ndarray:
    """Rows (N,) for agents ``agent`` (N,) at ``range_m`` (N,), ``bearing_rad`` (N,)."""
    rows = np.zeros(len(agent), DTYPE)
    rows["agent"], rows["range"], rows["bearing"] = agent, range_m, bearing_rad
    rows["x"], rows["y"] = range_m * np.cos(bearing_rad), range_m * np.sin(bearing_rad)
    return rows


def decode(msg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """agent (N,) int64, range [m] (N,), bearing [rad] (N,) of a message (WireError if it is
    not this format)."""
    rows = unpack(msg, DTYPE)
    return rows["agent"].astype(np.int64), rows["range"].copy(), rows["bearing"].copy()


def check(
    agent: np.ndarray, range_m: np.ndarray, bearing_rad: np.ndarray, n_agents: int
) -> str | None:
    """Why decoded rows cannot be used, or None: an agent that does not exist or appears
    twice, a range that is negative or not finite, a bearing not finite."""
    reason = agents_problem(agent, 0, n_agents - 1)
    if reason:
        return reason
    range_ok = np.isfinite(range_m) & (range_m >= 0.0)
    bad = np.flatnonzero(~range_ok | ~np.isfinite(bearing_rad))
    if not len(bad):
        return None
    k = bad[0]
    if not range_ok[k]:
        return f"agent {agent[k]}: range {range_m[k]} m"
    return f"agent {agent[k]}: bearing {bearing_rad[k]} rad"


def read(msg, n_agents: int) -> tuple[tuple | None, str | None]:
    """The decoded columns of a received message and why they cannot be used (not this
    format, or ``check``), None when they can."""
    return cloud_read(msg, decode, check, n_agents)


def problem(msg, n_agents: int) -> str | None:
    """Why a received message cannot be used, or None."""
    return read(msg, n_agents)[1]
