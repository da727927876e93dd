"""A bag whose recorder was killed: what was flushed survives, bag-repair closes it, and a
standard reader (rosbags' AnyReader) then reads it. No ROS needed."""

import shutil
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from formation_control.bag_repair import flush, recover, repair

TYPES = get_typestore(Stores.ROS2_JAZZY)


def message(k: int) -> bytes:
    String = TYPES.types["std_msgs/msg/String"]
    return TYPES.serialize_cdr(String(data=f"message {k}"), "std_msgs/msg/String")


def killed_bag(tmp_path: Path, flushed: int, pending: int) -> Path:
    """The bag directory as a SIGKILL would leave it: ``flushed`` messages flushed, then
    ``pending`` more written but never flushed or closed."""
    live = tmp_path / "live"
    writer = Writer(live, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = [writer.add_connection(t, "std_msgs/msg/String", typestore=TYPES) for t in "ab"]
    for k in range(flushed + pending):
        writer.write(conns[k % 2], 1_000 + k, message(k))
        if k == flushed - 1:
            flush(writer)
    killed = tmp_path / "killed"
    shutil.copytree(live, killed)  # the files as they are on disk now
    writer.close()
    return killed


def test_a_killed_recorders_bag_is_repaired_with_every_flushed_message(tmp_path):
    bag = killed_bag(tmp_path, flushed=300, pending=40)
    assert not (bag / "metadata.yaml").exists()
    counts = repair(bag)
    assert counts == {"a": 150, "b": 150}
    assert (bag / "metadata.yaml").exists()
    assert (tmp_path / "killed.unclosed" / "live.mcap").exists()  # nothing thrown away
    with AnyReader([bag], default_typestore=TYPES) as reader:
        got = [
            (conn.topic, t, reader.deserialize(raw, conn.msgtype).data)
            for conn, t, raw in reader.messages()
        ]
    assert got == [("ab"[k % 2], 1_000 + k, f"message {k}") for k in range(300)]
    with open(bag / "killed.mcap", "rb") as f:  # the mcap package's seeking reader
        reader = make_reader(f)
        assert reader.get_summary().statistics.message_count == 300
        assert sum(1 for _ in reader.iter_messages()) == 300


def test_a_closed_bag_needs_no_repair(tmp_path):
    bag = killed_bag(tmp_path, flushed=10, pending=0)
    shutil.rmtree(bag)
    live = tmp_path / "live"
    messages, closed = recover(live / "live.mcap")
    assert closed and len(list(messages)) == 10
    with pytest.raises(ValueError, match="closed already"):
        repair(live)


def test_bag_report_tells_an_unclosed_bag_from_a_directory_that_is_no_bag(tmp_path):
    from formation_control.bag_report import read_trial

    with pytest.raises(ValueError, match="bag-repair"):
        read_trial(killed_bag(tmp_path, flushed=4, pending=2))
    (tmp_path / "notes").mkdir()
    with pytest.raises(ValueError, match="is not a rosbag2 directory") as err:
        read_trial(tmp_path / "notes")
    assert "bag-repair" not in str(err.value)
