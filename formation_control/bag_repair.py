"""Bags that survive a crash: the recorder closes an MCAP chunk and flushes the file every
``flush_every_s``, so a killed recorder leaves complete chunks up to then (but no summary,
footer or ``metadata.yaml``); ``formation-control bag-repair DIR`` (what ``ros2 bag reindex``
is for rosbag2) reads such a file record by record and writes the bag again, closed, keeping
the unclosed original beside it.

The MCAP records read here (mcap.dev/spec): a record is an opcode (1 byte) and a length
(uint64 LE); strings and byte arrays are a uint32 length and the bytes. No ROS needed.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

MAGIC = b"\x89MCAP0\r\n"
SCHEMA, CHANNEL, MESSAGE, CHUNK, FOOTER = 0x03, 0x04, 0x05, 0x06, 0x02
UNCLOSED_SUFFIX = ".unclosed"


class Recovered(NamedTuple):
    topic: str
    msgtype: str
    timestamp_ns: int
    data: bytes


def flush(writer: Writer) -> None:
    """Close the pending chunk of a rosbags MCAP writer (if it holds a message) and flush the
    file to the OS: everything written so far survives a SIGKILL. Uses the storage's own
    chunk closing (rosbags 0.11: ``McapWriter.close_chunk``)."""
    storage = writer.storage
    if storage.chunk.msgs:
        storage.close_chunk()
    storage.bio.flush()


def _string(buf: memoryview, at: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", buf, at)
    return bytes(buf[at + 4 : at + 4 + n]).decode(), at + 4 + n


def _records(buf: memoryview) -> Iterator[tuple[int, memoryview]]:
    """(opcode, content) of each complete record; stops at the first truncated one."""
    at = 0
    while at + 9 <= len(buf):
        op = buf[at]
        (n,) = struct.unpack_from("<Q", buf, at + 1)
        if at + 9 + n > len(buf):
            return
        yield op, buf[at + 9 : at + 9 + n]
        at += 9 + n


def _chunk_records(compression: str, data: memoryview) -> memoryview:
    if compression != "":  # the recorder writes uncompressed chunks (rosbags' default)
        raise ValueError(f"chunk compression '{compression}' is not supported")
    return data


def recover(path: Path) -> tuple[Iterator[Recovered], bool]:
    """Every message of an MCAP file, closed or not, in file order, and whether it was closed
    (has a footer). A truncated last record, or one inside the last chunk, is left out. The
    file is read at once: the messages stay readable after the file is moved."""
    raw = Path(path).read_bytes()
    if not raw.startswith(MAGIC):
        raise ValueError(f"{path} is not an MCAP file")
    buf = memoryview(raw)[len(MAGIC) :]
    closed = any(op == FOOTER for op, _ in _records(buf))
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, int]] = {}

    def messages(records: Iterator[tuple[int, memoryview]]) -> Iterator[Recovered]:
        for op, rec in records:
            if op == SCHEMA:
                (sid,) = struct.unpack_from("<H", rec, 0)
                schemas[sid] = _string(rec, 2)[0]
            elif op == CHANNEL:
                cid, sid = struct.unpack_from("<HH", rec, 0)
                channels[cid] = (_string(rec, 4)[0], sid)
            elif op == MESSAGE:
                (cid,) = struct.unpack_from("<H", rec, 0)
                (log_time,) = struct.unpack_from("<Q", rec, 6)
                topic, sid = channels[cid]
                yield Recovered(topic, schemas[sid], log_time, bytes(rec[22:]))
            elif op == CHUNK:
                compression, at = _string(rec, 28)
                (n,) = struct.unpack_from("<Q", rec, at)
                inner = _chunk_records(compression, rec[at + 8 : at + 8 + n])
                yield from messages(_records(inner))

    return messages(_records(buf)), closed


def repair(bag: Path) -> dict[str, int]:
    """Rewrite the unclosed bag directory ``bag`` as a closed one (same path, metadata.yaml
    included); the original moves to ``<bag>.unclosed``. Returns the messages per topic.
    ValueError (one line) if there is nothing to repair."""
    bag = Path(bag)
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise ValueError(f"{bag}: expected one .mcap file, found {len(files)}")
    messages, closed = recover(files[0])
    if closed and (bag / "metadata.yaml").exists():
        raise ValueError(f"{bag} is closed already: nothing to repair")
    original = bag.with_name(bag.name + UNCLOSED_SUFFIX)
    if original.exists():
        raise ValueError(f"{original} exists: move it away first")
    bag.rename(original)  # the messages are read already: the bag's path is free
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections: dict[str, object] = {}
    counts: dict[str, int] = {}
    for m in messages:
        if m.topic not in connections:
            connections[m.topic] = writer.add_connection(m.topic, m.msgtype, typestore=typestore)
        writer.write(connections[m.topic], m.timestamp_ns, m.data)
        counts[m.topic] = counts.get(m.topic, 0) + 1
    writer.close()
    for extra in original.iterdir():  # counts.json and the like go back beside the bag
        if extra.suffix != ".mcap" and not (bag / extra.name).exists():
            (bag / extra.name).write_bytes(extra.read_bytes())
    return counts
