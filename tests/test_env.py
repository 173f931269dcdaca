"""The walker family: every leg count builds, steps, renders, and walks under the hand-written gait."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import fspgen
from fspgen import FspgenError, MultiLegWalker
from fspgen.envs.body import body_length
from fspgen.envs.render import view_width
from fspgen.gaits import hand_gait
from fspgen.rollout import rollout

LEG_COUNTS = [2, 4, 8, 16, 32, 64, 128]


@pytest.mark.parametrize("legs", LEG_COUNTS)
def test_hand_written_gait_walks_forward(legs):
    policy = hand_gait(legs)
    env = policy.make_env()
    ep = rollout(env, policy.act, seed=3)
    assert ep.distance > 3.0, f"{legs} legs moved only {ep.distance:.2f} m in {ep.steps} steps"
    assert env.observation_space.shape == (15 + 5 * legs,)
    assert env.action_space.shape == (2 * legs,)


@pytest.mark.parametrize("legs", [2, 8, 128])
def test_render_draws_every_leg(legs):
    env = MultiLegWalker(legs=legs, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    leg_pixels = np.all(frame == (178, 101, 152), axis=-1) | np.all(frame == (128, 51, 102), axis=-1)
    columns = np.nonzero(leg_pixels.any(axis=0))[0]
    # the legs span the whole body: from the front pair to the last pair
    span_m = (columns.max() - columns.min()) * view_width(legs) / frame.shape[1]
    assert span_m >= body_length(legs)


@pytest.mark.parametrize("legs", LEG_COUNTS)
def test_passes_gymnasium_env_checker(legs):
    check_env(MultiLegWalker(legs=legs), skip_render_check=True)


def test_registered_with_time_limit_and_layout():
    import gymnasium as gym

    env = gym.make(fspgen.ENV_ID, legs=4)
    obs, info = env.reset(seed=1)
    assert env.spec.max_episode_steps == 1000
    assert obs[0] == 0.0 and info["distance"] == pytest.approx(0.0, abs=0.05)
    raw = env.unwrapped
    for t in range(1, 5):
        obs, *_ = env.step(np.zeros(8, dtype=np.float32))
        assert obs[0] == pytest.approx(np.sin(raw.omega * t), abs=1e-7)
    lidar = obs[5 + 5 * 4:]
    assert lidar.shape == (10,) and np.all((lidar > 0) & (lidar <= 1))
    assert set(obs[[9, 14, 19, 24]]) <= {0.0, 1.0}  # contact flags


def test_clock_is_exact_modulo_the_period():
    env = MultiLegWalker(legs=2, period=50)
    env.reset(seed=0)
    env.t = 10 ** 12 + 7
    obs, *_ = env.step(np.zeros(4))
    assert obs[0] == np.float32(np.sin(2 * np.pi / 50 * 8))


@pytest.mark.parametrize("legs", [0, 1, 3, 130, 2.0, "4", True])
def test_impossible_leg_counts_are_refused(legs):
    with pytest.raises(FspgenError, match="legs must be"):
        MultiLegWalker(legs=legs)


def test_per_pair_torque_cost_is_identical_at_two_legs_and_scaled_above():
    a2 = np.full(4, 0.5)
    r = [MultiLegWalker(legs=2, torque_cost=c) for c in ("sum", "per_pair")]
    for env in r:
        env.reset(seed=0)
    assert r[0].step(a2)[1] == r[1].step(a2)[1]
    e_sum, e_pair = MultiLegWalker(legs=8), MultiLegWalker(legs=8, torque_cost="per_pair")
    e_sum.reset(seed=0)
    e_pair.reset(seed=0)
    a8 = np.full(16, 1.0)
    assert e_sum.step(a8)[1] < e_pair.step(a8)[1]


def test_bodies_scale_the_load_per_leg():
    d2, d16 = MultiLegWalker(legs=2).describe(), MultiLegWalker(legs=16).describe()
    assert d16["hull_mass_kg"] == pytest.approx(8 * d2["hull_mass_kg"], rel=1e-3)
    assert d16["leg_mass_kg"] == pytest.approx(8 * d2["leg_mass_kg"], rel=1e-3)
    assert d16["terrain_steps"] > d2["terrain_steps"] == 200


def test_runway_outlasts_a_fast_walker_and_keeps_the_stock_course():
    """From 4 legs on, the course is 3x the stock one; the first part and the push are unchanged."""
    from fspgen.envs import terrain as T

    env = MultiLegWalker(legs=16)
    env.reset(seed=3)
    assert env.finish_x - env.init_x > 250  # a 16-leg walker covers ~90 m in 1000 steps
    assert env.terrain.x[-1] >= env.finish_x
    rng = np.random.default_rng(0)
    short = T.generate_terrain(np.random.default_rng(0), env.terrain_length, env.startpad)
    long = T.generate_terrain(rng, env.terrain_length, env.startpad)
    rng.uniform()  # the push is drawn before the extension
    long.extend(rng, 400)
    assert long.x[:len(short.x)] == short.x and long.y[:len(short.y)] == short.y
    assert len(long.x) == len(short.x) + 400 and long.x[-1] == pytest.approx((len(long.x) - 1) * T.TERRAIN_STEP)
    assert MultiLegWalker(legs=2).runway_extension == 0  # the stock course at 2 legs


def test_rollout_reports_the_torque_the_motors_spend():
    """Effort is min(|a|, 1) averaged over motors and steps (what the env's motors apply and the return charges);
    saturated counts motor-steps at full torque. A NaN action is refused by the env in one line."""
    from fspgen.envs import MultiLegWalker
    from fspgen.rollout import rollout

    env = MultiLegWalker(legs=2)
    half = rollout(env, lambda obs, t: np.full(4, -0.5), seed=0, steps=20)
    assert half.effort == pytest.approx(0.5) and half.saturated == 0
    mixed = rollout(env, lambda obs, t: np.array([3.0, -2.0, 0.25, 0.0]), seed=0, steps=20)
    assert mixed.effort == pytest.approx(2.25 / 4) and mixed.saturated == pytest.approx(0.5)
    env.reset(seed=0)
    with pytest.raises(FspgenError, match=r"action has NaN at \[2\]"):
        env.step(np.array([0.0, 0.0, np.nan, 0.0]))
