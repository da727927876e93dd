"""Parked scenes in training (training/parked.py): the navigator stops with a slot inside an
added disc, waits, drives on; the other worlds run exactly as without them."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from formation_control.training.config import EnvParams
from formation_control.training.env import FormationVecEnv
from formation_control.training.parked import PAUSE_STEPS
from sim_world.dynamics import ALPHA, V, X, Y
from sim_world.params import WorldParams

NOISELESS = WorldParams(noise_scale=0.0, lidar_noise_std_m=0.0)
PARKED = EnvParams(n_worlds=8, randomise=False, park_fraction=1.0)


def test_the_navigator_waits_with_a_slot_inside_a_disc_then_drives_on():
    env = FormationVecEnv(NOISELESS, PARKED, 3)
    env.reset()
    scenes, w = env.parked, env.world
    assert scenes.parked.sum() >= 6  # only a disc too near a follower's start unparks a world
    start = w.nav_state.copy()
    navs = []
    for _ in range(PARKED.episode_steps - 1):
        env.step(np.zeros((8, 4, 2)))
        navs.append(env.world.nav_state.copy())
    navs = np.array(navs)  # (T, W, 5) after steps 1..T
    speed = w.params.nav_v_max_mps
    for k in np.flatnonzero(scenes.parked):
        stop, resume = scenes.stop_step[k], scenes.resume_step[k]
        assert resume - stop <= PAUSE_STEPS[1]
        assert resume - stop >= PAUSE_STEPS[0] or resume == PARKED.episode_steps
        waiting = navs[stop - 1 : resume - 1, k]  # after steps stop..resume-1
        np.testing.assert_allclose(waiting[:, [X, Y]] - waiting[0, [X, Y]], 0.0)
        assert np.all(waiting[:, V] == 0.0)
        np.testing.assert_allclose(navs[:, k, ALPHA], start[k, ALPHA])
        travelled = np.linalg.norm(waiting[0, [X, Y]] - start[k, [X, Y]])
        np.testing.assert_allclose(travelled, speed * w.params.dt_s * stop)
        slots = waiting[0, [X, Y]] + w.slots_m  # (F, 2) where the slots wait
        inside = (
            np.linalg.norm(slots[:, None, :] - w.obs_centre_m[k][None], axis=-1)
            < w.obs_radius_m[k][None]
        )
        assert inside.any(), f"world {k}: no slot inside a disc while the navigator waits"
        if resume < PARKED.episode_steps - 1:
            assert navs[resume, k, V] == speed


def test_unparked_worlds_and_validation_run_as_without_parking():
    half = replace(PARKED, park_fraction=0.5)
    parked = FormationVecEnv(NOISELESS, half, 0)
    plain = FormationVecEnv(NOISELESS, replace(half, park_fraction=0.0), 0)
    obs_p, obs_q = parked.reset(), plain.reset()
    free = ~parked.parked.parked
    assert free.any() and (~free).any()
    for _ in range(40):
        act = np.clip(0.1 * obs_q[..., :2], -1, 1)  # any deterministic function of the state
        obs_p, r_p, *_ = parked.step(act)
        obs_q, r_q, *_ = plain.step(act)
        np.testing.assert_array_equal(obs_p[free], obs_q[free])
        np.testing.assert_array_equal(r_p[free], r_q[free])
    assert not np.array_equal(parked.world.nav_state[~free], plain.world.nav_state[~free])
    validation = FormationVecEnv(NOISELESS, half, 0, validation=True)
    validation.reset()
    assert validation.parked is None


def test_parked_scenes_follow_the_seed():
    def draws(seed):
        env = FormationVecEnv(NOISELESS, replace(PARKED, park_fraction=0.5), seed)
        out = []
        for _ in range(3):
            env.reset()
            out.append((env.parked.parked.copy(), env.parked.stop_step.copy()))
        return out

    a, b, c = draws(0), draws(0), draws(1)
    assert all(np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1]) for x, y in zip(a, b))
    assert not all(np.array_equal(x[1], y[1]) for x, y in zip(a, c))
