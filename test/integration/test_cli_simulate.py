import json
import subprocess
import sys
from pathlib import Path

from sim_world.metrics import METRIC_KEYS


def simulate(out: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [
        sys.executable,
        "-m",
        "formation_control.cli",
        "simulate",
        "--controller",
        "tracking",
        "--steps",
        "150",
        "--seed",
        "0",
        "--out",
        str(out),
        *extra,
    ]
    return subprocess.run(cmd, check=True, capture_output=True, text=True)


def test_simulate_writes_metrics_and_pictures(tmp_path):
    simulate(tmp_path / "a")
    metrics = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert set(metrics) == set(METRIC_KEYS)
    assert all(v == v and abs(v) < 1e6 for v in metrics.values())  # finite
    assert (tmp_path / "a" / "trajectories.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "a" / "episode.gif").read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    simulate(tmp_path / "b", "--no-gif")
    assert (tmp_path / "a" / "metrics.json").read_bytes() == (
        tmp_path / "b" / "metrics.json"
    ).read_bytes()


def test_bad_params_file_gives_one_line_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("sim_world:\n  ros__parameters:\n    lidar_beams: 3\n")
    cmd = [
        sys.executable,
        "-m",
        "formation_control.cli",
        "simulate",
        "--params",
        str(bad),
        "--out",
        str(tmp_path),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "lidar_beams" in proc.stderr
