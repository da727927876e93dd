"""Guard against the next speed regression of the world: run ``bench_world`` briefly at the
batch sizes in ``bench/floors.json`` and exit 1 if the best of ``--runs`` short runs falls
below the floor written there. ``make bench-check`` (not part of ``make test``: timings do not
belong in tests)."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from bench_world import bench, duration

from formation_control.cli import positive

FLOORS = Path(__file__).with_name("floors.json")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=duration, default=1.5, help="length of each run [s]")
    parser.add_argument("--runs", type=positive, default=2, help="runs per size; the best counts")
    args = parser.parse_args()
    floors = json.loads(FLOORS.read_text())["world_agent_steps_per_s"]
    failed = []
    for size, floor in floors.items():
        best = max(bench(int(size), args.seconds) for _ in range(args.runs))
        verdict = "ok" if best >= floor else "BELOW THE FLOOR"
        print(f"{int(size):>5} worlds: {best:>12,.0f} agent-steps/s (floor {floor:,}) {verdict}")
        if best < floor:
            failed.append(size)
    if failed:
        load = os.getloadavg()[0]
        print(
            f"bench-check: slower than {FLOORS} at {', '.join(failed)} worlds (load average "
            f"{load:.1f} on {os.cpu_count()} cores: beside another busy process numba's "
            "threads wait for a core; docs/PERFORMANCE.md)",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
