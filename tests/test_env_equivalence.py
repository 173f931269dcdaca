"""legs=2 *is* gymnasium's BipedalWalker-v3: same seed, same actions -> same obs[1:], reward, termination."""

import math

import gymnasium as gym
import numpy as np
import pytest

from fspgen.envs import MultiLegWalker
from fspgen.gaits import hand_gait


def _compare(stock, mine, seed: int, actions) -> int:
    so, _ = stock.reset(seed=seed)
    mo, _ = mine.reset(seed=seed)
    assert np.array_equal(so, mo[1:])
    steps = 0
    for t in range(1000):
        a = actions(t, mo)
        so, sr, st, _, _ = stock.step(a)
        mo, mr, mt, _, _ = mine.step(a)
        assert np.array_equal(so, mo[1:]), f"seed {seed} step {t}: obs differ"
        assert sr == mr, f"seed {seed} step {t}: reward {sr} != {mr}"
        assert st == mt
        steps += 1
        if st:
            break
    return steps


def test_equivalent_to_bipedal_walker_v3_over_many_resets():
    stock = gym.make("BipedalWalker-v3").unwrapped
    mine = MultiLegWalker(legs=2)
    gait = hand_gait(2)
    rng = np.random.default_rng(0)
    total = 0
    # one env instance across resets: the world's destroy/rebuild order must match too
    for seed in range(4):
        total += _compare(stock, mine, seed, lambda t, o: gait.act(o, mine.t).astype(np.float32))
        total += _compare(stock, mine, 100 + seed, lambda t, o: rng.uniform(-1.2, 1.2, 4).astype(np.float32))
        total += _compare(stock, mine, 200 + seed, lambda t, o: np.array(
            [math.sin(0.1 * t), 0.6 * math.cos(0.1 * t), -math.sin(0.1 * t), -0.6 * math.cos(0.1 * t)]))
    assert total > 2500  # long episodes were compared, not only early falls


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_reward_precision_follows_the_action_dtype(dtype):
    stock = gym.make("BipedalWalker-v3").unwrapped
    mine = MultiLegWalker(legs=2)
    stock.reset(seed=7)
    mine.reset(seed=7)
    a = np.array([0.3, -0.7, 0.91, 1.4], dtype=dtype)
    for _ in range(20):
        assert stock.step(a)[1] == mine.step(a)[1]


def test_fresh_world_episodes_depend_only_on_the_seed():
    gait = hand_gait(2)
    env = MultiLegWalker(legs=2, fresh_world=True)
    first = [_run(env, gait, s) for s in (5, 6, 5)]
    assert first[0] == first[2]
    stock_first = gym.make("BipedalWalker-v3").unwrapped
    assert _compare(stock_first, MultiLegWalker(legs=2, fresh_world=True), 6,
                    lambda t, o: np.full(4, 0.3, dtype=np.float32)) > 0


def _run(env, gait, seed):
    obs, _ = env.reset(seed=seed)
    out = []
    for _ in range(200):
        obs, r, term, _, _ = env.step(gait.act(obs, env.t))
        out.append(r)
        if term:
            break
    return out
