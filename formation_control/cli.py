"""``formation-control``: one entry point, one subcommand per job."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Callable, NoReturn

from formation_control.avoidance.costs import COSTS
from formation_control.methods import METHODS, controller_factory, is_method
from formation_control.nodes.params import SimNodeParams
from formation_control.policy.gain import GAIN_CHANNELS
from formation_control.robustness import ROBUSTNESS_PROTOCOL
from formation_control.training.config import (
    ALGORITHMS,
    RECIPES,
    SELECTIONS,
    DDPGConfig,
    EnvParams,
    recipe,
)
from sim_world.metrics import METRIC_KEYS
from sim_world.params import ParamSpec, WorldParams, field_names, load_yaml, param_specs

SIM_NODE_KEYS = frozenset(field_names(SimNodeParams))
PAPER_PROTOCOL = {"episodes": 100, "steps": 2500, "seed0": 0}


def world_params(path: str | None) -> WorldParams:
    """Paper defaults, or the world of a params YAML file: its ``/**`` section (as in
    params/world.yaml) or, failing that, its ``sim_world`` section less the node's own keys."""
    if path is None:
        return WorldParams()
    import yaml

    doc = yaml.safe_load(Path(path).read_text()) or {}
    node = "/**" if "/**" in doc else "sim_world"
    params = load_yaml(WorldParams, path, node, ignore=SIM_NODE_KEYS)
    section = (doc.get(node) or {}).get("ros__parameters", {})
    if not set(section) & field_names(WorldParams):
        raise ValueError(f"{path} sets no world parameter (the world is in params/world.yaml)")
    return params


def write_json(path: Path, data: dict) -> None:
    """Stable JSON: sorted keys, fixed float formatting, so the same run gives the same bytes."""
    path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")


def cmd_simulate(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from formation_control.plots import animate_episode, plot_trajectories
    from formation_control.rollout import run_episodes

    params = world_params(args.params)
    factory = controller_factory(args.controller, params)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seed, args.seed + args.episodes))
    with tqdm(
        total=args.steps, desc=f"simulate {args.controller}", unit="step", disable=None
    ) as bar:
        metrics, rec = run_episodes(
            params, factory, seeds, args.steps, record_world=0, on_step=bar.update
        )
    result = {k: round(v, 6) for k, v in metrics.result().items()}
    write_json(out / "metrics.json", result)
    plot_trajectories(
        rec,
        out / "trajectories.png",
        title=f"{args.controller}, seed {args.seed}, {args.steps} steps",
    )
    if not args.no_gif:
        animate_episode(rec, out / "episode.gif", params.dt_s)
    print(json.dumps(result, indent=2, sort_keys=True))
    print(f"wrote {out}/metrics.json, trajectories.png" + ("" if args.no_gif else ", episode.gif"))
    return 0


def evaluate_method(
    params: WorldParams, name: str, proto: dict, record: int | None = None, label: str = ""
) -> tuple[dict[str, float], dict[str, list[float]], object]:
    """One method on the protocol's worlds: (rounded metrics, the same metrics of each world,
    recording of world ``record`` or None)."""
    from tqdm import tqdm

    from formation_control.rollout import run_episodes

    factory = controller_factory(name, params)
    seeds = list(range(proto["seed0"], proto["seed0"] + proto["episodes"]))
    with tqdm(total=proto["steps"], desc=label or name, unit="step", disable=None) as bar:
        metrics, rec = run_episodes(
            params, factory, seeds, proto["steps"], record_world=record, on_step=bar.update
        )
    per_episode = {k: [round(float(x), 6) for x in v] for k, v in metrics.per_episode().items()}
    return {k: round(v, 6) for k, v in metrics.result().items()}, per_episode, rec


def cmd_evaluate(args: argparse.Namespace) -> int:
    from sim_world.threads import set_kernel_threads

    set_kernel_threads(args.threads)
    params = world_params(args.params)
    fixed = {"paper": PAPER_PROTOCOL, "robustness": ROBUSTNESS_PROTOCOL}.get(args.protocol)
    proto = dict(fixed or {})
    for key in ("episodes", "steps", "seed0"):
        if getattr(args, key) is not None:
            if fixed is not None and getattr(args, key) != fixed[key]:
                hint = (
                    ": for less work run some cells (--cells), or other worlds with "
                    "bench/heldout_targets.py --worlds N --steps N --seed0 N"
                    if args.protocol == "robustness"
                    else ": leave --protocol out to choose them"
                )
                raise ValueError(f"--protocol {args.protocol} fixes --{key} to {fixed[key]}{hint}")
            proto[key] = getattr(args, key)
    if args.cells and args.protocol != "robustness":
        raise ValueError("--cells needs --protocol robustness (the cells are its world matrix)")
    proto.setdefault("episodes", 10)
    proto.setdefault("steps", 500)
    proto.setdefault("seed0", 0)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    for m in methods:
        controller_factory(m, params)  # fail fast on a bad name or model
    command = " ".join(["formation-control", *sys.argv[1:]])
    if args.protocol == "robustness":
        from formation_control.robustness import run_robustness, write_robustness_section

        cells = tuple(c.strip() for c in args.cells.split(",")) if args.cells else None
        from formation_control.encounters import run_encounters

        report = run_robustness(
            params,
            methods,
            lambda p, m: evaluate_method(p, m, proto, label=m)[:2],
            proto,
            **({"cells": cells} if cells else {}),
        )
        report["encounters"] = run_encounters(params, methods, controller_factory)
        for cell, data in report["cells"].items():
            print(f"cell {cell}")
            print(format_table(data["methods"]))
        if args.json:
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
            write_json(Path(args.json), report)
            print(f"wrote {args.json}")
        if args.results_md:
            write_robustness_section(Path(args.results_md), report, command)
            print(f"wrote {args.results_md}")
        return 0
    record = 0 if args.results_md else None  # the figures show the first world
    results, per_episode, recordings = {}, {}, {}
    for name in methods:
        results[name], per_episode[name], recordings[name] = evaluate_method(
            params, name, proto, record
        )
    protocol = {
        **proto,
        "protocol": args.protocol,
        "noise_scale": params.noise_scale,
        "lidar_noise_std_m": params.lidar_noise_std_m,
        "n_followers": params.n_followers,
    }
    report = {"methods": results, "per_episode": per_episode, "protocol": protocol}
    print(format_table(results))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        write_json(Path(args.json), report)
        print(f"wrote {args.json}")
    if args.results_md:
        from formation_control.results import write_figures, write_results_md

        md = Path(args.results_md)
        figures = write_figures(
            md.parent / "img" / "results", recordings, params.dt_s, proto["seed0"]
        )
        write_results_md(md, report, command=command, figures=figures)
        print(f"wrote {args.results_md}")
    return 0


def format_table(results: dict[str, dict[str, float]]) -> str:
    """A fixed-width table of the metrics, one row per method."""
    width = max([20, *(len(n) + 2 for n in results)])
    head = f"{'method':<{width}}" + "".join(f"{k:>{len(k) + 2}}" for k in METRIC_KEYS)
    rows = [
        f"{name:<{width}}" + "".join(f"{r[k]:>{len(k) + 2}.4f}" for k in METRIC_KEYS)
        for name, r in results.items()
    ]
    return "\n".join([head, *rows])


def train_config(args: argparse.Namespace) -> DDPGConfig:
    """The recipe's config with every option given on the command line."""
    base = recipe(args.recipe)
    env = replace(base.env, **spec_values(args, EnvParams))
    return replace(base, env=env, **spec_values(args, DDPGConfig, skip={"env"}))


def cmd_train(args: argparse.Namespace) -> int:
    from formation_control.training.train import train

    out = Path(args.out)
    if args.resume and args.overwrite:
        raise ValueError("--resume continues the run in --out, --overwrite replaces it: pick one")
    if out.exists() and any(out.iterdir()) and not (args.overwrite or args.resume):
        raise ValueError(
            f"{out} is not empty (pass --overwrite to replace its run, or --resume to continue it)"
        )
    cfg = train_config(args)
    summary = train(
        cfg,
        out,
        world_params(args.params),
        command=" ".join(["formation-control", *sys.argv[1:]]),
        resume=args.resume,
    )
    print(
        json.dumps(
            {
                k: summary[k]
                for k in ("wall_s", "updates", "episodes", "transitions", "export_max_abs_diff")
            }
        )
    )
    print(f"wrote {out}/log.csv, checkpoint.pt, actor.onnx, actor.pt, policy.json, config.json")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from formation_control.sweep import check_runs, grid_runs, run_sweep, summary_table

    try:
        import ray  # noqa: F401
    except ImportError as exc:
        raise ValueError("sweep needs Ray: pip install -e '.[sweep]'") from exc
    costs = [c.strip() for c in args.costs.split(",") if c.strip()]
    for c in costs:
        if c not in COSTS:
            raise ValueError(f"cost must be one of {', '.join(COSTS)}, got '{c}'")
    seeds = args.seeds
    out = Path(args.out)
    runs = grid_runs(costs, seeds, args.option)
    check_runs(runs, out)
    protocol = {"episodes": args.eval_episodes, "steps": args.eval_steps, "seed0": args.eval_seed0}
    summary = run_sweep(runs, out, args.address, args.cpus, protocol)
    print(summary_table(summary))
    print(f"wrote {out}/summary.json, {out}/summary.md")
    return 1 if summary["failed"] else 0


def ranged(kind: type, s: ParamSpec, name: str) -> Callable[[str], object]:
    """An argparse type: ``kind`` within the spec's range, else a one-line error."""

    def parse(text: str) -> object:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be {kind.__name__}, got '{text}'"
            ) from None
        if not s.allows(value):
            raise argparse.ArgumentTypeError(f"{name}={text} is outside [{s.min}, {s.max}]")
        return value

    return parse


def add_spec_options(
    parser: argparse.ArgumentParser,
    cls: type,
    skip: set[str] = frozenset(),
    aliases: dict[str, list[str]] | None = None,
    choices: dict[str, tuple] | None = None,
    required: set[str] = frozenset(),
) -> None:
    """One option per field of a parameter dataclass, from its ``spec`` (description, range):
    ``--field-name``; a bool is ``--x/--no-x``, a tuple takes several values. Every default is
    None ("the recipe's value"); the help shows the dataclass default."""
    aliases, choices = aliases or {}, choices or {}
    for name, (default, s) in param_specs(cls).items():
        if name in skip:
            continue
        flags = [f"--{name.replace('_', '-')}", *aliases.get(name, [])]
        bounds = "" if s.min is None and s.max is None else f"; range [{s.min}, {s.max}]"
        kwargs: dict = {
            "dest": name,
            "default": None,
            "required": name in required,
            "help": f"{s.description} (default {default!r}{bounds})".replace("%", "%%"),
        }
        if isinstance(default, bool):
            kwargs["action"] = argparse.BooleanOptionalAction
        elif isinstance(default, tuple):
            kwargs.update(nargs="+", type=type(default[0]) if default else str)
        elif name in choices:
            kwargs["choices"] = choices[name]
        else:
            kwargs["type"] = ranged(type(default), s, name)
        parser.add_argument(*flags, **kwargs)


def spec_values(args: argparse.Namespace, cls: type, skip: set[str] = frozenset()) -> dict:
    """The fields of ``cls`` given on the command line (tuples as tuples)."""
    out = {}
    for name in param_specs(cls):
        value = getattr(args, name, None)
        if name not in skip and value is not None:
            out[name] = tuple(value) if isinstance(value, list) else value
    return out


def cmd_demo(args: argparse.Namespace) -> int:
    from formation_control.bag_report import (
        command_gaps,
        lost_messages,
        report,
        trial_arrays,
        trial_cylinders,
    )
    from formation_control.demo import run_trial
    from formation_control.plots import plot_trial
    from formation_control.profiles import NOISE_PROFILES
    from sim_world.scenario import formation_slots

    out = Path(args.out)
    try:
        bag, restarts = run_trial(
            args.followers,
            args.steps,
            args.seed,
            out,
            args.controller,
            args.timeout,
            args.command_interface,
            args.mode,
            noise=args.noise,
            max_restarts=args.max_restarts,
        )
    except RuntimeError as exc:
        print(f"formation-control demo: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"formation-control demo: interrupted; every node stopped, bag closed in {out}")
        return 130
    metrics, trial = report(bag)
    scale, lidar_m = NOISE_PROFILES[args.noise]
    write_json(
        out / "metrics.json",
        {
            **{k: round(v, 6) for k, v in metrics.items()},
            "noise_profile": args.noise,
            "noise_scale": scale,
            "lidar_noise_std_m": lidar_m,
            "restarts": restarts,
            "steps_without_command": command_gaps(trial),
            "lost_messages": lost_messages(trial),
        },
    )
    fol, nav, contacts = trial_arrays(trial)
    slots = formation_slots(WorldParams(n_followers=args.followers, slot_angles_deg=()))
    plot_trial(
        fol,
        nav,
        out / "trajectories.png",
        obstacles=list(trial["obstacles"].values()),
        contacts=contacts,
        slots_m=slots,
        cylinders=trial_cylinders(trial),
        title=f"ROS trial: {args.controller}, seed {args.seed}, {args.steps} steps\n"
        f"noise '{args.noise}' (process x{scale:g}, lidar {lidar_m:g} m)",
    )
    print(json.dumps(metrics, indent=2, sort_keys=True))
    print(f"wrote {bag}/, {out}/metrics.json, {out}/trajectories.png")
    return 0


def cmd_bag_report(args: argparse.Namespace) -> int:
    from formation_control.bag_report import lost_messages, report

    params = world_params(args.params) if args.params else None
    metrics, trial = report(Path(args.bag), params)
    out = {"metrics": metrics, "messages": trial["counts"], "lost": lost_messages(trial)}
    print(json.dumps(out, indent=2, sort_keys=True))
    if args.json:
        write_json(Path(args.json), {k: round(v, 6) for k, v in metrics.items()})
    return 0


def cmd_bag_repair(args: argparse.Namespace) -> int:
    from formation_control.bag_repair import UNCLOSED_SUFFIX, repair

    counts = repair(Path(args.bag))
    print(json.dumps({"messages": counts}, indent=2, sort_keys=True))
    print(
        f"rewrote {args.bag}/ closed ({sum(counts.values())} messages); the unclosed "
        f"original is in {args.bag.rstrip('/')}{UNCLOSED_SUFFIX}/"
    )
    return 0


def method_name(name: str) -> str:
    if not is_method(name):
        raise argparse.ArgumentTypeError(
            f"'{name}' is not one of {', '.join(METHODS)} nor a model directory"
        )
    return name


class Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (the usage is one ``--help`` away)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


SEED_MAX = 2**31 - 1  # as the nodes' world_seed parameter and train's --seed allow


def seed(text: str) -> int:
    """An argparse type: a world seed, an integer in [0, SEED_MAX]."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is an integer, got '{text}'") from None
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"a seed is in [0, {SEED_MAX}], got {value}")
    return value


def positive(text: str) -> int:
    """An argparse type: an integer >= 1 (episodes, steps, CPUs)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"an integer is needed, got '{text}'") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"at least 1 is needed, got {value}")
    return value


def seed_list(text: str) -> list[int]:
    """An argparse type: comma-separated world seeds."""
    return [seed(s.strip()) for s in text.split(",") if s.strip()]


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="formation-control", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser(
        "simulate", help="run the offline simulator with a controller; write metrics and plots"
    )
    sim.add_argument(
        "--controller",
        default="tracking",
        type=method_name,
        help=f"{', '.join(METHODS)}, or a model directory (default: tracking)",
    )
    sim.add_argument(
        "--steps", type=positive, default=500, help="steps per episode, dt = 0.1 s (default: 500)"
    )
    sim.add_argument(
        "--seed", type=seed, default=0, help="world seed of the first episode (default: 0)"
    )
    sim.add_argument(
        "--episodes",
        type=positive,
        default=1,
        help="episodes, seeds seed..seed+N-1; plots show the first (default: 1)",
    )
    sim.add_argument(
        "--params",
        help="params YAML (ROS layout, the world's section '/**' as in params/world.yaml); "
        "default: paper settings",
    )
    sim.add_argument(
        "--out",
        required=True,
        help="output directory for metrics.json, trajectories.png, episode.gif",
    )
    sim.add_argument("--no-gif", action="store_true", help="skip the animated GIF")
    sim.set_defaults(func=cmd_simulate)
    ev = sub.add_parser(
        "evaluate", help="run methods on the same worlds and report the paper's metrics"
    )
    ev.add_argument(
        "--methods",
        default=",".join(METHODS),
        help=f"comma-separated methods or model directories (default: {','.join(METHODS)})",
    )
    ev.add_argument(
        "--protocol",
        choices=("paper", "robustness", "custom"),
        default="custom",
        help="'paper' = 100 episodes x 2500 steps, seeds 0..99 (paper-notes §7); "
        "'robustness' = 50 episodes x 2500 steps, seeds 0..49, in each cell of noise x density "
        "(docs/RESULTS.md); default custom",
    )
    ev.add_argument(
        "--cells",
        help="robustness protocol: only these cells, comma-separated (default: all seven)",
    )
    ev.add_argument("--episodes", type=positive, help="episodes per method (custom default 10)")
    ev.add_argument("--steps", type=positive, help="steps per episode (custom default 500)")
    ev.add_argument(
        "--seed0", type=seed, help="first world seed; episodes use seed0..seed0+N-1 (default 0)"
    )
    ev.add_argument(
        "--params",
        help="params YAML (ROS layout, the world's section '/**' as in params/world.yaml); "
        "default: paper settings",
    )
    ev.add_argument("--json", help="write the results to this JSON file")
    ev.add_argument(
        "--results-md", help="regenerate this Markdown results page (e.g. docs/RESULTS.md)"
    )
    ev.add_argument(
        "--threads",
        type=positive,
        default=1,
        help="threads of the world's parallel kernels, at most one per core (default 1: at a "
        "protocol's 50-100 worlds the controllers take most of the time, and more threads run "
        "slower beside any other work on the cores)",
    )
    ev.set_defaults(func=cmd_evaluate)
    demo = sub.add_parser(
        "demo", help="run the distributed ROS trial (one process per node), record a bag, report"
    )
    demo.add_argument(
        "--followers",
        type=ranged(int, param_specs(WorldParams)["n_followers"][1], "followers"),
        default=4,
        help="number of followers, one process each, slots evenly spaced on the "
        "formation_radius_m circle (default 4; 1-32)",
    )
    demo.add_argument(
        "--steps",
        type=ranged(
            int,
            ParamSpec("simulator steps", 1, param_specs(SimNodeParams)["steps"][1].max),
            "steps",
        ),
        default=1000,
        help="simulator steps, in either mode (default 1000; at least 1: a demo ends)",
    )
    demo.add_argument("--seed", type=seed, default=0, help="world seed (default 0)")
    demo.add_argument(
        "--controller",
        default="ddpg-stream",
        choices=METHODS,
        help="controller run by every follower_controller node "
        "(default ddpg-stream, the shipped policy)",
    )
    demo.add_argument(
        "--command-interface",
        choices=("accel", "vel"),
        default="accel",
        help="the simulator reads cmd_accel (AccelStamped, default) or cmd_vel (Twist)",
    )
    demo.add_argument(
        "--mode",
        choices=("lockstep", "realtime"),
        default="lockstep",
        help="lockstep (default: deterministic, faster than real time) "
        "or realtime (10 Hz wall clock)",
    )
    demo.add_argument(
        "--noise",
        choices=("noiseless", "low", "paper"),
        default="low",
        help="noise profile of the world (default low: process-noise scale 0.25, lidar 0.05 m; "
        "paper: the paper's 1.0 and 0.2 m)",
    )
    demo.add_argument(
        "--timeout",
        type=float,
        default=1800.0,
        help="give up after this many seconds (default 1800)",
    )
    demo.add_argument(
        "--max-restarts",
        type=int,
        default=3,
        help="restart a follower that dies, this many times in all (default 3); metrics.json "
        "lists the restarts and each robot's steps without a command",
    )
    demo.add_argument(
        "--out",
        required=True,
        help="output directory: bag/, metrics.json, trajectories.png, logs/",
    )
    demo.set_defaults(func=cmd_demo)
    tr = sub.add_parser(
        "train",
        help="train a DDPG policy with one avoidance cost; export it to ONNX",
        description="Every setting of DDPGConfig and EnvParams (docs/TRAINING.md) is an option; "
        "one left out takes the recipe's value (the defaults shown are the robust recipe's).",
    )
    tr.add_argument(
        "--out",
        required=True,
        help="run directory: log.csv, checkpoint.pt, actor.onnx, actor.pt, policy.json, "
        "config.json",
    )
    tr.add_argument(
        "--recipe",
        choices=RECIPES,
        default="robust",
        help="robust (default: residual on stream-controller, randomised noise and density, "
        "contact cost) or paper (the actor alone, the paper's reward and world); docs/TRAINING.md",
    )
    tr.add_argument(
        "--params",
        help="params YAML (ROS layout, the world's section '/**' as in params/world.yaml); "
        "default: paper settings",
    )
    tr.add_argument(
        "--overwrite", action="store_true", help="replace the run in a non-empty --out"
    )
    tr.add_argument(
        "--resume",
        action="store_true",
        help="continue the interrupted run in --out from its last checkpoint (give the options "
        "it was started with: they must match its config.json)",
    )
    add_spec_options(
        tr,
        DDPGConfig,
        skip={"env"},
        aliases={"total_env_steps": ["--steps"]},
        choices={
            "head": ("tanh", "softmax"),
            "algorithm": ALGORITHMS,
            "gain_channel": GAIN_CHANNELS,
            "selection": SELECTIONS,
        },
    )
    add_spec_options(
        tr,
        EnvParams,
        aliases={"n_worlds": ["--worlds"]},
        choices={"cost": COSTS},
        required={"cost"},
    )
    tr.set_defaults(func=cmd_train)
    sw = sub.add_parser(
        "sweep",
        help="a grid of train runs (costs x seeds x options) as Ray tasks, then a summary",
        description="Each run is `formation-control train` in <out>/<run>; finished runs "
        "(with sweep.json) are skipped when the sweep runs again. Needs the 'sweep' extra.",
    )
    sw.add_argument("--costs", required=True, help=f"comma-separated, of {', '.join(COSTS)}")
    sw.add_argument(
        "--seeds", type=seed_list, default=[0], help="comma-separated training seeds (default 0)"
    )
    sw.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=V1[,V2...]",
        help="a train option and its values to sweep (repeatable; one value = fixed for all)",
    )
    sw.add_argument("--out", required=True, help="sweep directory: one run directory per run")
    sw.add_argument(
        "--address", help="a Ray cluster's address (default: start Ray on this machine)"
    )
    sw.add_argument(
        "--cpus", type=positive, help="CPUs for a local Ray (default: all); one per run"
    )
    sw.add_argument("--eval-episodes", type=positive, default=10, help="held-out worlds per run")
    sw.add_argument(
        "--eval-steps", type=positive, default=500, help="steps per evaluation episode"
    )
    sw.add_argument(
        "--eval-seed0", type=seed, default=1000, help="first held-out world seed (default 1000)"
    )
    sw.set_defaults(func=cmd_sweep)
    br = sub.add_parser(
        "bag-report", help="the paper's metrics of a recorded trial (needs no ROS install)"
    )
    br.add_argument("bag", help="rosbag2 directory (MCAP)")
    br.add_argument(
        "--params",
        help="params YAML of the trial's world (for slots); default: evenly spaced slots",
    )
    br.add_argument("--json", help="write the metrics to this JSON file")
    br.set_defaults(func=cmd_bag_report)
    rp = sub.add_parser(
        "bag-repair",
        help="rewrite the bag of a recorder that was killed (no metadata.yaml) as a closed one, "
        "as ros2 bag reindex does",
    )
    rp.add_argument("bag", help="rosbag2 directory (MCAP) left by a killed recorder")
    rp.set_defaults(func=cmd_bag_repair)
    return parser


INTERRUPTED_HINT = {
    "train": "; the same command with --resume continues from its last checkpoint",
    "sweep": "; the same command continues it (finished runs skipped, the others resumed)",
}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"formation-control {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        hint = INTERRUPTED_HINT.get(args.command, "")
        print(f"formation-control {args.command}: interrupted{hint}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
