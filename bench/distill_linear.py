"""Can a linear law imitate a trained network on BipedalWalker-v3? DAgger into a = o·W + b, on the stock env.

The 2-leg benchmark's published closed-form solution is linear; the trained TD3 actor (``exports/nn-legs2``)
solves it nearly. If a linear law fitted to the actor's actions walked like it, the actor would be a teacher
for the symbolic search (behaviour data for its structures). This measures that: the teacher's own episodes
give the first data; each round refits W, b by ridge regression, rolls the student out (the teacher acting
with probability beta, halved every round: DAgger), labels every visited state with the teacher's action,
and scores the student alone on the evaluation seeds (stock return, steps, fall, mean |action|).

Usage:
    python bench/distill_linear.py exports/nn-legs2/policy.json [--rounds 8] [--episodes 4] [--eval 5]
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import gymnasium as gym
import numpy as np

from fspgen.policy import load_policy
from fspgen.spec import DEFAULT_PERIOD, EVAL_SEED, clock

Controller = Callable[[np.ndarray, int], np.ndarray]


def episode(env, act: Controller, teacher: Controller, seed: int, beta: float = 0.0,
            rng: np.random.Generator | None = None) -> tuple[list, list, float, int, bool, float]:
    """(states, teacher actions, return, steps, fell, mean |action|) of one stock episode."""
    obs, _ = env.reset(seed=seed)
    states, labels, total, t, effort = [], [], 0.0, 0, 0.0
    while True:
        label = teacher(obs, t)
        states.append(obs.copy())
        labels.append(label)
        a = label if rng is not None and rng.random() < beta else np.clip(act(obs, t), -1, 1)
        effort += float(np.abs(a).mean())
        obs, reward, terminated, truncated, _ = env.step(np.asarray(a, np.float32))
        total += float(reward)
        t += 1
        if terminated or truncated:
            return states, labels, total, t, reward == -100, effort / t


def ridge(states: list, labels: list, lam: float = 1e-3) -> np.ndarray:
    x = np.hstack([np.asarray(states), np.ones((len(states), 1))])
    return np.linalg.solve(x.T @ x + lam * np.eye(x.shape[1]), x.T @ np.asarray(labels))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("teacher", help="a 2-leg policy.json of any kind (a network's, typically)")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--episodes", type=int, default=4, help="student episodes a round")
    ap.add_argument("--eval", type=int, default=5, help="evaluation episodes a round, from seed 1000")
    args = ap.parse_args()
    policy = load_policy(args.teacher)
    if policy.legs != 2:
        raise SystemExit(f"{args.teacher}: a {policy.legs}-leg policy; BipedalWalker-v3 has 2 legs")

    def teacher(obs: np.ndarray, t: int) -> np.ndarray:
        return np.clip(policy.act(np.array([clock(t, DEFAULT_PERIOD), *obs]), t), -1, 1)

    env = gym.make("BipedalWalker-v3")
    rng = np.random.default_rng(0)
    states, labels = [], []
    for k in range(args.episodes):
        s, a, ret, steps, fell, effort = episode(env, teacher, teacher, 10 + k)
        states += s
        labels += a
        print(f"teacher: return {ret:.1f}, {steps} steps, fell {fell}, |a| {effort:.2f}")
    for r in range(args.rounds):
        w = ridge(states, labels)

        def student(obs: np.ndarray, t: int, w: np.ndarray = w) -> np.ndarray:  # noqa: ARG001
            return np.append(obs, 1.0) @ w

        for k in range(args.episodes):
            s, a, *_ = episode(env, student, teacher, 100 * r + k, beta=0.5 ** (r + 1), rng=rng)
            states += s
            labels += a
        scores = [episode(env, student, teacher, EVAL_SEED + k)[2:] for k in range(args.eval)]
        rets = np.array([x[0] for x in scores])
        print(f"round {r}: {len(states)} states; student return {rets.mean():.1f} ± {rets.std():.1f}, "
              f"falls {sum(x[2] for x in scores)}/{args.eval}, mean steps {np.mean([x[1] for x in scores]):.0f}, "
              f"|a| {np.mean([x[3] for x in scores]):.2f}", flush=True)


if __name__ == "__main__":
    main()
