"""``formation-control demo``: the distributed ROS trial, one process per node, here.

Starts the recorder, the navigator, one follower_controller per robot (namespace robot_<i>)
and the simulator in lockstep; waits for the simulator to finish its steps, restarting a
follower that dies (up to ``max_restarts`` in all; the others, and the simulator, are
required); stops everything with SIGINT (the recorder closes its bag); then computes the
metrics from the bag. Ctrl-C stops the trial the same way (the bag is closed) and raises
KeyboardInterrupt.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml
from tqdm import tqdm

from formation_control import resources
from formation_control.profiles import NOISE_PROFILES


def node_cmd(node: str, *ros_args: str) -> list[str]:
    return [sys.executable, "-m", "formation_control.nodes.entry", node, "--ros-args", *ros_args]


def run_trial(
    followers: int,
    steps: int,
    seed: int,
    out: Path,
    controller: str,
    timeout_s: float,
    command_interface: str = "accel",
    mode: str = "lockstep",
    noise: str | None = None,
    params_dir: Path | None = None,
    max_restarts: int = 3,
) -> tuple[Path, list[dict]]:
    """Run the trial; returns the bag path and the followers restarted (node, exit code, and
    ``at_s``: wall-clock seconds since the nodes were started, not simulated time). Raises
    RuntimeError with a one-line reason.
    ``command_interface``: the simulator drives the robots from 'accel' (cmd_accel) or 'vel'
    (cmd_vel);
    ``mode``: the simulator's 'lockstep' or 'realtime' (10 Hz wall clock); ``noise``: a named
    noise profile (``profiles.NOISE_PROFILES``) for the simulator, or its parameters' own;
    ``params_dir``: the parameter files (default: the package's ``params/``): every node reads
    ``world.yaml``, its own file, then the trial's values (``out/params/<node>.yaml``)."""
    out.mkdir(parents=True, exist_ok=True)
    bag = out / "bag"
    if bag.exists():
        raise RuntimeError(f"{bag} already exists: choose another --out")
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    slots = [360.0 * i / followers for i in range(followers)]
    world = {"n_followers": followers, "slot_angles_deg": slots}  # the world's and every table
    if noise is not None:
        scale, lidar_m = NOISE_PROFILES[noise]
        world.update(noise_scale=float(scale), lidar_noise_std_m=float(lidar_m))
    params = Path(params_dir) if params_dir is not None else resources.params_dir()
    overrides = out / "params"
    overrides.mkdir(exist_ok=True)

    def ros_args(node: str, node_yaml: str, values: dict) -> list[str]:
        """world.yaml, the node's file, then this trial's values keyed by the node's full name
        (as launch_ros passes a dict): a node-specific key outranks ``-p`` (which is ``/**``)."""
        path = overrides / f"{node.strip('/').replace('/', '_')}.yaml"
        path.write_text(yaml.safe_dump({node: {"ros__parameters": values}}))
        files = (params / "world.yaml", params / node_yaml, path)
        return [arg for f in files for arg in ("--params-file", str(f))]

    procs: dict[str, subprocess.Popen] = {}
    cmds: dict[str, list[str]] = {}
    restarts: list[dict] = []

    def start(name: str, cmd: list[str]) -> None:
        cmds[name] = cmd
        procs[name] = subprocess.Popen(
            cmd, env=env, stdout=open(logs / f"{name}.log", "a"), stderr=subprocess.STDOUT
        )

    try:
        recorder = {"bag_path": str(bag), "n_followers": followers, "use_sim_time": True}
        start(
            "trial_recorder",
            node_cmd(
                "trial_recorder",
                *ros_args("/trial_recorder", "trial_recorder.yaml", recorder),
            ),
        )
        navigator = {**world, "world_seed": seed}
        start(
            "navigator",
            node_cmd("navigator", *ros_args("/navigator", "navigator.yaml", navigator)),
        )
        for i in range(followers):
            follower = {
                "robot_index": i,
                "slot_angles_deg": slots,
                "controller": controller,
                # lockstep's watchdog runs on the simulator's time; in real time a follower
                # stamps its commands as its scans and needs no /clock (one callback less)
                "use_sim_time": mode == "lockstep",
                "sync": "lockstep" if mode == "lockstep" else "scan",
            }
            start(
                f"robot_{i}",
                node_cmd(
                    "follower_controller",
                    "-r",
                    f"__ns:=/robot_{i}",
                    *ros_args(
                        f"/robot_{i}/follower_controller", "follower_controller.yaml", follower
                    ),
                ),
            )
        sim_world = {
            **world,
            "world_seed": seed,
            "steps": steps,
            "min_scan_subscribers": 2,
            "wait_for_recorder": True,
            "command_interface": command_interface,
            "mode": mode,
        }
        start(
            "sim_world",
            node_cmd("sim_world", *ros_args("/sim_world", "sim_world.yaml", sim_world)),
        )
        sim = procs["sim_world"]
        t0 = time.monotonic()
        with tqdm(total=steps, desc="ROS trial", unit="step", disable=None) as bar:
            while sim.poll() is None:
                for name, p in list(procs.items()):
                    if p.poll() is None or name == "sim_world":
                        continue
                    if not name.startswith("robot_") or len(restarts) >= max_restarts:
                        raise RuntimeError(
                            f"node {name} exited with code {p.returncode} (see {logs / name}.log)"
                        )
                    t = time.monotonic() - t0
                    restarts.append({"node": name, "exit_code": p.returncode, "at_s": round(t, 2)})
                    bar.write(f"{name} exited with code {p.returncode}: restarting it")
                    start(name, cmds[name])
                if time.monotonic() - t0 > timeout_s:
                    raise RuntimeError(
                        f"trial did not finish within {timeout_s:.0f} s (see {logs})"
                    )
                bar.n = min(steps, _steps_logged(logs / "sim_world.log"))
                bar.refresh()
                time.sleep(0.2)
            bar.n = steps
        if sim.returncode != 0:
            raise RuntimeError(
                f"sim_world exited with code {sim.returncode} (see {logs / 'sim_world.log'})"
            )
    finally:
        interrupt = signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C waits too
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for name, p in procs.items():
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
        signal.signal(signal.SIGINT, interrupt)
    return bag, restarts


def _steps_logged(log: Path) -> int:
    """The last 'step N' the simulator logged (it logs every 100 steps)."""
    found = re.findall(r"step (\d+) done", log.read_text(errors="replace")) if log.exists() else []
    return int(found[-1]) if found else 0
