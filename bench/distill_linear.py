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
from pathlib import Path

import gymnasium as gym
import numpy as np
from stock_bipedal import Reference, episode

from fspgen.errors import FspgenError
from fspgen.spec import EVAL_SEED, clock


class Linear:
    """a = o·W + b on the stock observation, with the export's ``step`` interface (the clock slot ignored)."""

    def __init__(self, w: np.ndarray, period: int) -> None:
        self.w, self.PERIOD = w, period

    def step(self, t: int, obs: list[float]) -> list[float]:  # noqa: ARG002 - a linear law has no clock
        return (np.append(obs[1:], 1.0) @ self.w).tolist()


def labelled_episode(env, student: Linear, teacher: Reference, seed: int, beta: float,
                     rng: np.random.Generator) -> tuple[list, list, float, int, float]:
    """(stock observations, teacher actions, return, steps, mean |action|) of one episode, the teacher acting
    with probability ``beta``."""
    obs, _ = env.reset(seed=seed)
    states, labels, total, t, effort = [], [], 0.0, 0, 0.0
    while True:
        row = [clock(t, teacher.PERIOD), *map(float, obs)]
        label = teacher.step(t, row)
        states.append(obs.copy())
        labels.append(label)
        a = np.clip(np.asarray(label if rng.random() < beta else student.step(t, row), np.float32), -1, 1)
        effort += float(np.abs(a).mean())
        obs, reward, terminated, truncated, _ = env.step(a)
        total += float(reward)
        t += 1
        if terminated or truncated:
            return states, labels, total, t, effort / t


def ridge(states: list, labels: list, lam: float = 1e-3) -> np.ndarray:
    x = np.hstack([np.asarray(states), np.ones((len(states), 1))])
    return np.linalg.solve(x.T @ x + lam * np.eye(x.shape[1]), x.T @ np.asarray(labels))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("teacher", type=Path, help="a 2-leg policy.json of any kind (a network's, typically)")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--episodes", type=int, default=4, help="student episodes a round")
    ap.add_argument("--eval", type=int, default=5, help="evaluation episodes a round, from seed 1000")
    args = ap.parse_args()
    teacher = Reference(args.teacher)
    if teacher.policy.legs != 2:
        raise FspgenError(f"{args.teacher}: a {teacher.policy.legs}-leg policy; BipedalWalker-v3 has 2 legs")
    env = gym.make("BipedalWalker-v3")
    rng = np.random.default_rng(0)
    states, labels = [], []
    for k in range(args.episodes):
        s, a, ret, steps, effort = labelled_episode(env, Linear(np.zeros((25, 4)), teacher.PERIOD), teacher, 10 + k,
                                                    1.0, rng)
        states += s
        labels += a
        print(f"teacher: return {ret:.1f}, {steps} steps, |a| {effort:.2f}")
    for r in range(args.rounds):
        student = Linear(ridge(states, labels), teacher.PERIOD)
        for k in range(args.episodes):
            s, a, *_ = labelled_episode(env, student, teacher, 100 * r + k, 0.5 ** (r + 1), rng)
            states += s
            labels += a
        scores = [episode(env, student, EVAL_SEED + k) for k in range(args.eval)]
        rets = np.array([x[0] for x in scores])
        print(f"round {r}: {len(states)} states; student return {rets.mean():.1f} ± {rets.std():.1f}, "
              f"falls {sum(x[1] for x in scores)}/{args.eval}, mean steps {np.mean([x[3] for x in scores]):.0f}, "
              f"|a| {np.mean([x[4] for x in scores]):.2f}", flush=True)


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("distill_linear.py", main))
