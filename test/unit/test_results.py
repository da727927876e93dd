"""docs/RESULTS.md's target lines are read from the table, met or not."""

from formation_control.results import target_lines


def row(tracking_m: float, collision_pct: float) -> dict[str, float]:
    return {"tracking_error_m": tracking_m, "collision_rate_pct": collision_pct}


def test_targets_are_marked_from_the_table():
    lines = target_lines(
        {
            "stream-controller": row(1.30, 1.2),
            "ddpg-stream": row(1.10, 0.9),
            "ddpg-apf-risk": row(1.6, 0.5),
        }
    )
    text = "\n".join(lines)
    assert "## Targets for `stream-controller`" in text and "## Targets for `ddpg-stream`" in text
    floor = lines[lines.index("## Targets for `stream-controller`") :]
    assert "- met: tracking error <= 1.3358 m (paper)" in floor
    assert "- NOT met: collision rate <= 0.93 % (paper)" in floor
    assert "- met: beats `stream-controller` on tracking error (1.1000 vs 1.3000 m)" in lines
    assert "- met: tracking error <= 1.1 m (issue 12)" in lines
    assert "- NOT met: collision rate <= 0.4 % (issue 12)" in lines
    assert "- NOT met: beats `ddpg-apf-risk` on collision rate (0.9000 vs 0.5000 %)" in lines
    assert not any("ddpg-apf-stop" in line for line in lines)  # not in the table: no line
    assert target_lines({"tracking": row(1.2, 0.8)}) == []


def test_seed_spread_says_whether_the_stream_advantage_holds():
    from formation_control.results import seed_lines

    table = {
        "ddpg-stream": row(1.0, 0.30),
        "models/seeds/stream-seed1": row(1.1, 0.35),
        "models/seeds/stream-seed2": row(1.2, 0.32),
        "ddpg-apf-risk": row(1.5, 0.40),
        "models/seeds/apf-risk-seed1": row(1.05, 0.50),
        "ddpg-apf-stop": row(1.6, 0.33),
        "models/seeds/apf-stop-seed1": row(1.7, 0.60),
        "stream-controller": row(1.2, 0.5),
    }
    text = "\n".join(seed_lines(table))
    assert "| stream | 3 | 1.1000 +/- 0.1000 | 1.0000-1.2000 |" in text
    assert (
        "- collision rate: every stream seed is below every seed of `apf-risk`; "
        "not beyond the spread against `apf-stop`."
    ) in text
    assert (
        "- tracking error: every stream seed is below every seed of `apf-stop`; "
        "not beyond the spread against `apf-risk`." in text
    )
    assert seed_lines({"ddpg-stream": row(1.0, 0.3)}) == []


def test_target_lines_carry_the_paired_difference_over_the_worlds():
    per = {
        "stream-controller": {
            "tracking_error_m": [1.2, 1.4] * 5,
            "collision_rate_pct": [1.0, 1.4] * 5,
        },
        "ddpg-stream": {"tracking_error_m": [1.0, 1.2] * 5, "collision_rate_pct": [1.4, 0.4] * 5},
    }
    lines = target_lines(
        {"stream-controller": row(1.3, 1.2), "ddpg-stream": row(1.1, 0.9)}, per_episode=per
    )
    assert (
        "- met: beats `stream-controller` on tracking error (1.1000 vs 1.3000 m; difference "
        "-0.2000 m, 95% CI [-0.2000, -0.2000] over 10 paired worlds: beyond the worlds' spread)"
    ) in lines
    collision = next(line for line in lines if "`stream-controller` on collision" in line)
    assert collision.startswith(
        "- met: beats `stream-controller` on collision rate (0.9000 vs 1.2000 %; difference "
        "-0.3000 %, 95% CI ["
    )
    assert collision.endswith("over 10 paired worlds: within the worlds' spread)")
    assert lines[lines.index("## Targets for `ddpg-stream`") + 2].startswith(
        "A comparison of two methods also gives their paired difference over the 10 worlds"
    )
