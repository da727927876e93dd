import math

import numpy as np
import pytest

from sim_world.dynamics import apply_limits, process_noise, unicycle_step, wrap_angle
from sim_world.params import WorldParams
from sim_world.world import World


def test_straight_line():
    s = np.array([1.0, 2.0, 0.4, 0.3, 0.0])
    out = unicycle_step(s, np.zeros(2), 0.1)
    assert out[:2] == pytest.approx(
        [1.0 + 0.04 * math.cos(0.3), 2.0 + 0.04 * math.sin(0.3)], abs=1e-15
    )


def test_constant_omega_arc_matches_closed_form():
    v, alpha, omega, dt = 0.5, 0.7, 0.2, 0.1
    s = np.array([0.0, 0.0, v, alpha, omega])
    out = unicycle_step(s, np.zeros(2), dt)
    dx = v / omega * (math.sin(alpha + omega * dt) - math.sin(alpha))
    dy = -v / omega * (math.cos(alpha + omega * dt) - math.cos(alpha))
    assert out[:2] == pytest.approx([dx, dy], abs=1e-15)
    assert out[3] == pytest.approx(alpha + omega * dt)


def test_many_arc_steps_stay_on_the_circle():
    v, omega = 0.5, 0.2
    s = np.array([0.0, 0.0, v, 0.0, omega])
    for _ in range(157):  # about half a turn
        s = unicycle_step(s, np.zeros(2), 0.1)
    radius = v / omega
    centre = np.array([0.0, radius])  # turning left from heading 0
    assert np.hypot(*(s[:2] - centre)) == pytest.approx(radius, abs=1e-12)


@pytest.mark.parametrize("omega", [1e-6, 1e-9, 1e-12, -1e-9])
def test_small_omega_tends_to_straight_line(omega):
    s = np.array([0.0, 0.0, 0.5, 1.0, omega])
    out = unicycle_step(s, np.zeros(2), 0.1)
    assert out[:2] == pytest.approx([0.05 * math.cos(1.0), 0.05 * math.sin(1.0)], abs=1e-7)


def test_acceleration_inputs_integrate():
    s = np.array([0.0, 0.0, 0.1, 0.0, 0.05])
    out = unicycle_step(s, np.array([0.2, -0.3]), 0.1)
    assert out[2] == pytest.approx(0.12) and out[4] == pytest.approx(0.02)


def test_limits_clip_speed_yaw_rate_and_wrap_heading():
    s = np.array([[0, 0, 0.9, 3.5, 0.5], [0, 0, -0.2, -3.5, -0.5]], dtype=float)
    apply_limits(s, 0.5, 0.2)
    assert s[:, 2].tolist() == [0.5, 0.0]
    assert s[:, 4].tolist() == [0.2, -0.2]
    assert np.all(np.abs(s[:, 3]) <= math.pi)


def test_wrap_angle_range():
    a = wrap_angle(np.linspace(-20, 20, 1001))
    assert np.all(a > -math.pi) and np.all(a <= math.pi)


def test_process_noise_is_rotated_into_world_frame():
    state = np.array([0.0, 0.0, 0.0, math.pi / 2, 0.0])
    w = process_noise(state, np.array([1.0, 0.0, 0.0, 0.0, 0.0]), np.array([1.0, 0, 0, 0, 0]))
    assert w[:2] == pytest.approx([0.0, 1.0], abs=1e-15)  # forward noise points along +y


def test_world_respects_limits_under_extreme_inputs():
    p = WorldParams()
    world = World(p, seeds=range(8))
    rng = np.random.default_rng(0)
    for _ in range(200):
        world.step(rng.uniform(-10, 10, size=(8, p.n_followers, 2)))
        assert np.all(world.state[..., 2] >= 0.0) and np.all(world.state[..., 2] <= p.v_max_mps)
        assert np.all(np.abs(world.state[..., 4]) <= p.omega_max_radps)
        assert np.all(np.abs(world.nav_state[:, 4]) <= p.nav_omega_max_radps)
        assert np.all(world.nav_state[:, 2] <= p.nav_v_max_mps)


def test_input_limits_bound_the_speed_change():
    p = WorldParams(noise_scale=0.0)
    world = World(p, seeds=[0])
    v0 = world.state[..., 2].copy()
    world.step(np.full((1, p.n_followers, 2), 100.0))
    assert world.state[..., 2] == pytest.approx(v0 + p.a_max_mps2 * p.dt_s)


def test_braking_inputs_bring_the_robot_to_rest_within_the_limits():
    from sim_world.dynamics import braking_inputs, unicycle_step

    p = WorldParams()
    state = np.array([[[0.0, 0.0, 0.5, 0.3, 0.2]]])  # (W, F, 5): full speed, turning
    for _ in range(30):
        u = braking_inputs(state, p.dt_s, p.a_max_mps2, p.beta_max_radps2)
        assert np.all(np.abs(u[..., 0]) <= p.a_max_mps2) and np.all(
            np.abs(u[..., 1]) <= p.beta_max_radps2
        )
        state = unicycle_step(state, u, p.dt_s)
    assert state[0, 0, 2] == pytest.approx(0.0, abs=1e-12)
    assert state[0, 0, 4] == pytest.approx(0.0, abs=1e-12)
