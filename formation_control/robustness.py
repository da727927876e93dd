"""The robustness protocol: every method on a fixed matrix of worlds (noise x density, and 8
followers), the same worlds for every method, and its generated section of docs/RESULTS.md.

The cells' worlds come from ``profiles.py``; the paper protocol (cli ``PAPER_PROTOCOL``) is
untouched. Targets (issue 12): the shipped stream policy against ``stream-controller`` in
every cell, and collision-free episodes in the noiseless cells.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

from formation_control.comparison import interval_note, paired_clause
from formation_control.profiles import NOISE_PROFILES, cell_params, parse_cell
from sim_world.metrics import METRIC_KEYS
from sim_world.params import WorldParams

ROBUSTNESS_PROTOCOL = {"episodes": 50, "steps": 2500, "seed0": 0}
ROBUSTNESS_CELLS = (
    "noiseless/paper",
    "noiseless/dense",
    "low/paper",
    "low/dense",
    "paper/paper",
    "paper/dense",
    "low/paper/8",
)
SECTION_BEGIN, SECTION_END = (
    "<!-- robustness protocol: begin -->",
    "<!-- robustness protocol: end -->",
)
SUBJECT, FLOOR = "ddpg-stream", "stream-controller"
TRACKING_MARGIN = 1.05  # the subject's tracking error may be this factor of the floor's
NOISELESS_FREE_PCT = {
    "noiseless/paper": 98.0,
    "noiseless/dense": 95.0,
}  # collision-free episodes, subject
NOISELESS_TRACKING_M = {"noiseless/paper": 0.35}


def cell_protocol(params: WorldParams, cell: str, proto: dict) -> dict:
    return {
        **proto,
        "cell": cell,
        "noise_scale": params.noise_scale,
        "lidar_noise_std_m": params.lidar_noise_std_m,
        "obstacles": [params.obstacles_min, params.obstacles_max],
        "n_followers": params.n_followers,
    }


def run_robustness(
    base: WorldParams,
    methods: list[str],
    run_cell: Callable[[WorldParams, str], tuple[dict, dict]],
    proto: dict = ROBUSTNESS_PROTOCOL,
    cells: tuple[str, ...] = ROBUSTNESS_CELLS,
) -> dict:
    """``run_cell(params, method) -> (metrics, per-world metrics)``; returns
    ``{"cells": {cell: {"methods", "per_episode", "protocol"}}}``."""
    report: dict = {"cells": {}}
    for cell in cells:
        params = cell_params(base, cell)
        runs = {m: run_cell(params, m) for m in methods}
        report["cells"][cell] = {
            "methods": {m: metrics for m, (metrics, _) in runs.items()},
            "per_episode": {m: per for m, (_, per) in runs.items()},
            "protocol": cell_protocol(params, cell, proto),
        }
    return report


def robustness_targets(report: dict) -> list[tuple[str, bool]]:
    """(text, met) of every target that the report's methods allow to check."""
    checks: list[tuple[str, bool]] = []
    te, cr, free = "tracking_error_m", "collision_rate_pct", "collision_free_episodes_pct"
    for cell, data in report["cells"].items():
        res = data["methods"]
        if SUBJECT not in res:
            continue
        ours = res[SUBJECT]
        if FLOOR in res:
            floor = res[FLOOR]
            spread = paired_clause(data.get("per_episode", {}), SUBJECT, FLOOR)
            checks.append(
                (
                    f"{cell}: collision rate <= `{FLOOR}`'s ({ours[cr]:.4f} vs {floor[cr]:.4f} %"
                    f"{spread(cr, '%')})",
                    ours[cr] <= floor[cr],
                )
            )
            checks.append(
                (
                    f"{cell}: tracking error <= {TRACKING_MARGIN} x `{FLOOR}`'s "
                    f"({ours[te]:.4f} m against {TRACKING_MARGIN} x {floor[te]:.4f} = "
                    f"{TRACKING_MARGIN * floor[te]:.4f} m"
                    f"{spread(te, 'm', TRACKING_MARGIN)})",
                    ours[te] <= TRACKING_MARGIN * floor[te],
                )
            )
        if cell in NOISELESS_FREE_PCT:
            bound = NOISELESS_FREE_PCT[cell]
            checks.append(
                (
                    f"{cell}: collision-free episodes >= {bound:g} % ({ours[free]:.1f} %)",
                    ours[free] >= bound,
                )
            )
        if cell in NOISELESS_TRACKING_M:
            bound = NOISELESS_TRACKING_M[cell]
            checks.append(
                (f"{cell}: tracking error <= {bound} m ({ours[te]:.4f} m)", ours[te] <= bound)
            )
    return checks


def plot_robustness(report: dict, path: Path) -> None:
    """Collision rate and tracking error against the noise level, one line per method, one
    column per obstacle density (the 4-follower cells)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FormatStrFormatter

    noises = list(NOISE_PROFILES)
    densities = sorted(
        {parse_cell(c)[1] for c in report["cells"] if parse_cell(c)[2] is None},
        key=["paper", "dense"].index,
    )
    methods = list(next(iter(report["cells"].values()))["methods"])
    fig, axes = plt.subplots(
        2, len(densities), figsize=(5.5 * len(densities), 7), squeeze=False, sharex=True
    )
    for j, density in enumerate(densities):
        for i, (key, label) in enumerate(
            (
                ("collision_rate_pct", "collision rate [%]"),
                ("tracking_error_m", "tracking error [m]"),
            )
        ):
            ax = axes[i, j]
            for method in methods:
                xs, ys = [], []
                for k, noise in enumerate(noises):
                    cell = report["cells"].get(f"{noise}/{density}")
                    if cell and method in cell["methods"]:
                        xs.append(k)
                        ys.append(cell["methods"][method][key])
                ax.plot(
                    xs,
                    ys,
                    "o-",
                    lw=1.5 if method in (SUBJECT, FLOOR) else 0.8,
                    label=method.removeprefix("models/"),
                )
            ax.set_xticks(range(len(noises)), noises)
            ax.set_ylabel(label)
            if key == "collision_rate_pct":
                ax.set_yscale("symlog", linthresh=0.01)
                ax.set_ylim(bottom=0.0)
            else:
                ax.set_yscale("log")
            ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
            ax.grid(alpha=0.3)
            if i == 0:
                ax.set_title(f"obstacle density '{density}'")
    axes[0, -1].legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("noise profile")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def robustness_section(report: dict, command: str, plot_rel: str | None) -> list[str]:
    lines = [
        SECTION_BEGIN,
        "",
        "## Robustness protocol",
        "",
        f"Generated by `{command}`; do not edit by hand.",
        "",
    ]
    first = next(iter(report["cells"].values()))["protocol"]
    lines += [
        f"Every cell: {first['episodes']} episodes x {first['steps']} steps, world seeds "
        f"{first['seed0']}..{first['seed0'] + first['episodes'] - 1}, the same worlds for every "
        "method. Noise profiles (process-noise scale, lidar sigma): "
        + ", ".join(f"`{n}` ({s:g}, {sigma:g} m)" for n, (s, sigma) in NOISE_PROFILES.items())
        + "."
    ]
    if plot_rel:
        lines += ["", f"![robustness]({plot_rel})"]
    compared = any(
        {SUBJECT, FLOOR} <= data.get("per_episode", {}).keys() for data in report["cells"].values()
    )  # the note only where some target line carries a paired difference
    note = [interval_note(first["episodes"]), ""] if compared else []
    lines += ["", "### Targets for `ddpg-stream`", "", *note]
    lines += [f"- {'met' if ok else 'NOT met'}: {text}" for text, ok in robustness_targets(report)]
    lines += encounter_lines(report.get("encounters", {}))
    for cell, data in report["cells"].items():
        p = data["protocol"]
        lines += [
            "",
            f"### Cell `{cell}`: noise scale {p['noise_scale']:g}, "
            f"lidar sigma {p['lidar_noise_std_m']:g} m, "
            f"{p['obstacles'][0]}-{p['obstacles'][1]} obstacles, {p['n_followers']} followers",
            "",
            "| method | " + " | ".join(METRIC_KEYS) + " |",
            "| --- | " + " | ".join("---:" for _ in METRIC_KEYS) + " |",
        ]
        for name, r in data["methods"].items():
            lines.append(f"| {name} | " + " | ".join(f"{r[k]:.4f}" for k in METRIC_KEYS) + " |")
    return lines + ["", SECTION_END]


def encounter_lines(encounters: dict) -> list[str]:
    """The canonical encounters as a table: closest approach / mean tracking error at the end."""
    if not encounters:
        return []
    from formation_control.encounters import (
        MIN_CLEARANCE_M,
        SCENES,
        SETTLE_STEPS,
        SLOT_TOLERANCE_M,
    )

    methods = list(next(iter(encounters.values())))
    notes = {s.name: s.notes for s in SCENES}
    lines = [
        "",
        "### Canonical encounters",
        "",
        "Scripted, noiseless scenes (`formation_control/encounters.py`; "
        f"`test/integration/test_encounters.py` asserts them for `{SUBJECT}` and `{FLOOR}`). "
        "Each entry: closest approach [m] / mean tracking error "
        f"over the last {SETTLE_STEPS} steps [m]; passed (yes) when >= {MIN_CLEARANCE_M} m and "
        f"<= {SLOT_TOLERANCE_M} m.",
        "",
        "| scene | " + " | ".join(m.removeprefix("models/") for m in methods) + " |",
        "| --- | " + " | ".join("---:" for _ in methods) + " |",
    ]
    for scene, per in encounters.items():
        cells = [
            f"{r['clearance_min_m']:.3f} / {r['final_error_m']:.2f} "
            f"{'yes' if r['passed'] else 'no'}"
            for r in per.values()
        ]
        lines.append(f"| {scene}: {notes.get(scene, '')} | " + " | ".join(cells) + " |")
    return lines


def write_robustness_section(md: Path, report: dict, command: str) -> Path:
    """Replace (or append) the robustness section of ``md``; the plot goes to img/results/.
    Returns the plot."""
    plot = md.parent / "img" / "results" / "robustness.png"
    plot_robustness(report, plot)
    section = robustness_section(report, command, os.path.relpath(plot, md.parent))
    text = md.read_text() if md.is_file() else "# Results\n"
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text(splice_section(text, section))
    return plot


def splice_section(text: str, section: list[str]) -> str:
    """``text`` with its robustness section replaced by ``section`` (appended if it has none)."""
    if SECTION_BEGIN in text and SECTION_END in text:
        head, rest = text.split(SECTION_BEGIN, 1)
        tail = rest.split(SECTION_END, 1)[1]
        return head + "\n".join(section) + tail
    return text.rstrip("\n") + "\n\n" + "\n".join(section) + "\n"


def existing_section(text: str) -> str:
    """The robustness section of a results page (with its markers), or ''."""
    if SECTION_BEGIN in text and SECTION_END in text:
        return (
            SECTION_BEGIN + text.split(SECTION_BEGIN, 1)[1].split(SECTION_END, 1)[0] + SECTION_END
        )
    return ""
