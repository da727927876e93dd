"""Regenerate the parameter tables of docs/INTERFACES.md (node parameters) and docs/TRAINING.md
(hyper-parameters) from the dataclasses, the one source of defaults:
``python docs/make_parameter_tables.py`` rewrites the part between each file's two markers."""

from __future__ import annotations

from pathlib import Path

from formation_control.nodes.params import (
    ControllerNodeParams,
    NavigatorNodeParams,
    RecorderNodeParams,
    SimNodeParams,
)
from formation_control.training.config import DDPGConfig, EnvParams
from sim_world.params import WorldParams, param_specs

BEGIN, END = "<!-- parameter tables: begin -->", "<!-- parameter tables: end -->"
DOCS = Path(__file__).parent


def param_rows(cls: type) -> list[str]:
    """One row per field with a ``spec`` (a nested dataclass field has its own table)."""
    specs = param_specs(cls)
    rows = []
    for name, (default, s) in specs.items():
        rng = f"[{s.min}, {s.max}]" if s.min is not None and s.max is not None else ""
        desc = s.description.replace("|", "\\|")
        rows.append(f"| `{name}` | `{default!r}` | {rng} | {desc} |")
    return rows


def section(title: str, rows: list[str]) -> list[str]:
    return [
        "",
        f"### {title}",
        "",
        "| parameter | default | range | description |",
        "| --- | --- | --- | --- |",
        *rows,
    ]


def interfaces_tables() -> str:
    out = section("`sim_world`", param_rows(WorldParams) + param_rows(SimNodeParams))
    out += section(
        "`navigator`",
        [
            "| (every `sim_world` world parameter) | | | the navigator needs the same world |",
            *param_rows(NavigatorNodeParams),
        ],
    )
    out += section("`follower_controller`", param_rows(ControllerNodeParams))
    out += section("`trial_recorder`", param_rows(RecorderNodeParams))
    return "\n".join(out) + "\n"


def training_tables() -> str:
    out = section("DDPG (`training/config.py`, `DDPGConfig`)", param_rows(DDPGConfig))
    out += section(
        "Environment (`training/config.py`, `EnvParams`, field `env` of `DDPGConfig`)",
        param_rows(EnvParams),
    )
    return "\n".join(out) + "\n"


TABLES = {"INTERFACES.md": interfaces_tables, "TRAINING.md": training_tables}


def rewrite(path: Path, tables: str) -> None:
    text = path.read_text()
    head, rest = (
        text.split(BEGIN) if BEGIN in text else (text.rstrip() + "\n\n## Parameters\n", END)
    )
    tail = rest.split(END, 1)[1] if END in rest else "\n"
    path.write_text(head + BEGIN + "\n" + tables + END + tail)


def main() -> None:
    for name, make in TABLES.items():
        rewrite(DOCS / name, make())


if __name__ == "__main__":
    main()
