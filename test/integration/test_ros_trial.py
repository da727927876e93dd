"""The real multi-process ROS trial (short): bag contents, counts, metrics, and parity with the
offline simulator on the same world seed."""

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from formation_control.bag_report import lost_messages, report, trial_arrays
from formation_control.demo import run_trial
from formation_control.methods import controller_factory
from formation_control.rollout import run_episodes
from formation_control.rviz_config import frames as frames_broadcast
from sim_world.metrics import METRIC_KEYS
from sim_world.params import WorldParams

STEPS, FOLLOWERS, SEED = 60, 4, 3


@pytest.fixture(
    scope="module",
    params=[
        ("stream-controller", "accel"),
        ("ddpg-stream", "accel"),
        ("stream-controller", "vel"),
    ],
    ids=lambda p: "-".join(p),
)
def trial(request, tmp_path_factory):
    """A trial per (controller, command interface the simulator reads)."""
    os.environ["ROS_DOMAIN_ID"] = str(120 + os.getpid() % 100)
    out = tmp_path_factory.mktemp("trial")
    controller, interface = request.param
    bag, _ = run_trial(
        FOLLOWERS, STEPS, SEED, out, controller, timeout_s=300, command_interface=interface
    )
    return controller, bag, report(bag)


def sim_log(bag: Path) -> str:
    return (bag.parent / "logs" / "sim_world.log").read_text()


def test_bag_has_every_topic_with_consistent_counts(trial):
    _, bag, (metrics, data) = trial
    done = [line for line in sim_log(bag).splitlines() if "done:" in line]
    # a lockstep deadline stepped a follower without its command: say so, not only the counts
    assert done and f"done: {STEPS} steps, 0 missed deadlines" in done[0], sim_log(bag)[-3000:]
    assert "[FATAL]" not in sim_log(bag) and "[ERROR]" not in sim_log(bag), sim_log(bag)[-3000:]
    counts = data["counts"]
    for i in range(FOLLOWERS):
        # the simulator publishes sensors for steps 0..T-1; every one is answered by a command
        assert counts[f"/robot_{i}/odom"] == STEPS
        assert counts[f"/robot_{i}/scan"] == STEPS
        assert counts[f"/robot_{i}/relative_agents"] == STEPS
        assert counts[f"/robot_{i}/cmd_accel"] >= STEPS
        assert counts[f"/robot_{i}/cmd_vel"] >= STEPS
    steps = sorted(data["followers"])  # the stamps of steps 0..T-1
    for i in range(FOLLOWERS):
        # the recorder subscribes: cylinders at the first step, while avoiding and at the step
        # that clears them; a repeat of 'both sides clear' is not sent
        avoiding = {s for s, j, *_ in data["cylinders"] if j == i}
        sent = sum(
            k == 0 or s in avoiding or steps[k - 1] in avoiding for k, s in enumerate(steps)
        )
        assert counts[f"/robot_{i}/cylinders"] == sent
    assert counts["/world/contacts"] == STEPS
    assert counts["/navigator/antenna"] == STEPS
    assert counts["/navigator/odom"] == STEPS
    lost = lost_messages(data)  # against the simulator's own counts
    assert len(lost) == 3 * FOLLOWERS + 4 and not any(lost.values()), lost  # every sim topic
    written = json.loads((bag / "counts.json").read_text())
    assert written["received"] == written["written"] == sum(counts.values())
    assert set(metrics) == set(METRIC_KEYS) and all(np.isfinite(v) for v in metrics.values())
    assert (
        metrics["obstacle_contact_pct"] + metrics["pair_contact_pct"]
        >= metrics["collision_rate_pct"] - 1e-9
    )


def test_ros_trial_matches_offline_simulator(trial):
    """Same world seed, same controller: the ROS trajectories equal the offline ones.

    Tolerance 1e-4 m: the offline controller reads float64 ranges, the node reads LaserScan's
    float32 ranges (relative error 6e-8) and quaternion headings; those roundings move the
    fitted cylinders by ~1e-7 m and the trajectories by far less than a millimetre. The
    policy sees the same float32 observation either way (one ONNX model, one Observer).
    Driven by cmd_vel the simulator recovers the accelerations as (v_cmd - v) / dt from the
    controller's integrated (float64) velocities, exact up to float rounding.
    """
    controller, bag, (_, data) = trial
    assert "0 missed deadlines" in sim_log(bag), sim_log(bag)[-3000:]
    fol, nav, contacts = trial_arrays(data)
    params = WorldParams(n_followers=FOLLOWERS, slot_angles_deg=())
    _, rec = run_episodes(
        params, controller_factory(controller, params), [SEED], STEPS, record_world=0
    )
    offline = rec.arrays()
    # bag step k (k = 1..T-1, matched follower/navigator stamps) <-> offline state after k steps
    k = len(fol)
    assert k == STEPS - 1
    assert np.max(np.abs(fol - offline["followers_m"][1 : k + 1])) < 1e-4
    assert np.max(np.abs(nav - offline["navigator_m"][1 : k + 1])) < 1e-9
    assert np.array_equal(contacts != 0, offline["contact"])


def transforms(bag: Path) -> dict[str, list]:
    """topic -> [(stamp [ns], parent, child, x, y)] of every transform in /tf and /tf_static."""
    out = {"/tf": [], "/tf_static": []}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic in out]
        for conn, _, raw in reader.messages(connections=conns):
            for tf in reader.deserialize(raw, conn.msgtype).transforms:
                t = tf.header.stamp.sec * 10**9 + tf.header.stamp.nanosec
                xy = (tf.transform.translation.x, tf.transform.translation.y)
                out[conn.topic].append((t, tf.header.frame_id, tf.child_frame_id, *xy))
    return out


def test_tf_places_every_robot_and_the_navigator(trial):
    """REP 105 frames for RViz: map -> robot_<i>/odom (static), robot_<i>/odom ->
    robot_<i>/base_link and map -> navigator every step, at the poses the odometry gives."""
    pytest.importorskip("tf2_msgs", reason="tf2_msgs not built (make's interfaces step)")
    _, bag, (_, data) = trial
    tf = transforms(bag)
    static = {(p, c) for _, p, c, *_ in tf["/tf_static"]}
    assert static == {("map", f"robot_{i}/odom") for i in range(FOLLOWERS)}
    moving = {}
    for t, parent, child, x, y in tf["/tf"]:
        moving.setdefault((parent, child), {})[t] = (x, y)
    pairs = {(f"robot_{i}/odom", f"robot_{i}/base_link") for i in range(FOLLOWERS)}
    assert set(moving) == pairs | {("map", "navigator")}
    frames = {f for pair in static | set(moving) for f in pair}
    assert frames == set(frames_broadcast(FOLLOWERS))  # what rviz/formation.rviz shows
    # /tf is not waited for (display only): the first steps may come before it matched
    assert all(len(v) >= STEPS - 5 for v in moving.values())
    for t, (x, y) in moving[("robot_0/odom", "robot_0/base_link")].items():
        assert (x, y) == data["followers"][t][0]
    for t, (x, y) in moving[("map", "navigator")].items():
        if t in data["navigator"]:
            assert (x, y) == data["navigator"][t]


def test_realtime_trial_is_paced_by_the_wall_clock(tmp_path):
    """Real-time mode steps every dt of wall time whatever the controllers do: every sensor
    message is there, the controllers answer (nearly) every step, and the run takes at least
    the trial's simulated duration (lockstep runs this trial several times faster)."""
    os.environ["ROS_DOMAIN_ID"] = str(120 + os.getpid() % 100)
    steps = 30
    bag, _ = run_trial(
        FOLLOWERS, steps, SEED, tmp_path, "stream-controller", timeout_s=300, mode="realtime"
    )
    metrics, data = report(bag)
    counts = data["counts"]
    for i in range(FOLLOWERS):
        assert counts[f"/robot_{i}/scan"] == counts[f"/robot_{i}/odom"] == steps
        assert counts[f"/robot_{i}/cmd_accel"] >= steps - 3
    assert all(np.isfinite(v) for v in metrics.values())
    log = (tmp_path / "logs" / "sim_world.log").read_text()
    start = float(re.search(r"\[(\d+\.\d+)\] \[sim_world\]: all nodes matched", log).group(1))
    done = float(re.search(r"\[(\d+\.\d+)\] \[sim_world\]: done", log).group(1))
    dt_s = WorldParams().dt_s
    assert done - start >= 0.95 * (steps - 1) * dt_s


def test_the_params_files_are_the_trials_one_source(tmp_path):
    """A value edited in params/world.yaml reaches the navigator node as well as the simulator
    (the navigator once read only navigator.yaml: nav_* edited for the world did nothing)."""
    import shutil

    import yaml

    from formation_control.resources import params_dir

    os.environ["ROS_DOMAIN_ID"] = str(120 + os.getpid() % 100)
    params = tmp_path / "params"
    shutil.copytree(params_dir(), params)
    world = yaml.safe_load((params / "world.yaml").read_text())
    world["/**"]["ros__parameters"].update(nav_v_max_mps=0.2, noise_scale=0.0)
    (params / "world.yaml").write_text(yaml.safe_dump(world))
    bag, _ = run_trial(
        FOLLOWERS,
        80,
        SEED,
        tmp_path / "out",
        "stream-controller",
        timeout_s=300,
        params_dir=params,
    )
    fol, nav, _ = trial_arrays(report(bag)[1])
    dt = WorldParams().dt_s
    nav_speed = np.linalg.norm(np.diff(nav, axis=0), axis=-1) / dt
    assert 0.19 < nav_speed.max() <= 0.2 + 1e-6  # the default would reach 0.35 m/s by step 35
    fol_speed = np.linalg.norm(np.diff(fol, axis=0), axis=-1) / dt
    # and the simulator's: no process noise (at the paper's, steps of 1-3 m/s show up)
    assert fol_speed.max() <= 0.25
