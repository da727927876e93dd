"""A table of named columns as the fields and bytes of a ``sensor_msgs/PointCloud2``.

A format is a packed numpy structured dtype; ``fields`` gives its PointField entries, ``pack``
the bytes of its rows, and ``unpack`` reads a received message back into rows after checking
that it is exactly that format (its fields, its sizes). The message is read by attribute, so
rclpy's messages and rosbags' both work; building one is the node's job (``to_cloud`` in
``formation_control.nodes.conversions``).
"""

from __future__ import annotations

import functools

import numpy as np

# sensor_msgs/PointField datatypes by numpy dtype kind and size
DATATYPES = {
    ("i", 1): 1,
    ("u", 1): 2,
    ("i", 2): 3,
    ("u", 2): 4,
    ("i", 4): 5,
    ("u", 4): 6,
    ("f", 4): 7,
    ("f", 8): 8,
}


class WireError(ValueError):
    """A message that is not the format it was sent as; the text is the reason, one line."""


@functools.lru_cache(maxsize=None)
def _fields(dtype: np.dtype) -> tuple[tuple[str, int, int, int], ...]:
    out = []
    for name in dtype.names:
        sub, offset = dtype.fields[name][:2]
        out.append((name, offset, DATATYPES[(sub.kind, sub.itemsize)], 1))
    return tuple(out)


def fields(dtype: np.dtype) -> list[tuple[str, int, int, int]]:
    """(name, offset [bytes], PointField datatype, count) of each column."""
    return list(_fields(dtype))


def pack(rows: np.ndarray) -> bytes:
    """The little-endian bytes of ``rows`` (N,) of a format's dtype."""
    return rows.astype(rows.dtype.newbyteorder("<"), copy=False).tobytes()


def unpack(msg, dtype: np.dtype) -> np.ndarray:
    """The rows (N,) of a PointCloud2 ``msg`` of format ``dtype``; WireError if it is not."""
    got = [(f.name, int(f.offset), int(f.datatype), int(f.count)) for f in msg.fields]
    want = _fields(dtype)
    if [g[0] for g in got] != [w[0] for w in want]:
        names = ", ".join(g[0] for g in got) or "none"
        raise WireError(f"fields {names} are not {', '.join(dtype.names)}")
    for g, w in zip(got, want):
        if g != w:
            raise WireError(
                f"field {g[0]}: offset {g[1]}, datatype {g[2]}, count {g[3]} where the format "
                f"has {w[1]}, {w[2]}, {w[3]}"
            )
    n = int(msg.width) * int(msg.height)
    if int(msg.point_step) != dtype.itemsize:
        raise WireError(f"point_step {msg.point_step} is not {dtype.itemsize}")
    data = memoryview(msg.data).cast("B") if not isinstance(msg.data, np.ndarray) else msg.data
    if len(data) != n * dtype.itemsize:
        raise WireError(f"{len(data)} bytes of data for {n} points of {dtype.itemsize}")
    order = ">" if msg.is_bigendian else "<"
    rows = np.frombuffer(bytes(data), dtype=dtype.newbyteorder(order), count=n)
    return rows.astype(dtype.newbyteorder("="))


def agents_problem(agent: np.ndarray, first: int, last: int) -> str | None:
    """Why a column of agent indices cannot be used (one outside first..last, one twice)."""
    bad = agent[(agent < first) | (agent > last)]
    if len(bad):
        return f"agent {bad[0]} does not exist ({first}..{last})"
    counts = np.bincount(agent - first, minlength=last - first + 1)  # within first..last now
    twice = np.flatnonzero(counts > 1)
    if len(twice):
        return f"agent {twice[0] + first} appears twice"
    return None


def read(msg, decode, check, n_agents: int) -> tuple[tuple | None, str | None]:
    """A measurement table's decoded columns (``decode(msg)``) and why they cannot be used
    (not the format, or ``check(*columns, n_agents)``), None when they can."""
    try:
        columns = decode(msg)
    except WireError as err:
        return None, str(err)
    return columns, check(*columns, n_agents)
