"""``/world/contacts``: what each follower touches, after every step of the simulator.

A PointCloud2 in ``map``, stamped with the time the step reached, one point per follower in
index order. Columns: ``agent`` (follower j - 1 is agent j), ``contact`` (0 free; bit
``CONTACT_OBSTACLE`` an obstacle, bit ``CONTACT_PAIR`` another follower) and ``x, y, z``
(float32, m: where the follower is, so RViz can show the contacts where they happen).
"""

from __future__ import annotations

import numpy as np

from formation_control.wire.cloud import WireError, unpack

DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("agent", "<u4"), ("contact", "u1")])


def encode(position_m: np.ndarray, contact: np.ndarray) -> np.ndarray:
    """Rows (F,) for followers at ``position_m`` (F, 2) with contact flags ``contact`` (F,)."""
    rows = np.zeros(len(contact), DTYPE)
    rows["agent"] = np.arange(1, len(contact) + 1)
    rows["contact"] = contact
    rows["x"], rows["y"] = position_m[:, 0], position_m[:, 1]
    return rows


def decode(msg) -> np.ndarray:
    """The contact flags (F,) uint8, by follower index (WireError if the message is not this
    format or its followers are not 1..F in order)."""
    rows = unpack(msg, DTYPE)
    if not np.array_equal(rows["agent"], np.arange(1, len(rows) + 1)):
        raise WireError("followers are not 1..F in order")
    return rows["contact"].copy()
