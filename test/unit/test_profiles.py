"""Named world profiles (the robustness protocol's cells) and the protocol's bookkeeping."""

import pytest

from formation_control.profiles import (
    DENSITIES,
    NOISE_PROFILES,
    cell_params,
    parse_cell,
    with_profile,
)
from formation_control.robustness import (
    ROBUSTNESS_CELLS,
    robustness_section,
    robustness_targets,
    splice_section,
)
from sim_world.metrics import METRIC_KEYS
from sim_world.params import WorldParams


def test_cells_build_the_worlds_they_name():
    base = WorldParams()
    for cell in ROBUSTNESS_CELLS:
        noise, density, followers = parse_cell(cell)
        p = cell_params(base, cell)
        assert (p.noise_scale, p.lidar_noise_std_m) == NOISE_PROFILES[noise]
        assert (p.obstacles_min, p.obstacles_max) == DENSITIES[density]
        assert p.n_followers == (followers or 4)
    eight = cell_params(base, "low/paper/8")
    assert eight.slot_angles_deg == () and len(eight.slot_angles_rad) == 8
    assert with_profile(base) == base


@pytest.mark.parametrize("bad", ["loud/paper", "low", "low/sparse", "low/paper/x/y"])
def test_bad_cells_are_one_line_errors(bad):
    with pytest.raises(ValueError, match="noise/density"):
        parse_cell(bad)


def test_targets_read_from_the_cells():
    def cell(te_ours, cr_ours, free_ours, te_floor, cr_floor):
        return {
            "methods": {
                "ddpg-stream": {
                    "tracking_error_m": te_ours,
                    "collision_rate_pct": cr_ours,
                    "collision_free_episodes_pct": free_ours,
                },
                "stream-controller": {
                    "tracking_error_m": te_floor,
                    "collision_rate_pct": cr_floor,
                    "collision_free_episodes_pct": 100.0,
                },
            }
        }

    report = {
        "cells": {
            "noiseless/paper": cell(0.30, 0.0, 98.0, 0.29, 0.0),
            "paper/dense": cell(1.2, 0.9, 0.0, 1.1, 0.8),
        }
    }
    checks = dict(robustness_targets(report))
    assert checks["noiseless/paper: collision rate <= `stream-controller`'s (0.0000 vs 0.0000 %)"]
    assert checks[
        "noiseless/paper: tracking error <= 1.05 x `stream-controller`'s (0.3000 m against "
        "1.05 x 0.2900 = 0.3045 m)"
    ]
    assert checks["noiseless/paper: collision-free episodes >= 98 % (98.0 %)"]
    assert checks["noiseless/paper: tracking error <= 0.35 m (0.3000 m)"]
    assert not checks["paper/dense: collision rate <= `stream-controller`'s (0.9000 vs 0.8000 %)"]

    with_worlds = cell(1.2, 0.9, 0.0, 1.1, 0.8)  # the per-world values give each its interval
    with_worlds["per_episode"] = {
        "ddpg-stream": {"tracking_error_m": [1.1, 1.3] * 5, "collision_rate_pct": [0.9] * 10},
        "stream-controller": {
            "tracking_error_m": [1.0, 1.2] * 5,
            "collision_rate_pct": [0.8] * 10,
        },
    }
    checks = dict(robustness_targets({"cells": {"paper/dense": with_worlds}}))
    assert not checks[
        "paper/dense: collision rate <= `stream-controller`'s (0.9000 vs 0.8000 %; difference "
        "+0.1000 %, 95% CI [+0.1000, +0.1000] over 10 paired worlds: beyond the worlds' spread)"
    ]
    (tracking, met), *_ = [(t, ok) for t, ok in checks.items() if "tracking error" in t]
    assert not met and tracking.startswith(
        "paper/dense: tracking error <= 1.05 x `stream-controller`'s (1.2000 m against "
        "1.05 x 1.1000 = 1.1550 m; "
        "difference +0.0450 m, 95% CI [+0.04"
    )
    assert tracking.endswith("over 10 paired worlds: beyond the worlds' spread)")


def test_section_is_replaced_not_duplicated():
    text = splice_section(
        "# Results\n\ntable\n",
        ["<!-- robustness protocol: begin -->", "one", "<!-- robustness protocol: end -->"],
    )
    again = splice_section(
        text, ["<!-- robustness protocol: begin -->", "two", "<!-- robustness protocol: end -->"]
    )
    assert again.count("robustness protocol: begin") == 1 and "two" in again and "one" not in again
    assert again.startswith("# Results\n\ntable\n")


def test_the_interval_note_comes_only_with_paired_targets():
    def report(methods: list[str]) -> dict:
        protocol = {"episodes": 10, "steps": 5, "seed0": 0, "noise_scale": 1.0}
        protocol |= {"lidar_noise_std_m": 0.2, "obstacles": [1, 5], "n_followers": 4}
        cell = {
            "methods": {m: dict.fromkeys(METRIC_KEYS, 0.0) for m in methods},
            "per_episode": {m: dict.fromkeys(METRIC_KEYS, [0.0] * 10) for m in methods},
            "protocol": protocol,
        }
        return {"cells": {"paper/paper": cell}}

    note = "its 95% bootstrap interval"
    both = "\n".join(robustness_section(report(["ddpg-stream", "stream-controller"]), "c", None))
    assert note in both and "no difference in any of the 10 paired worlds" in both
    alone = "\n".join(robustness_section(report(["tracking"]), "c", None))
    assert note not in alone
