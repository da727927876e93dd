"""Regenerate docs/TRAINING.md's table of the shipped policies and seeds from their own records
(each model's ``policy.json``: the command that trained it, the trainer's wall time, the
selected episode and its validation score): ``python docs/make_model_table.py`` rewrites the
part between the file's two markers."""

from __future__ import annotations

import json
from pathlib import Path

from formation_control.avoidance.costs import COSTS

BEGIN, END = "<!-- shipped table: begin -->", "<!-- shipped table: end -->"
ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def model_dirs() -> list[Path]:
    """Seed 0 of every cost (``models/<cost>``), then the other seeds (``models/seeds``)."""
    shipped = [ROOT / "models" / cost for cost in COSTS]
    return shipped + sorted((ROOT / "models" / "seeds").iterdir())


def row(model: Path) -> str:
    config = json.loads((model / "policy.json").read_text())
    training = config["training"]
    return (
        f"| `{model.relative_to(ROOT)}` | `{config['command']}` | "
        f"{training['wall_s'] / 60:.1f} | {training['selected']['episode']} | "
        f"{training['selected']['val_score']:.3f} |"
    )


def table() -> str:
    head = [
        "| model | command | wall [min] | selected episode | "
        "validation score (-1 = stream-controller) |",
        "| --- | --- | ---: | ---: | ---: |",
    ]
    return "\n".join(head + [row(m) for m in model_dirs()])


def rewrite(path: Path, body: str) -> None:
    text = path.read_text()
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    path.write_text(text[:start] + "\n" + body + "\n" + text[end:])


if __name__ == "__main__":
    rewrite(DOCS / "TRAINING.md", table())
