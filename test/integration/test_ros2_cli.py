"""The ROS user's path, with the real ROS 2 command line (../shared/ros2-cli, installed into
the venv by ``make test``): ``colcon build`` into a temporary workspace, then, from its
``install/setup.bash``, ``ros2 run``, ``ros2 param describe`` and ``ros2 launch``, stopped
as a terminal stops them (SIGINT to the process group)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import fields
from pathlib import Path

import pytest

from formation_control.nodes.params import ControllerNodeParams, SimNodeParams
from sim_world.params import param_specs

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
ENV_SH = BIN / "ros2-env.sh"
TWIST = "geometry_msgs/msg/Twist"

pytestmark = pytest.mark.skipif(
    not (BIN / "ros2").exists() or not ENV_SH.exists(),
    reason="the real ros2 command line is not in this venv: `make test` installs it from "
    "../shared/ros2-cli where this machine has that folder",
)


def env_for(tmp: Path) -> dict[str, str]:
    """The test session's DDS domain (conftest.py); this test's own logs and temporary files
    (launch_ros leaves a params file in the temp folder per node)."""
    for sub in ("ros", "tmp"):
        (tmp / sub).mkdir(exist_ok=True)
    return {
        **os.environ,
        "ROS_LOG_DIR": str(tmp / "ros" / "log"),
        "ROS_HOME": str(tmp / "ros"),
        "TMPDIR": str(tmp / "tmp"),
    }


def sourced(workspace: Path, command: str) -> list[str]:
    """``command`` in a shell that sourced the workspace, as a user's terminal would."""
    setup = workspace / "install" / "setup.bash"
    return ["bash", "-c", f"set +u; source {ENV_SH}; source {setup}; exec {command}"]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    ws = tmp_path_factory.mktemp("ws")
    shutil.copytree(
        ROOT,
        ws / "src" / "formation_control",
        ignore=shutil.ignore_patterns(
            ".venv", ".git", "runs", "build", "install", "log", "*.egg-info", "__pycache__"
        ),
    )
    done = subprocess.run(
        ["bash", "-c", f"source {ENV_SH}; colcon build --base-paths src"],
        cwd=ws,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return ws


def start(cmd: list[str], cwd: Path, env: dict, log: Path) -> subprocess.Popen:
    """In a session of its own with SIGINT at its default: the process group a terminal makes
    (a plain background job would start with SIGINT ignored)."""
    return subprocess.Popen(
        ["env", "--default-signal=INT", *cmd],
        cwd=cwd,
        env=env,
        stdout=log.open("w"),
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )


def wait_for(log: Path, text: str, proc: subprocess.Popen, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while text not in log.read_text(errors="replace"):
        assert proc.poll() is None, f"exited {proc.returncode} before '{text}':\n{log.read_text()}"
        assert time.monotonic() < deadline, f"no '{text}' in {timeout_s} s:\n{log.read_text()}"
        time.sleep(0.2)


def ctrl_c(proc: subprocess.Popen, timeout_s: float = 30.0) -> int:
    """SIGINT to the whole process group, as Ctrl-C in a terminal; the exit code."""
    os.killpg(proc.pid, signal.SIGINT)
    return proc.wait(timeout=timeout_s)


def group_alive(pgid: int) -> list[str]:
    """Command lines of the processes still in this process group."""
    alive = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes()
        except (FileNotFoundError, ProcessLookupError):
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(cmdline.replace(b"\0", b" ").decode(errors="replace"))
    return alive


def test_ros2_run_follower_publishes_zero_commands_and_describes_params(workspace, tmp_path):
    env = env_for(tmp_path)
    log = tmp_path / "run.log"
    node = start(
        sourced(workspace, "ros2 run formation_control follower_controller"), tmp_path, env, log
    )
    try:
        wait_for(log, "stopping: scan (none yet)", node, 60)
        echo = subprocess.run(
            sourced(workspace, "ros2 topic echo --once --no-daemon /cmd_vel " + TWIST),
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert echo.returncode == 0, echo.stdout + echo.stderr
        assert "linear:\n  x: 0.0" in echo.stdout, echo.stdout
        describe = subprocess.run(
            sourced(
                workspace,
                "ros2 param describe --no-daemon --spin-time 3 /follower_controller "
                "scan_max_age_s controller",
            ),
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        out = describe.stdout
        assert describe.returncode == 0, out + describe.stderr
        specs = {f.name: f.metadata["spec"] for f in fields(ControllerNodeParams)}
        timeout, controller = specs["scan_max_age_s"], specs["controller"]
        assert f"Description: {timeout.description}" in out, out
        assert f"Min value: {timeout.min}" in out and f"Max value: {timeout.max}" in out, out
        assert f"Description: {controller.description}" in out, out

        def ros2(command: str, timeout_s: float = 60) -> subprocess.CompletedProcess:
            return subprocess.run(
                sourced(workspace, f"timeout -s INT {timeout_s} ros2 {command}"),
                env=env,
                capture_output=True,
                text=True,
            )

        node_param = "param set --no-daemon --spin-time 3 /follower_controller"
        # a hold shorter than the time stopped already: the zero commands end at once ...
        assert "Set parameter successful" in ros2(f"{node_param} stop_hold_s 0.5").stdout
        assert ros2(f"topic echo --once --no-daemon /cmd_vel {TWIST}", 5).returncode == 124
        # ... and come back with no hold
        assert "Set parameter successful" in ros2(f"{node_param} stop_hold_s 0.0").stdout
        assert ros2(f"topic echo --once --no-daemon /cmd_vel {TWIST}").returncode == 0
        refused = ros2(f"{node_param} robot_index 2")
        assert "read-only" in refused.stdout + refused.stderr, refused
        refused = ros2(f"{node_param} scan_max_age_s 100.0")
        assert "Set parameter successful" not in refused.stdout, refused
    finally:
        code = ctrl_c(node)
    text = log.read_text()
    assert code == 0 and "Traceback" not in text, text
    assert "ddpg-stream" in text  # the default controller, its model found in the install


@pytest.mark.parametrize(
    ("node", "params"),
    [("follower_controller", ControllerNodeParams), ("sim_world", SimNodeParams)],
)
def test_ros2_run_help_describes_the_node_and_starts_nothing(workspace, tmp_path, node, params):
    done = subprocess.run(
        sourced(workspace, f"ros2 run formation_control {node} --help"),
        env=env_for(tmp_path),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.startswith(f"usage: ros2 run formation_control {node}"), done.stdout
    for name, (default, s) in param_specs(params).items():
        assert f"\n  {name} = {default!r}" in done.stdout and s.description in done.stdout


def test_ros2_launch_runs_its_steps_and_records_a_bag(workspace, tmp_path):
    env = env_for(tmp_path)
    bag = tmp_path / "bag"
    log = tmp_path / "launch.log"
    cmd = "ros2 launch formation_control formation.launch.py followers:=2 steps:=100"
    cmd += f" bag_path:={bag}"
    proc = start(sourced(workspace, cmd), tmp_path, env, log)
    code = proc.wait(timeout=180)
    text = log.read_text()
    assert code == 0 and "Traceback" not in text, text
    assert not group_alive(proc.pid)
    report = subprocess.run(
        [str(BIN / "formation-control"), "bag-report", str(bag)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert report.returncode == 0, report.stderr
    counts = json.loads(report.stdout)["messages"]
    lost = json.loads(report.stdout)["lost"]  # nothing the simulator published was lost
    assert lost and not any(lost.values()), lost
    for i in range(2):  # the simulator's 100 steps, every one recorded
        for topic in ("scan", "odom", "cmd_accel", "cmd_vel", "relative_agents"):
            assert counts[f"/robot_{i}/{topic}"] == 100, counts
        # sent when they change (test_ros_trial.py counts them exactly)
        assert 1 <= counts[f"/robot_{i}/cylinders"] <= 100, counts
    for topic in ("/clock", "/navigator/odom", "/navigator/antenna", "/world/contacts"):
        assert counts[topic] == 100, counts


def test_ctrl_c_stops_a_launched_trial_quietly(workspace, tmp_path):
    env = env_for(tmp_path)
    bag = tmp_path / "bag"
    log = tmp_path / "launch.log"
    cmd = f"ros2 launch formation_control formation.launch.py followers:=2 bag_path:={bag}"
    proc = start(sourced(workspace, cmd), tmp_path, env, log)
    try:
        wait_for(log, "step 100 done", proc, 120)
    finally:
        code = ctrl_c(proc)
    text = log.read_text()
    assert code == 0, text
    assert "Traceback" not in text and "exit code" not in text, text  # every node ended with 0
    assert not group_alive(proc.pid)
    assert json.loads((bag / "counts.json").read_text())["written"] > 0


def test_a_node_that_fails_ends_the_launch_with_its_reason(workspace, tmp_path):
    log = tmp_path / "launch.log"
    cmd = "ros2 launch formation_control formation.launch.py followers:=2 record:=false"
    proc = start(
        sourced(workspace, f"{cmd} model_dir:=/nonexistent"), tmp_path, env_for(tmp_path), log
    )
    code = proc.wait(timeout=120)
    text = log.read_text()
    assert code == 1, text
    assert "follower_controller: error: no policy config at /nonexistent" in text, text
    assert "follower_controller exited with code 2" in text and "Traceback" not in text, text
    assert not group_alive(proc.pid)


def until_found(workspace: Path, env: dict, command: str) -> subprocess.CompletedProcess:
    """A ros2 command on one node, again while it says the node is not found (up to 5 times):
    discovery within --spin-time is not guaranteed on a loaded machine."""
    for _ in range(5):
        done = subprocess.run(
            sourced(workspace, command), env=env, capture_output=True, text=True, timeout=60
        )
        if not any(
            t in done.stdout + done.stderr for t in ("Unable to find node", "Node not found")
        ):
            break
    return done


def test_robot_launch_runs_one_controller_on_the_robots_topics(workspace, tmp_path):
    env = env_for(tmp_path)
    log = tmp_path / "launch.log"
    cmd = (
        "ros2 launch formation_control robot.launch.py namespace:=tb3 robot_index:=1 "
        "scan_topic:=/tb3/base_scan odom_topic:=/wheel_odom cmd_vel_topic:=/mux/cmd_vel "
        "relative_topic:=/uwb/neighbours bearings_topic:=/radio/bearings "
        "scan_frame_x_m:=0.2 scan_frame_yaw_deg:=180.0"  # the arguments win over the files
    )
    proc = start(sourced(workspace, cmd), tmp_path, env, log)
    try:
        wait_for(log, "stopping: scan (none yet)", proc, 60)  # the turtlebot3.yaml hold is 0.5 s
        info = until_found(
            workspace, env, "ros2 node info --no-daemon --spin-time 3 /tb3/follower_controller"
        )
        out = info.stdout
        assert "/tb3/base_scan: sensor_msgs/msg/LaserScan" in out, out + info.stderr
        assert "/wheel_odom: nav_msgs/msg/Odometry" in out, out
        assert "/mux/cmd_vel: geometry_msgs/msg/Twist" in out, out
        assert "/uwb/neighbours: sensor_msgs/msg/PointCloud2" in out, out
        assert "/radio/bearings: sensor_msgs/msg/PointCloud2" in out, out
        assert "/tb3/cmd_accel" in out, out
        for name, said in (("scan_frame_x_m", "0.2"), ("scan_frame_yaw_deg", "180.0")):
            got = until_found(
                workspace,
                env,
                f"ros2 param get --no-daemon --spin-time 3 /tb3/follower_controller {name}",
            )
            assert got.stdout.strip() == f"Double value is: {said}", got.stdout + got.stderr
    finally:
        code = ctrl_c(proc)
    text = log.read_text()
    assert code == 0 and "Traceback" not in text, text
    assert "robot 1: ddpg-stream" in text and "timer" in text, text


def test_robot_launch_keeps_the_params_files_values_for_arguments_not_given(workspace, tmp_path):
    """A copy of turtlebot3.yaml with another controller and sync: the launch passes only the
    node parameters given, so the file's values reach the node."""
    mine = tmp_path / "my_robot.yaml"
    text = (ROOT / "params" / "turtlebot3.yaml").read_text()
    text = text.replace("controller: ddpg-stream", "controller: stream-controller")
    mine.write_text(text.replace("sync: timer", "sync: scan"))
    log = tmp_path / "launch.log"
    cmd = f"ros2 launch formation_control robot.launch.py params_file:={mine}"
    proc = start(sourced(workspace, cmd), tmp_path, env_for(tmp_path), log)
    try:
        wait_for(log, "robot 0: stream-controller, slot 0.0 deg, scan", proc, 60)
    finally:
        code = ctrl_c(proc)
    assert code == 0 and "Traceback" not in log.read_text(), log.read_text()


def test_a_long_lockstep_trial_started_node_by_node_loses_nothing(workspace, tmp_path):
    """3000 steps under ros2 launch (which starts the nodes one by one): every message the
    simulator published, by its own count on /sim_world/published, is in the bag."""
    bag = tmp_path / "bag"
    cmd = "ros2 launch formation_control formation.launch.py followers:=2 steps:=3000"
    proc = start(
        sourced(workspace, f"{cmd} bag_path:={bag}"), tmp_path, env_for(tmp_path), tmp_path / "log"
    )
    assert proc.wait(timeout=600) == 0, (tmp_path / "log").read_text()
    report = subprocess.run(
        [str(BIN / "formation-control"), "bag-report", str(bag)], capture_output=True, text=True
    )
    out = json.loads(report.stdout)
    assert out["messages"]["/robot_1/scan"] == out["messages"]["/clock"] == 3000
    assert len(out["lost"]) == 3 * 2 + 4 and not any(out["lost"].values()), out["lost"]
