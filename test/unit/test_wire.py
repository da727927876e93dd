"""The wire formats round-trip, read rosbags-like messages too, and reject what is not theirs
with a one-line reason."""

from types import SimpleNamespace as NS

import numpy as np
import pytest

from formation_control.wire import bearings, cloud, contacts, relative
from formation_control.wire.cloud import WireError


def message(rows: np.ndarray, bigendian: bool = False, data=None) -> NS:
    """What a PointCloud2 carries, as attributes (rclpy's and rosbags' messages alike)."""
    order = ">" if bigendian else "<"
    return NS(
        fields=[
            NS(name=n, offset=o, datatype=d, count=c) for n, o, d, c in cloud.fields(rows.dtype)
        ],
        height=1,
        width=len(rows),
        point_step=rows.dtype.itemsize,
        is_bigendian=bigendian,
        data=rows.astype(rows.dtype.newbyteorder(order)).tobytes() if data is None else data,
    )


def test_relative_round_trip_is_exact():
    rng = np.random.default_rng(0)
    agent, r, b = np.array([0, 2, 3]), rng.uniform(0, 9, 3), rng.uniform(-np.pi, np.pi, 3)
    rows = relative.encode(agent, r, b)
    got = relative.decode(message(rows))
    assert np.array_equal(got[0], agent)
    assert np.array_equal(got[1], r) and np.array_equal(got[2], b)  # float64: bit for bit
    assert np.allclose(rows["x"], r * np.cos(b), atol=1e-5)  # the display points
    assert relative.problem(message(rows), 5) is None


def test_bearings_and_contacts_round_trip_and_big_endian_is_read():
    rows = bearings.encode(np.array([1, 4]), np.array([0.5, -3.0]))
    for big in (False, True):
        agent, b = bearings.decode(message(rows, bigendian=big))
        assert agent.tolist() == [1, 4] and b.tolist() == [0.5, -3.0]
    flags = np.array([0, 1, 2, 3], np.uint8)
    rows = contacts.encode(np.arange(8.0).reshape(4, 2), flags)
    assert np.array_equal(contacts.decode(message(rows)), flags)
    assert rows.dtype.itemsize == 17  # packed: no padding a reader must know of


def test_rosbags_style_uint8_array_data_is_read():
    rows = bearings.encode(np.array([2]), np.array([1.0]))
    msg = message(rows, data=np.frombuffer(cloud.pack(rows), np.uint8))
    assert bearings.decode(msg)[0].tolist() == [2]


def test_empty_table_is_no_measurement():
    rows = relative.encode(np.array([], int), np.array([]), np.array([]))
    assert len(relative.decode(message(rows))[0]) == 0
    assert relative.problem(message(rows), 5) is None


@pytest.mark.parametrize(
    "change, reason",
    [
        (lambda m: setattr(m, "fields", m.fields[:2]), "fields x, y are not x, y, z, agent"),
        (lambda m: setattr(m.fields[4], "datatype", 7), "field range: offset 16, datatype 7"),
        (lambda m: setattr(m, "point_step", 24), "point_step 24 is not 32"),
        (lambda m: setattr(m, "data", m.data[:-1]), "63 bytes of data for 2 points of 32"),
        (lambda m: setattr(m, "width", 3), "64 bytes of data for 3 points of 32"),
    ],
)
def test_a_message_of_another_format_is_refused(change, reason):
    msg = message(relative.encode(np.array([0, 1]), np.ones(2), np.zeros(2)))
    change(msg)
    with pytest.raises(WireError, match=reason):
        relative.decode(msg)
    assert relative.problem(msg, 5).startswith(reason)


def test_problems_of_the_values():
    def rel(agent, r, b):
        with np.errstate(invalid="ignore"):  # the display columns of a non-finite bearing
            rows = relative.encode(np.array(agent), np.array(r, float), np.array(b, float))
        return message(rows)

    assert relative.problem(rel([5], [1], [0]), 5) == "agent 5 does not exist (0..4)"
    assert relative.problem(rel([1, 1], [1, 1], [0, 0]), 5) == "agent 1 appears twice"
    assert relative.problem(rel([2], [np.nan], [0]), 5) == "agent 2: range nan m"
    assert relative.problem(rel([2], [-1], [0]), 5) == "agent 2: range -1.0 m"
    assert relative.problem(rel([2], [1], [np.inf]), 5) == "agent 2: bearing inf rad"
    b = message(bearings.encode(np.array([0]), np.array([0.0])))
    assert bearings.problem(b, 5) == "agent 0 does not exist (1..4)"  # the navigator
    c = message(contacts.encode(np.zeros((2, 2)), np.zeros(2, np.uint8))[::-1].copy())
    with pytest.raises(WireError, match="followers are not 1..F in order"):
        contacts.decode(c)
