"""ROS node figures: controller compute per step, scan -> cmd latency through DDS between
processes, lockstep steps/s of the whole trial for 4 and 8 followers, RSS per node process;
then real-time trials of 4, 8 and 16 followers (one process each): the simulator's achieved
rate, the share of commands later than one period, CPU % and RSS per node and in all.

Targets: compute p99 <= 1 ms and scan -> cmd p99 <= 5 ms (issue 5); in the real-time trial with
16 followers at 10 Hz, at most 1 % of commands later than one period, and controller node RSS
<= 150 MB (issue 15). "Steps no command stamped": the share of (follower, step) whose step
stamp no recorded command of that follower carries (each ``sync: scan`` command carries its
scan's stamp). Run alone: the figures are for this machine with nothing else running.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from formation_control.demo import run_trial
from formation_control.formation import FormationSetup
from formation_control.methods import METHODS, controller_factory
from sim_world.params import WorldParams, param_specs
from sim_world.world import World


def compute_times_s(controller: str, steps: int, backend: str, gap_s: float = 0.0) -> np.ndarray:
    """The core step of one follower_controller (W = F = 1) on measurements of a real rollout.
    ``gap_s`` sleeps between steps as a node at 10-20 Hz does: the caches are then cold, and on
    this machine a step costs 2-3 times the back-to-back figure."""
    params = WorldParams(n_followers=1, slot_angles_deg=())
    world = World(params, [0])
    ctrl = controller_factory(controller, params, backend=backend)(FormationSetup.of_world(world))
    ctrl.reset()
    m = world.measure()
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        u = ctrl.act(m)
        times.append(time.perf_counter() - t0)
        world.step(u)
        m = world.measure()
        time.sleep(gap_s)
    return np.array(times[10:])  # skip the first calls (allocation, numba dispatch)


def latency_s(controller: str, seconds: float) -> np.ndarray:
    """Scan published -> command received, through a follower_controller in its own process."""
    import rclpy

    from formation_control.nodes.probe import ControllerProbe

    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "formation_control.nodes.follower_controller_node",
            "--ros-args",
            "-r",
            "__ns:=/robot_0",
            "-p",
            f"controller:={controller}",
            "-p",
            "sync:=lockstep",  # a command per input set, stamped with it: the latency is exact
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    rclpy.init()
    probe = ControllerProbe()
    try:
        probe.wait_matched()
        probe.run(1.0, rate_hz=20.0)  # warm up
        probe.commands.clear()
        probe.run(seconds, rate_hz=20.0)
        return probe.latencies_s()
    finally:
        probe.close()
        rclpy.try_shutdown()
        proc.terminate()
        proc.wait(timeout=20)


def sample_nodes(stop: threading.Event, seen: dict[int, dict]) -> None:
    """Every 0.2 s until ``stop``: each formation_control node process's name (the node
    ``formation_control.nodes.entry`` runs), its samples (monotonic s, CPU seconds user +
    system) and peak RSS [MB]."""
    tick = os.sysconf("SC_CLK_TCK")
    while not stop.is_set():
        now = time.monotonic()
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
                stat = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
                status = Path(f"/proc/{pid}/status").read_text()
            except OSError:
                continue
            if b"formation_control.nodes.entry" not in cmd:
                continue
            name = cmd[cmd.index(b"formation_control.nodes.entry") + 1].decode()
            rss = int(re.search(r"VmRSS:\s+(\d+) kB", status).group(1)) / 1024
            entry = seen.setdefault(int(pid), {"name": name, "samples": [], "rss_mb": 0.0})
            entry["samples"].append((now, (int(stat[11]) + int(stat[12])) / tick))
            entry["rss_mb"] = max(entry["rss_mb"], rss)
        stop.wait(0.2)


def sampled_trial(
    followers: int, steps: int, controller: str, out: Path, mode: str
) -> tuple[Path, dict[int, dict]]:
    """``run_trial`` into ``out`` while ``sample_nodes`` watches its processes: the bag and the
    samples per process."""
    seen: dict[int, dict] = {}
    stop = threading.Event()
    sampler = threading.Thread(target=sample_nodes, args=(stop, seen), daemon=True)
    sampler.start()
    try:
        bag, _ = run_trial(followers, steps, 0, out, controller, timeout_s=600, mode=mode)
    finally:
        stop.set()
        sampler.join()
    return bag, seen


def lockstep_rate(followers: int, steps: int, controller: str) -> tuple[float, dict[str, float]]:
    """Steps/s of a lockstep trial between its 'step 100 done' and last 'step N done' log
    lines, and the peak RSS of each kind of node process [MB]."""
    with tempfile.TemporaryDirectory() as tmp:
        _, seen = sampled_trial(followers, steps, controller, Path(tmp), "lockstep")
        text = (Path(tmp) / "logs" / "sim_world.log").read_text()
    stamps = {
        int(k): float(t)
        for t, k in re.findall(r"\[(\d+\.\d+)\] \[sim_world\]: step (\d+) done", text)
    }
    first, last = min(stamps), max(stamps)
    peak: dict[str, float] = {}
    for entry in seen.values():
        peak[entry["name"]] = max(peak.get(entry["name"], 0.0), entry["rss_mb"])
    return (last - first) / (stamps[last] - stamps[first]), peak


def realtime_scale(followers: int, steps: int, controller: str) -> dict[str, float]:
    """A real-time trial (10 Hz wall clock) of ``followers``: the simulator's achieved rate; the
    share of (follower, step) the simulator stepped with no command received in that period
    (the command later than one period, or none: the simulator's count), and the share whose
    step stamp no recorded command carries (the follower's clock, fed by /clock, can stamp two
    commands alike); per node process its CPU % of one core over the second half of its life
    (start-up left out) and peak RSS."""
    from formation_control.bag_report import command_gaps, read_trial

    with tempfile.TemporaryDirectory() as tmp:
        bag, seen = sampled_trial(followers, steps, controller, Path(tmp), "realtime")
        text = (Path(tmp) / "logs" / "sim_world.log").read_text()
        trial = read_trial(bag)
    start = float(re.search(r"\[(\d+\.\d+)\] \[sim_world\]: all nodes matched", text)[1])
    end, done, commandless = re.search(
        r"\[(\d+\.\d+)\] \[sim_world\]: done: (\d+) steps.*, (\d+) robot-steps without", text
    ).groups()
    late = sum(b - a + 1 for runs in command_gaps(trial).values() for a, b in runs)
    cpu = {}
    for entry in seen.values():
        samples = entry["samples"]
        (t0, c0), (t1, c1) = samples[len(samples) // 2], samples[-1]  # the second half:
        if t1 > t0:  # start-up (imports) left out
            cpu.setdefault(entry["name"], []).append(
                (100.0 * (c1 - c0) / (t1 - t0), entry["rss_mb"])
            )
    out = {
        "sim_steps_per_s": int(done) / (float(end) - start),
        "late_commands_pct": 100.0 * int(commandless) / (followers * int(done)),
        "unstamped_steps_pct": 100.0 * late / (followers * len(trial["clock"])),
        "total_cpu_pct": sum(c for rows in cpu.values() for c, _ in rows),
    }
    for name, rows in cpu.items():
        out[f"{name}_cpu_pct"] = max(c for c, _ in rows)
        out[f"{name}_rss_mb"] = max(r for _, r in rows)
    return out


def pct(x: np.ndarray) -> str:
    return (
        f"p50 {1e3 * np.percentile(x, 50):7.3f} ms   "
        f"p99 {1e3 * np.percentile(x, 99):7.3f} ms   (n = {len(x)})"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--controller", default="ddpg-stream", help="controller of the nodes (default ddpg-stream)"
    )
    parser.add_argument(
        "--steps", type=int, default=500, help="lockstep trial steps (default 500)"
    )
    parser.add_argument(
        "--realtime",
        type=int,
        nargs="*",
        default=[4, 8, 16],
        help="follower counts of the real-time trials (default 4 8 16)",
    )
    parser.add_argument(
        "--realtime-steps",
        type=int,
        default=300,
        help="steps of each real-time trial (default 300: 30 s at 10 Hz)",
    )
    parser.add_argument(
        "--only-realtime", action="store_true", help="run the real-time trials alone"
    )
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args()
    spec = param_specs(WorldParams)["n_followers"][1]  # as demo --followers
    low, high = spec.min, spec.max
    if any(not low <= n <= high for n in args.realtime):
        parser.error(f"--realtime: follower counts in [{low}, {high}], got {args.realtime}")
    if min(args.steps, args.realtime_steps) < 1:
        parser.error("--steps and --realtime-steps need at least 1 step")
    if args.controller not in METHODS:
        parser.error(f"--controller: one of {', '.join(METHODS)}, got '{args.controller}'")
    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    print(f"{datetime.now():%Y-%m-%d %H:%M}, {os.cpu_count()} cores, controller {args.controller}")
    figures = {} if args.only_realtime else node_figures(args)
    for n in args.realtime:
        rt = realtime_scale(n, args.realtime_steps, args.controller)
        print(
            f"real-time trial, {n:2d} followers    "
            f"simulator {rt['sim_steps_per_s']:5.2f} steps/s, "
            f"{rt['late_commands_pct']:5.2f} % of commands later than one period "
            f"({rt['unstamped_steps_pct']:.2f} % of steps no command stamped), "
            f"CPU {rt['total_cpu_pct']:.0f} % of one core in all"
        )
        print(
            "  per node process (max)          "
            + ", ".join(
                f"{k[:-8]} {rt[k]:.0f} % CPU, {rt[k[:-8] + '_rss_mb']:.0f} MB"
                for k in sorted(rt)
                if k.endswith("_cpu_pct") and k != "total_cpu_pct"
            )
        )
        figures[f"realtime_{n}"] = rt
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2, sort_keys=True) + "\n")


def node_figures(args: argparse.Namespace) -> dict:
    """Controller compute, scan -> cmd latency and the lockstep trials."""
    compute = compute_times_s(args.controller, 2000, "python")
    print(
        f"controller compute per step      {pct(compute)}   "
        "(avoidance_backend python, the default)"
    )
    compute_numpy = compute_times_s(args.controller, 2000, "numpy")
    print(f"                                 {pct(compute_numpy)}   (avoidance_backend numpy)")
    compute_numba = compute_times_s(args.controller, 2000, "numba")
    print(f"                                 {pct(compute_numba)}   (avoidance_backend numba)")
    compute_cold = compute_times_s(args.controller, 300, "python", gap_s=0.05)
    print(
        f"  with 50 ms between steps       {pct(compute_cold)}   "
        "(python; as in a 20 Hz node: cold caches)"
    )
    lat = latency_s(args.controller, 60.0)  # ~1200 commands: 12 above the p99
    print(f"scan -> cmd through DDS          {pct(lat)}")
    figures = {
        "compute_p50_ms": 1e3 * np.percentile(compute, 50),
        "compute_p99_ms": 1e3 * np.percentile(compute, 99),
        "compute_numpy_p99_ms": 1e3 * np.percentile(compute_numpy, 99),
        "compute_numba_p99_ms": 1e3 * np.percentile(compute_numba, 99),
        "compute_cold_p50_ms": 1e3 * np.percentile(compute_cold, 50),
        "compute_cold_p99_ms": 1e3 * np.percentile(compute_cold, 99),
        "latency_p50_ms": 1e3 * np.percentile(lat, 50),
        "latency_p99_ms": 1e3 * np.percentile(lat, 99),
    }
    for n in (4, 8):
        rate, rss = lockstep_rate(n, args.steps, args.controller)
        print(f"lockstep trial, {n} followers     {rate:7.1f} steps/s")
        print(
            "  peak RSS per node process (max) "
            + ", ".join(f"{k} {v:.0f} MB" for k, v in sorted(rss.items()))
        )
        figures[f"lockstep_steps_per_s_{n}"] = rate
        figures[f"rss_mb_{n}"] = rss
    return figures


if __name__ == "__main__":
    main()
