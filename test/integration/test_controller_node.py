"""The follower_controller node alone, as on a real robot: zero command on stale inputs and
resume, one-line exit on a bad parameter or a missing or mismatched model."""

from __future__ import annotations

import contextlib
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")


from formation_control.nodes.conversions import stamp_ns  # noqa: E402
from formation_control.nodes.probe import ControllerProbe  # noqa: E402
from formation_control.policy.models import shipped_model_dir  # noqa: E402
from sim_world.params import WorldParams  # noqa: E402

NODE = [sys.executable, "-m", "formation_control.nodes.follower_controller_node", "--ros-args"]


def start_exit(*params: str) -> subprocess.CompletedProcess:
    return subprocess.run([*NODE, *params], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize(
    "params, reason",
    [
        (("-p", "scan_max_age_s:=-1.0"), "scan_max_age_s out of range"),
        (("-p", "data_timout_s:=0.1"), "unknown parameter(s): data_timout_s"),
        (("-p", "sync:=sometimes"), "sync must be one of"),
        (
            ("-p", "controller:=tracking", "-p", "model_dir:=/tmp"),
            "model_dir is for a ddpg-* controller",
        ),
        (("-p", "lidar_n_beams:=many"), "expecting type 'INTEGER'"),
        (("-p", "controller:=magic"), "controller must be one of"),
        (("-p", "executor:=threads"), "executor must be one of"),
        (
            ("-p", "controller:=ddpg-stream", "-p", "model_dir:=/nonexistent/model"),
            "no policy config at /nonexistent/model",
        ),
        (
            ("-p", "controller:=ddpg-stream", "-p", "a_max_mps2:=0.5"),
            "model trained for a_max_mps2",
        ),
        (
            ("-p", "controller:=tracking", "-p", "actor_runtime:=torch"),
            "actor_runtime is for a ddpg-* controller",
        ),
        (
            (
                "-p",
                f"model_dir:={Path(__file__).resolve().parents[2] / 'models/previous/stream'}",
                "-p",
                "actor_runtime:=torch",
            ),
            "no torch actor at",
        ),  # exported before actor.pt: ONNX only
        (("-p", "actor_runtime:=tensorrt"), "actor_runtime must be one of onnx, torch"),
    ],
)
def test_bad_start_exits_with_one_line_reason(params, reason):
    done = start_exit(*params)
    out = (done.stdout + done.stderr).strip().splitlines()
    assert done.returncode == 2
    assert (
        len(out) == 1 and out[0].startswith("follower_controller: error:") and reason in out[0]
    ), out


def test_params_file_applies_to_a_namespaced_node(tmp_path):
    """params/follower_controller.yaml reaches the node in a robot's namespace: a bad value put
    in a copy of it stops the node with its reason (a key that did not match would be ignored)."""
    shipped = (
        Path(__file__).resolve().parents[2] / "params" / "follower_controller.yaml"
    ).read_text()
    assert "controller: ddpg-stream" in shipped
    params = tmp_path / "follower_controller.yaml"
    params.write_text(shipped.replace("controller: ddpg-stream", "controller: magic"))
    done = start_exit("-r", "__ns:=/robot_3", "--params-file", str(params))
    assert done.returncode == 2 and "controller must be one of" in done.stdout, (
        done.stdout + done.stderr
    )


def test_mismatched_model_layout_exits(tmp_path):
    model = tmp_path / "model"
    shutil.copytree(shipped_model_dir("ddpg-stream"), model)
    config = json.loads((model / "policy.json").read_text())
    config["observation"]["layout_version"] = 1
    (model / "policy.json").write_text(json.dumps(config))
    done = start_exit("-p", "controller:=ddpg-stream", "-p", f"model_dir:={model}")
    assert done.returncode == 2 and "model observation layout v1" in done.stdout


@contextlib.contextmanager
def node_with_probe(*params: str):
    """A follower_controller in /robot_0 with ``params`` and a probe matched to it, as
    (probe, node process, output); on exit the node gets SIGINT and must end with exit 0, its
    output then in ``output["out"]``."""
    proc = subprocess.Popen(
        [*NODE, "-r", "__ns:=/robot_0", *params],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    rclpy.init()
    probe = ControllerProbe()
    output: dict[str, str] = {}
    try:
        probe.wait_matched()
        yield probe, proc, output
    finally:
        probe.close()
        rclpy.try_shutdown()
        proc.send_signal(signal.SIGINT)
        output["out"], _ = proc.communicate(timeout=20)
    assert proc.returncode == 0, output["out"]


def computed_by(probe: ControllerProbe):
    """A command computed from the probe's inputs carries their stamp; a zero command does not."""
    return lambda m: stamp_ns(m.header.stamp) in probe.sent_s


@pytest.mark.parametrize("executor", ["events", "single"])
def test_zero_command_while_inputs_are_stale_and_resume(executor):
    """... on either executor; Ctrl-C then stops the node (Jazzy's EventsExecutor.spin() would
    hang)."""
    params = ["robot_index:=0", "odom_max_age_s:=0.5", "sync:=lockstep", f"executor:={executor}"]
    with node_with_probe(*[a for p in params for a in ("-p", p)]) as (probe, proc, output):
        computed = computed_by(probe)
        fresh = probe.run(2.0)
        drive = [m for m in fresh if computed(m)]
        assert len(drive) >= 10
        # at rest, heading +x, its slot 7.1 m straight ahead: full speed ahead, no hard turn (the
        # probe's odometry stays at rest, so the policy never sees a turn it starts; the policy
        # shipped before commanded -0.36 rad/s^2, 90 % of the limit, here)
        limits = WorldParams()
        assert np.mean([m.accel.linear.x for m in drive]) > 0.5 * limits.a_max_mps2
        turns = [abs(m.accel.angular.z) for m in drive]
        assert max(turns) < 0.5 * limits.beta_max_radps2, turns
        stale = probe.run(
            2.0, skip="odom"
        )  # odom stops: nothing can be computed, odom ages past 0.5 s
        late = stale[len(stale) // 2 :]
        assert late and not any(computed(m) for m in late)
        assert all(m.accel.linear.x == 0.0 and m.accel.angular.z == 0.0 for m in late)
        resumed = probe.run(2.0)
        assert sum(computed(m) for m in resumed[len(resumed) // 2 :]) >= 5
        assert proc.poll() is None
    out = output["out"]
    assert "stopping: odom (" in out and "inputs back: controlling" in out


def test_scan_sync_steps_once_per_scan_right_after_it():
    """``sync: scan``: one command per scan, a few ms after it, stamped as that scan (no timer
    of its own beating against the scans: the cause of the real-time trial's steps without a
    command)."""
    with node_with_probe("-p", "sync:=scan", "-p", "controller:=stream-controller") as (probe, *_):
        probe.run(1.0)  # the first inputs: the node may still be matching the probe
        start, scans = len(probe.commands), len(probe.sent_s)
        probe.run(3.0)
        commands = probe.commands[start:]
        sent = sorted(probe.sent_s.values())[scans:]
    assert abs(len(commands) - len(sent)) <= 1, (len(commands), len(sent))
    delays = [t - max(s for s in sent if s <= t) for t, _ in commands if t >= sent[0]]
    assert np.median(delays) < 0.05, delays  # after its scan, not a period later
    assert all(computed_by(probe)(m) for _, m in commands)  # stamped as the scan it answers


def commands_of(runtime: str, model: Path) -> np.ndarray:
    """[a, beta] of the commands a node with ``actor_runtime`` computes from the probe's (fixed)
    inputs over 2 s."""
    params = ["sync:=lockstep", f"model_dir:={model}", f"actor_runtime:={runtime}"]
    with node_with_probe(*[a for p in params for a in ("-p", p)]) as (probe, _, output):
        drive = [m for m in probe.run(2.0) if computed_by(probe)(m)]
    out = output["out"]
    assert ("[torch actor]" in out) == (runtime == "torch"), out
    return np.array([[m.accel.linear.x, m.accel.angular.z] for m in drive])


@pytest.mark.parametrize("gain_channel", ["none", "add"])
def test_torch_actor_commands_what_the_onnx_actor_does(tmp_path, gain_channel):
    """``actor_runtime: torch`` runs the trainer's network from actor.pt: the same commands as
    the ONNX actor of the same export (a residual that moves the base's action; and a gain
    policy's, through its base controller in the node)."""
    torch = pytest.importorskip("torch")
    from formation_control.avoidance.observation import obs_width
    from formation_control.training.export import export_policy
    from formation_control.training.networks import Actor

    torch.manual_seed(5)
    actor = Actor(obs_width(3, base=True), (64, 128, 128), "tanh", 0.5, gain_channel=gain_channel)
    torch.nn.init.normal_(actor.net[-1].weight, std=0.2)
    export_policy(actor, WorldParams(), tmp_path, {}, "test", np.random.default_rng(0))
    onnx_cmds, torch_cmds = commands_of("onnx", tmp_path), commands_of("torch", tmp_path)
    assert len(onnx_cmds) >= 10 and len(torch_cmds) >= 10
    assert np.allclose(onnx_cmds, onnx_cmds[0]) and np.allclose(torch_cmds, torch_cmds[0])
    assert np.allclose(onnx_cmds[0], torch_cmds[0], atol=1e-5), (onnx_cmds[0], torch_cmds[0])


@pytest.mark.parametrize("when", ["starting", "running"])
def test_two_sigints_end_the_node_quietly(when):
    """A terminal's Ctrl-C and a supervisor's SIGINT, 2 ms apart, while the node still imports
    and loads its model or once it runs: exit 0, no traceback."""
    script = Path(sys.executable).with_name("follower_controller")
    node = subprocess.Popen(
        ["env", "--default-signal=INT", str(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    if when == "running":
        for line in node.stdout:
            if "stopping: scan (none yet)" in line:
                break
    else:
        time.sleep(0.3)
    node.send_signal(signal.SIGINT)
    time.sleep(0.002)
    node.send_signal(signal.SIGINT)
    out, _ = node.communicate(timeout=30)
    assert node.returncode == 0 and "Traceback" not in out, out
