"""Steps per second of MultiLegWalker for 2…128 legs next to gymnasium's BipedalWalker-v3.

Both run the same hand-written gait actions (so the walkers are moving and Box2D
is awake) from the same seeds, without gymnasium wrappers. This machine's speed
drifts by ±25 % over seconds, so the stock env and the 2-leg walker are timed in
alternating rounds and each reports its best round (the least disturbed one).
Usage:
    python bench/env_speed.py [--steps 3000] [--rounds 5]
"""

import argparse
import time

import gymnasium as gym
import numpy as np

from fspgen.envs import MultiLegWalker
from fspgen.gaits import hand_gait


def steps_per_second(env, policy, steps: int) -> float:
    obs, _ = env.reset(seed=0)
    t_env = 0.0
    done = 0
    seed = 0
    while done < steps:
        act = policy.act(np.concatenate([[0.0], obs]) if obs.shape[0] == policy.obs_dim - 1 else obs, done)
        act = act.astype(np.float32)
        t0 = time.perf_counter()
        obs, _, term, _, _ = env.step(act)
        t_env += time.perf_counter() - t0
        done += 1
        if term:
            seed += 1
            t0 = time.perf_counter()
            obs, _ = env.reset(seed=seed)
            t_env += time.perf_counter() - t0
    return steps / t_env


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    stock_env, ours_env = gym.make("BipedalWalker-v3").unwrapped, MultiLegWalker(legs=2)
    stock = ours2 = 0.0
    for _ in range(args.rounds):
        stock = max(stock, steps_per_second(stock_env, hand_gait(2), args.steps))
        ours2 = max(ours2, steps_per_second(ours_env, hand_gait(2), args.steps))
    print(f"{'env':28s} {'steps/s':>10s} {'us/step':>9s} {'vs stock':>9s}")
    print(f"{'BipedalWalker-v3 (stock)':28s} {stock:10.0f} {1e6 / stock:9.1f} {1.0:9.2f}")
    for legs in (2, 4, 8, 16, 32, 64, 128):
        sps = ours2 if legs == 2 else steps_per_second(MultiLegWalker(legs=legs), hand_gait(legs),
                                                         max(args.steps * 2 // legs, 300))
        print(f"{f'MultiLegWalker legs={legs}':28s} {sps:10.0f} {1e6 / sps:9.1f} {sps / stock:9.2f}")


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("env_speed.py", main))
