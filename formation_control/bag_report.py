"""Metrics of a recorded trial, from the bag alone (``rosbags``; no ROS install needed).

Step k pairs every follower's ``odom`` stamped t_k with ``/navigator/odom`` stamped t_k
(the navigator publishes its state for t_{k+1} after step k); ``/world/contacts`` gives the
contact flags of every step (bit 1 an obstacle, bit 2 another follower), and the obstacle
markers of ``/world/markers`` stamped t_k the obstacles for the clearance at t_k. The virtual
cylinders of ``robot_<i>/cylinders`` (in the robot's base_link) are placed in the world with
that robot's odometry of the same stamp.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from formation_control.wire import contacts as wire_contacts
from sim_world.contact import obstacle_clearance
from sim_world.metrics import CONTACT_OBSTACLE, CONTACT_PAIR, MetricsAccumulator
from sim_world.params import WorldParams
from sim_world.scenario import formation_slots


def _stamp(msg) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def _robot(topic: str) -> int:
    """i of /robot_<i>/..."""
    return int(topic.split("/")[1].split("_")[1])


def read_trial(bag: Path) -> dict:
    """Positions per stamp:
    ``{"followers": {stamp: {i: (x, y)}}, "navigator": {stamp: (x, y)}, "contacts": [...]}``,
    the followers' headings ``{stamp: {i: yaw}}``, the obstacles, the virtual cylinders
    ``[(stamp, i, x, y, r)]`` in base_link, the stamps each follower commanded, the /clock
    stamps, the simulator's published counts, plus message counts per topic."""
    if not Path(bag).exists():
        raise FileNotFoundError(f"no bag at {bag}")
    if not (Path(bag) / "metadata.yaml").exists():
        if not any(Path(bag).glob("*.mcap")):
            raise ValueError(f"{bag} is not a rosbag2 directory (no metadata.yaml, no .mcap file)")
        raise ValueError(
            f"{bag} has no metadata.yaml (its recorder did not close it): "
            f"formation-control bag-repair {bag} recovers it"
        )
    followers: dict[int, dict[int, tuple]] = defaultdict(dict)
    yaw: dict[int, dict[int, float]] = defaultdict(dict)
    cylinders: list[tuple] = []
    commanded: dict[int, set[int]] = defaultdict(set)  # robot -> stamps of its cmd_accel
    clock: list[int] = []  # the simulator's steps
    published: dict[str, int] = {}  # the simulator's count per topic, its latest report
    navigator: dict[int, tuple] = {}
    obstacles: dict[int, list[tuple]] = {}  # stamp -> [(x, y, radius)] of the present obstacles
    contacts: list[list[int]] = []
    counts: dict[str, int] = defaultdict(int)
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages():
            counts[conn.topic] += 1
            if conn.topic.endswith(("/odom", "/cylinders", "/cmd_accel")) or conn.topic in (
                "/world/contacts",
                "/world/markers",
                "/clock",
                "/sim_world/published",
            ):
                msg = reader.deserialize(raw, conn.msgtype)
                if conn.topic == "/sim_world/published":
                    counts_now = {kv.key: int(kv.value) for kv in msg.status[0].values}
                    if sum(counts_now.values()) >= sum(published.values()):
                        published = counts_now
                elif conn.topic == "/clock":
                    clock.append(int(msg.clock.sec) * 1_000_000_000 + int(msg.clock.nanosec))
                elif conn.topic.endswith("/cmd_accel"):
                    commanded[_robot(conn.topic)].add(_stamp(msg))
                elif conn.topic.endswith("/cylinders"):
                    cylinders += [
                        (_stamp(mk), _robot(conn.topic), mk.pose.position.x, mk.pose.position.y)
                        + (mk.scale.x / 2,)
                        for mk in msg.markers
                        if mk.action == 0  # ADD: that side is avoiding
                    ]
                elif conn.topic == "/world/markers":
                    present = [
                        mk for mk in msg.markers if mk.ns == "obstacles" and mk.action == 0
                    ]  # 0 = ADD
                    if msg.markers:
                        obstacles[_stamp(msg.markers[0])] = [
                            (mk.pose.position.x, mk.pose.position.y, mk.scale.x / 2)
                            for mk in present
                        ]
                elif conn.topic == "/navigator/odom":
                    navigator[_stamp(msg)] = (msg.pose.pose.position.x, msg.pose.pose.position.y)
                elif conn.topic == "/world/contacts":  # UInt8MultiArray in bags before 0.2
                    old = conn.msgtype == "std_msgs/msg/UInt8MultiArray"
                    contacts.append(list(msg.data) if old else wire_contacts.decode(msg).tolist())
                else:
                    i, q = _robot(conn.topic), msg.pose.pose.orientation
                    followers[_stamp(msg)][i] = (
                        msg.pose.pose.position.x,
                        msg.pose.pose.position.y,
                    )
                    yaw[_stamp(msg)][i] = 2.0 * np.arctan2(q.z, q.w)  # planar: about z only
    return {
        "followers": dict(followers),
        "yaw": dict(yaw),
        "cylinders": cylinders,
        "commanded": dict(commanded),
        "clock": clock,
        "published": published,
        "navigator": navigator,
        "obstacles": obstacles,
        "contacts": contacts,
        "counts": dict(counts),
    }


def n_followers(trial: dict) -> int:
    """Followers of a trial: one more than the highest robot index with odometry."""
    robots = [i for per in trial["followers"].values() for i in per]
    if not robots:
        raise ValueError("no follower odometry in the bag (did the trial start?)")
    return 1 + max(robots)


def trial_arrays(trial: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Matched steps: followers (K, F, 2), navigator (K, 2), and all contact flags (T, F)
    (bit 1 an obstacle, bit 2 another follower)."""
    n = n_followers(trial)
    stamps = sorted(
        t for t, per in trial["followers"].items() if t in trial["navigator"] and len(per) == n
    )
    fol = np.array([[trial["followers"][t][i] for i in range(n)] for t in stamps]).reshape(
        -1, n, 2
    )
    nav = np.array([trial["navigator"][t] for t in stamps]).reshape(-1, 2)
    return fol, nav, np.array(trial["contacts"], dtype=np.uint8).reshape(-1, n)


def lost_messages(trial: dict) -> dict[str, int]:
    """Per topic the simulator published on: published - recorded, from its last report on
    /sim_world/published in the bag (what it had sent by then; {} for a bag without that
    topic). Messages it sent after that report and the bag holds (at most the last step's)
    are not held against it: the floor is 0. What a killed recorder lost after its last flush
    took the last report with it, so it does not show here."""
    return {
        topic: max(0, sent - trial["counts"].get(topic, 0))
        for topic, sent in trial["published"].items()
    }


def command_gaps(trial: dict) -> dict[str, list[list[int]]]:
    """Per follower with any: the runs of simulator steps ``[first, last]`` (from /clock)
    whose stamp none of its cmd_accel carries: the steps it was down or late."""
    out = {}
    for i in range(n_followers(trial)):
        got = trial["commanded"].get(i, set())
        missed = [k for k, t in enumerate(trial["clock"]) if t not in got]
        runs: list[list[int]] = []
        for k in missed:
            if runs and runs[-1][1] == k - 1:
                runs[-1][1] = k
            else:
                runs.append([k, k])
        if runs:
            out[f"robot_{i}"] = runs
    return out


def trial_cylinders(trial: dict) -> np.ndarray:
    """The virtual cylinders in the world frame, (N, 4): x, y, radius [m] and the robot index,
    each placed with its robot's odometry of the same stamp (those without one left out)."""
    out = []
    for t, i, x, y, r in trial["cylinders"]:
        if i in trial["yaw"].get(t, {}):
            px, py = trial["followers"][t][i]
            c, s = np.cos(trial["yaw"][t][i]), np.sin(trial["yaw"][t][i])
            out.append((px + c * x - s * y, py + s * x + c * y, r, i))
    return np.array(out, dtype=float).reshape(-1, 4)


def trial_clearances(trial: dict, body_radius_m: float) -> np.ndarray:
    """Clearance of every follower at every stamp with both odometry of all followers and the
    obstacles: (K, F)."""
    n = n_followers(trial)
    out = []
    for t in sorted(trial["obstacles"]):
        per = trial["followers"].get(t, {})
        if len(per) != n:
            continue
        obs = np.array(trial["obstacles"][t], dtype=float).reshape(1, -1, 3)
        pos = np.array([per[i] for i in range(n)], dtype=float)[None]
        out.append(obstacle_clearance(pos, obs[..., :2], obs[..., 2], body_radius_m)[0])
    return np.array(out).reshape(-1, n)


def report(bag: Path, params: WorldParams | None = None) -> tuple[dict[str, float], dict]:
    """The paper's metrics of one recorded trial, and the trial's data."""
    trial = read_trial(bag)
    fol, nav, contacts = trial_arrays(trial)
    if len(fol) == 0 or len(contacts) == 0:
        raise ValueError(f"{bag}: no matched follower/navigator odometry or contacts in the bag")
    n = fol.shape[1]
    params = params or WorldParams(n_followers=n, slot_angles_deg=())
    e = fol - nav[:, None, :] - formation_slots(params)[None]
    acc = MetricsAccumulator(1, n)
    for k in range(len(e)):
        acc.add_tracking(np.linalg.norm(e[k], axis=-1)[None])
    for c in contacts:
        acc.add_contacts((c & CONTACT_OBSTACLE)[None] > 0, (c & CONTACT_PAIR)[None] > 0)
    for clearance in trial_clearances(trial, params.body_radius_m):
        acc.add_clearance(clearance[None])
    return acc.result(), trial
