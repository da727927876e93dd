"""`formation-control train`: every setting is an option, range-checked, no hidden override."""

import dataclasses
import shlex

import pytest

from formation_control import cli
from formation_control.cli import build_parser, train_config
from formation_control.training.config import DDPGConfig, EnvParams, recipe


def parse(line: str):
    return build_parser().parse_args(shlex.split(line))


def test_every_setting_is_an_option():
    help_text = build_parser()._subparsers._group_actions[0].choices["train"].format_help()
    for cls in (DDPGConfig, EnvParams):
        for f in dataclasses.fields(cls):
            if f.name != "env":
                assert f"--{f.name.replace('_', '-')}" in help_text, f.name


def test_options_override_the_recipe_and_nothing_else():
    cfg = train_config(
        parse(
            "train --cost apf-stop --out /tmp/x --steps 5000 --learning-starts 100 "
            "--actor-starts 200 --contact-cost 7 --no-randomise --hidden 32 32 "
            "--val-profiles low/dense --noise-weights 1 0 0"
        )
    )
    robust = recipe("robust")
    assert cfg.total_env_steps == 5000 and cfg.learning_starts == 100 and cfg.actor_starts == 200
    assert cfg.env.contact_cost == 7 and not cfg.env.randomise and cfg.env.cost == "apf-stop"
    assert cfg.hidden == (32, 32) and cfg.val_profiles == ("low/dense",)
    assert cfg.env.noise_weights == (1.0, 0.0, 0.0)
    assert cfg.gamma == robust.gamma and cfg.env.tracking_weight == robust.env.tracking_weight
    assert train_config(parse("train --cost stream --out /tmp/x")) == recipe("robust")
    paper = train_config(parse("train --cost stream --out /tmp/x --recipe paper --head softmax"))
    assert paper == dataclasses.replace(recipe("paper"), head="softmax")


@pytest.mark.parametrize(
    "line, message",
    [
        ("--gamma 1.5", "gamma=1.5 is outside [0.0, 1.0]"),
        ("--batch-size two", "batch_size must be int"),
        ("--head relu", "invalid choice"),
        ("--algorithm sac", "invalid choice"),
    ],
)
def test_bad_options_are_one_line_errors(line, message, capsys):
    assert message in one_line_error(f"train --cost stream --out /tmp/x {line}", capsys)


def one_line_error(command: str, capsys) -> str:
    """The error argparse prints for ``command``, checked to be one line (no usage block)."""
    with pytest.raises(SystemExit):
        parse(command)
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


@pytest.mark.parametrize("command", ["simulate --seed -3", "sweep --costs stream --seeds 0,x"])
def test_bad_seeds_name_their_option(command, capsys):
    assert "argument --seed" in one_line_error(command, capsys)


def test_resume_without_a_checkpoint_writes_nothing(tmp_path, capsys):
    out = tmp_path / "never"
    assert cli.main(["train", "--cost", "stream", "--resume", "--out", str(out)]) == 2
    assert "nothing to resume" in capsys.readouterr().err and not out.exists()


def test_an_interrupted_train_says_how_to_go_on(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(
        cli, "build_parser", lambda: _with_func(build_parser(), "train", interrupted)
    )
    assert cli.main(["train", "--cost", "stream", "--out", "/tmp/x"]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--resume continues" in err, err


def _with_func(parser, command, func):
    parser._subparsers._group_actions[0].choices[command].set_defaults(func=func)
    return parser


def test_too_short_a_run_is_refused_not_silently_changed():
    with pytest.raises(ValueError, match="learning_starts"):
        train_config(parse("train --cost stream --out /tmp/x --steps 500"))


@pytest.mark.parametrize(
    "command, message",
    [
        ("simulate --steps 0", "argument --steps: at least 1 is needed, got 0"),
        ("evaluate --episodes 0", "argument --episodes: at least 1 is needed, got 0"),
        ("evaluate --steps -1", "argument --steps: at least 1 is needed, got -1"),
        ("evaluate --seed0 -1", "argument --seed0: a seed is in"),
        ("sweep --costs stream --cpus 0", "argument --cpus: at least 1 is needed"),
        ("sweep --costs stream --eval-episodes 0", "argument --eval-episodes: at least 1"),
        ("sweep --costs stream --eval-steps x", "argument --eval-steps: an integer is needed"),
    ],
)
def test_counts_below_one_are_refused_before_anything_runs(command, message, capsys):
    assert message in one_line_error(command, capsys)


def test_a_missing_model_directory_is_named_as_such():
    from formation_control.methods import controller_factory
    from sim_world.params import WorldParams

    with pytest.raises(ValueError, match="no model directory at 'models/no_such_dir'"):
        controller_factory("models/no_such_dir", WorldParams())
