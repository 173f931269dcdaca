"""``fspgen eval``: the paper's Table I measure, distance in 1000 steps over many episodes."""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from .envs import MAX_EPISODE_STEPS
from .policy import Policy
from .rollout import rollout


def evaluate_policy(policy: Policy, episodes: int = 100, seed: int = 1000, steps: int = MAX_EPISODE_STEPS,
                    progress: bool = True) -> dict:
    """Mean ± std of distance and return over ``episodes`` seeded episodes."""
    from .errors import FspgenError

    if episodes < 1:
        raise FspgenError(f"--episodes must be at least 1, got {episodes}")
    env = policy.make_env()
    dist, rets, falls = [], [], 0
    for k in tqdm(range(episodes), desc="eval", disable=not progress, leave=False):
        ep = rollout(env, policy.act, seed=seed + k, steps=steps)
        dist.append(ep.distance)
        rets.append(ep.ret)
        falls += ep.fell
    d, r = np.array(dist), np.array(rets)
    return {"episodes": episodes, "steps": steps, "distance_mean": float(d.mean()), "distance_std": float(d.std()),
            "return_mean": float(r.mean()), "return_std": float(r.std()), "falls": falls}
