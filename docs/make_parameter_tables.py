"""Regenerate the parameter tables of docs/INTERFACES.md from the dataclasses (one source):
``python docs/make_parameter_tables.py`` rewrites the part between the two markers."""
from __future__ import annotations

from pathlib import Path

from formation_control.node_params import ControllerNodeParams, NavigatorNodeParams, SimNodeParams
from sim_world.params import WorldParams, param_specs

BEGIN, END = "<!-- parameter tables: begin -->", "<!-- parameter tables: end -->"
NODES = {"sim_world": (WorldParams, SimNodeParams), "navigator": (WorldParams, NavigatorNodeParams),
         "follower_controller": (ControllerNodeParams,)}


def tables() -> str:
    out = []
    for node, classes in NODES.items():
        out += ["", f"### `{node}`", "", "| parameter | default | range | description |", "| --- | --- | --- | --- |"]
        for cls in classes:
            if node == "navigator" and cls is WorldParams:
                out.append("| (every `sim_world` world parameter) | | | the navigator needs the same world |")
                continue
            for name, (default, s) in param_specs(cls).items():
                rng = f"[{s.min}, {s.max}]" if s.min is not None and s.max is not None else ""
                desc = s.description.replace("|", "\\|")
                out.append(f"| `{name}` | `{default!r}` | {rng} | {desc} |")
    return "\n".join(out) + "\n"


def main() -> None:
    path = Path(__file__).parent / "INTERFACES.md"
    text = path.read_text()
    head, rest = text.split(BEGIN) if BEGIN in text else (text.rstrip() + "\n\n## Parameters\n", END)
    tail = rest.split(END, 1)[1] if END in rest else ""
    path.write_text(head + BEGIN + "\n" + tables() + END + tail)


if __name__ == "__main__":
    main()
