"""docs/RESULTS.md, generated from an evaluation report (never typed by hand)."""

from __future__ import annotations

import os
from pathlib import Path

from formation_control.comparison import interval_note, paired_clause
from formation_control.policy.models import POLICY_METHODS, shipped_model_dir
from formation_control.policy.onnx_policy import ModelError
from formation_control.robustness import existing_section
from formation_control.rollout import Recording
from sim_world.metrics import METRIC_KEYS

SEED_DIR = "models/seeds"  # seeds k >= 1 of each cost: models/seeds/<cost>-seed<k>
GIF_STEPS = 1000  # each GIF shows the first 100 s of the figures' world

PAPER_TABLE2 = {  # Qiu et al., Table 2: tracking error [m], collision rate [%]
    "APF, d_risk (DRL)": (2.7704, 6.46),
    "APF, d_stop (DRL)": (1.9538, 5.56),
    "stream (DRL, the paper's method)": (1.3358, 0.93),
}
PAPER_STREAM = PAPER_TABLE2["stream (DRL, the paper's method)"]  # the targets of the stream policy


def write_figures(
    img_dir: Path, recordings: dict[str, Recording], dt_s: float, seed: int
) -> dict[str, Path]:
    """Fig. 2 (training curves of the shipped policies), Fig. 3 (error over time in world
    ``seed``) and one GIF per method in that world (the other seeds' policies left out).
    Returns {figure name: path}."""
    from formation_control.plots import animate_episode, plot_error_over_time, plot_training_curves

    img_dir.mkdir(parents=True, exist_ok=True)
    figures: dict[str, Path] = {}
    logs = {}
    for method in POLICY_METHODS:
        try:
            logs[method] = shipped_model_dir(method) / "log.csv"
        except ModelError:
            continue
    if logs:
        figures["training"] = img_dir / "training_curves.png"
        plot_training_curves(logs, figures["training"])
    recordings = {m: r for m, r in recordings.items() if not m.startswith(SEED_DIR + "/")}
    figures["error"] = img_dir / "error_over_time.png"
    plot_error_over_time(
        {m: r.arrays()["error_m"] for m, r in recordings.items()},
        dt_s,
        figures["error"],
        f"world seed {seed}: tracking error over time",
    )
    for method, rec in recordings.items():
        figures[f"gif:{method}"] = img_dir / f"{Path(method).name}.gif"
        animate_episode(
            rec,
            figures[f"gif:{method}"],
            dt_s,
            every=10,
            max_steps=GIF_STEPS,
            size_in=3.5,
            title=method,
            dpi=60,
        )
    return figures


ISSUE12_STREAM = (
    1.10,
    0.40,
)  # the stream policy's paper-protocol targets of issue 12: tracking [m], collision [%]


def target_lines(
    methods: dict[str, dict[str, float]],
    per_episode: dict[str, dict[str, list[float]]] | None = None,
) -> list[str]:
    """The issues' targets, each marked met or not met from the table: the paper's stream row for
    the stream policy and for ``stream-controller`` (the floor); issue 12's bounds for the stream
    policy, and the stream policy against the APF policies and that floor (with the paired
    difference over the worlds where ``per_episode`` has both methods)."""
    te, cr = "tracking_error_m", "collision_rate_pct"
    paper = [
        (f"tracking error <= {PAPER_STREAM[0]} m (paper)", te, PAPER_STREAM[0]),
        (f"collision rate <= {PAPER_STREAM[1]} % (paper)", cr, PAPER_STREAM[1]),
    ]
    issue = [
        (f"tracking error <= {ISSUE12_STREAM[0]} m (issue 12)", te, ISSUE12_STREAM[0]),
        (f"collision rate <= {ISSUE12_STREAM[1]} % (issue 12)", cr, ISSUE12_STREAM[1]),
    ]
    lines: list[str] = []
    for subject, bounds, rivals in (
        ("ddpg-stream", paper + issue, ("ddpg-apf-risk", "ddpg-apf-stop", "stream-controller")),
        ("stream-controller", paper, ()),
    ):
        if subject not in methods:
            continue
        ours = methods[subject]
        checks = [(text, ours[key] <= bound) for text, key, bound in bounds]
        for other in rivals:
            if other in methods:
                spread = paired_clause(per_episode or {}, subject, other)
                checks.append(
                    (
                        f"beats `{other}` on collision rate "
                        f"({ours[cr]:.4f} vs {methods[other][cr]:.4f} %{spread(cr, '%')})",
                        ours[cr] < methods[other][cr],
                    )
                )
                checks.append(
                    (
                        f"beats `{other}` on tracking error "
                        f"({ours[te]:.4f} vs {methods[other][te]:.4f} m{spread(te, 'm')})",
                        ours[te] < methods[other][te],
                    )
                )
        note = (
            [interval_note(len(next(iter(per_episode[subject].values())))), ""]
            if rivals and per_episode and subject in per_episode
            else []
        )
        lines += [
            "",
            f"## Targets for `{subject}`",
            "",
            *note,
            *[f"- {'met' if ok else 'NOT met'}: {text}" for text, ok in checks],
        ]
    return lines


def seed_groups(methods: dict[str, dict[str, float]]) -> dict[str, list[str]]:
    """{cost: [method names of its seeds]}: the shipped ``ddpg-<cost>`` (seed 0) and every
    ``models/seeds/<cost>-seed<k>`` in the table."""
    groups: dict[str, list[str]] = {}
    for name in methods:
        if name in POLICY_METHODS:
            groups.setdefault(name.removeprefix("ddpg-"), []).insert(0, name)
        elif name.startswith(SEED_DIR + "/") and "-seed" in name:
            groups.setdefault(Path(name).name.rsplit("-seed", 1)[0], []).append(name)
    return {cost: names for cost, names in groups.items() if len(names) > 1}


def seed_lines(methods: dict[str, dict[str, float]]) -> list[str]:
    """Mean, std and range over seeds per cost, and whether the stream cost's advantage on
    collision rate holds beyond the spread (its seeds' range below every other cost's)."""
    import numpy as np

    groups = seed_groups(methods)
    if not groups:
        return []
    te, cr = "tracking_error_m", "collision_rate_pct"
    lines = [
        "",
        "## The costs over training seeds",
        "",
        "Seed 0 is the shipped `ddpg-<cost>`; the other seeds are `models/seeds/<cost>-seed<k>` "
        "(same recipe and command, another `--seed`).",
        "",
        "| cost | seeds | tracking error mean +/- std [m] | range [m] | "
        "collision rate mean +/- std [%] | range [%] |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    ranges = {}
    for cost, names in groups.items():
        t = np.array([methods[n][te] for n in names])
        c = np.array([methods[n][cr] for n in names])
        ranges[cost] = (t.min(), t.max(), c.min(), c.max())
        lines.append(
            f"| {cost} | {len(names)} | {t.mean():.4f} +/- {t.std(ddof=1):.4f} | "
            f"{t.min():.4f}-{t.max():.4f} | "
            f"{c.mean():.4f} +/- {c.std(ddof=1):.4f} | {c.min():.4f}-{c.max():.4f} |"
        )
    if "stream" in ranges:
        others = [k for k in ranges if k != "stream"]
        for ours, theirs, label in (
            (3, 2, "collision rate"),
            (1, 0, "tracking error"),
        ):  # indices into ranges
            beaten = [k for k in others if ranges["stream"][ours] < ranges[k][theirs]]
            rest = [k for k in others if k not in beaten]
            lines += [
                "",
                f"- {label}: every stream seed is below every seed of "
                + (", ".join(f"`{k}`" for k in beaten) if beaten else "no other cost")
                + (
                    f"; not beyond the spread against {', '.join(f'`{k}`' for k in rest)}"
                    if rest
                    else ""
                )
                + ".",
            ]
    return lines


def write_results_md(
    path: Path, report: dict, command: str, figures: dict[str, Path] | None = None
) -> None:
    proto = report["protocol"]
    lines = [
        "# Results",
        "",
        f"Generated by `{command}`; do not edit by hand.",
        "",
        f"Protocol: {proto['episodes']} episodes x {proto['steps']} steps, world seeds "
        f"{proto['seed0']}..{proto['seed0'] + proto['episodes'] - 1}, the same worlds for every "
        f"method, {proto['n_followers']} followers, "
        f"process noise scale {proto['noise_scale']}, lidar noise {proto['lidar_noise_std_m']} m "
        f"(protocol '{proto['protocol']}').",
        "",
        "| method | " + " | ".join(METRIC_KEYS) + " |",
        "| --- | " + " | ".join("---:" for _ in METRIC_KEYS) + " |",
    ]
    for name, r in report["methods"].items():
        lines.append(f"| {name} | " + " | ".join(f"{r[k]:.4f}" for k in METRIC_KEYS) + " |")
    lines += [
        "",
        "The paper's Table 2 for reference "
        "(its tracking error is taken as the mean over followers):",
        "",
        "| paper row | tracking error [m] | collision rate [%] |",
        "| --- | ---: | ---: |",
    ]
    lines += [f"| {name} | {te:.4f} | {cr:.2f} |" for name, (te, cr) in PAPER_TABLE2.items()]
    lines += target_lines(report["methods"], report.get("per_episode"))
    lines += seed_lines(report["methods"])
    figures = figures or {}
    rel = {k: os.path.relpath(v, path.parent) for k, v in figures.items()}
    if "training" in rel:
        lines += [
            "",
            "## Training curves (Fig. 2 analogue)",
            "",
            "Tracking error per training episode of the shipped policies (`models/*/log.csv`), "
            "rolling mean.",
            "",
            f"![training curves]({rel['training']})",
        ]
    if "error" in rel:
        lines += [
            "",
            f"## Tracking error over time in world seed {proto['seed0']} (Fig. 3 analogue)",
            "",
            f"![tracking error over time]({rel['error']})",
        ]
    gifs = [(k.split(":", 1)[1], v) for k, v in rel.items() if k.startswith("gif:")]
    if gifs:
        lines += [
            "",
            f"## Trajectories in world seed {proto['seed0']} (first {GIF_STEPS // 10} s)",
            "",
            "| " + " | ".join(m for m, _ in gifs) + " |",
            "| " + " | ".join("---" for _ in gifs) + " |",
            "| " + " | ".join(f"![{m}]({v})" for m, v in gifs) + " |",
        ]
    kept = (
        existing_section(path.read_text()) if path.is_file() else ""
    )  # the robustness protocol's section
    if kept:
        lines += ["", kept]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
