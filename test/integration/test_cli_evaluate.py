import json
import subprocess
import sys

from sim_world.metrics import METRIC_KEYS


def test_evaluate_writes_every_method_on_the_same_worlds(tmp_path):
    out = tmp_path / "eval.json"
    md = tmp_path / "RESULTS.md"
    cmd = [
        sys.executable,
        "-m",
        "formation_control.cli",
        "evaluate",
        "--methods",
        "apf-controller,stream-controller,tracking",
        "--episodes",
        "3",
        "--steps",
        "80",
        "--seed0",
        "5",
        "--threads",
        "2",
        "--json",
        str(out),
        "--results-md",
        str(md),
    ]
    proc = subprocess.run(cmd, check=True, capture_output=True, text=True)
    report = json.loads(out.read_text())
    assert set(report["methods"]) == {"apf-controller", "stream-controller", "tracking"}
    for name, metrics in report["methods"].items():
        assert set(metrics) == set(METRIC_KEYS)
        worlds = report["per_episode"][name]  # one value per world, for the paired intervals
        assert set(worlds) == set(METRIC_KEYS) and all(len(v) == 3 for v in worlds.values())
        for key in ("tracking_error_m", "collision_rate_pct"):
            assert abs(sum(worlds[key]) / 3 - metrics[key]) < 1e-5
    assert report["protocol"]["episodes"] == 3 and report["protocol"]["seed0"] == 5
    assert "stream-controller" in proc.stdout and "| stream-controller |" in md.read_text()


def test_paper_protocol_refuses_other_sizes():
    cmd = [
        sys.executable,
        "-m",
        "formation_control.cli",
        "evaluate",
        "--protocol",
        "paper",
        "--episodes",
        "5",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 2 and "--protocol paper fixes --episodes" in proc.stderr


def test_unknown_method_is_a_one_line_error():
    cmd = [sys.executable, "-m", "formation_control.cli", "evaluate", "--methods", "nope"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 2 and "unknown method 'nope'" in proc.stderr


def test_robustness_protocol_is_fixed_too():
    cmd = [
        sys.executable,
        "-m",
        "formation_control.cli",
        "evaluate",
        "--protocol",
        "robustness",
        "--steps",
        "100",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 2 and "--protocol robustness fixes --steps to 2500" in proc.stderr
    assert "--cells" in proc.stderr and "bench/heldout_targets.py --worlds" in proc.stderr


def test_robustness_report_and_section(tmp_path):
    """The robustness machinery on a small protocol: every cell, every method, the same worlds."""
    from pathlib import Path

    from formation_control.cli import evaluate_method
    from formation_control.robustness import (
        ROBUSTNESS_CELLS,
        run_robustness,
        write_robustness_section,
    )
    from sim_world.params import WorldParams

    proto = {"episodes": 2, "steps": 40, "seed0": 7}
    report = run_robustness(
        WorldParams(),
        ["tracking", "stream-controller"],
        lambda p, m: evaluate_method(p, m, proto)[:2],
        proto,
    )
    assert list(report["cells"]) == list(ROBUSTNESS_CELLS)
    eight = report["cells"]["low/paper/8"]["protocol"]
    assert eight["n_followers"] == 8 and eight["noise_scale"] == 0.25 and eight["seed0"] == 7
    for data in report["cells"].values():
        assert set(data["methods"]) == {"tracking", "stream-controller"}
        assert set(data["methods"]["tracking"]) == set(METRIC_KEYS)
        assert len(data["per_episode"]["stream-controller"]["collision_rate_pct"]) == 2
    md = Path(tmp_path) / "RESULTS.md"
    md.write_text("# Results\n\nthe paper protocol's table\n")
    plot = write_robustness_section(md, report, "pytest")
    text = md.read_text()
    assert plot.is_file() and "the paper protocol's table" in text
    assert text.count("### Cell `") == len(ROBUSTNESS_CELLS) and "| stream-controller |" in text
