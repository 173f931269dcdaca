"""``fspgen eval``: the paper's Table I measure, distance in 1000 steps over many episodes."""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from .envs import MAX_EPISODE_STEPS
from .policy import Policy
from .rollout import rollout
from .spec import EVAL_SEED


def evaluate_policy(policy: Policy, episodes: int = 100, seed: int = EVAL_SEED, steps: int = MAX_EPISODE_STEPS,
                    progress: bool = True, fresh_world: bool | None = None) -> dict:
    """Mean ± std of distance and return over ``episodes`` seeded episodes.

    ``fresh_world`` (default: the env's, which reuses one Box2D world at 2 legs as BipedalWalker-v3 does):
    with True every episode gets a new world, so its outcome depends on (policy, seed) alone and equals what
    the training evaluator saw; with one reused world the broad-phase carries state from the episodes before,
    a small change of the physics that a marginally stable 2-leg gait can feel (docs/notebook.md, Results)."""
    from .errors import FspgenError

    if episodes < 1:
        raise FspgenError(f"--episodes must be at least 1, got {episodes}")
    env = policy.make_env(fresh_world=fresh_world)
    dist, rets, falls = [], [], 0
    for k in tqdm(range(episodes), desc="eval", disable=not progress, leave=False):
        ep = rollout(env, policy.act, seed=seed + k, steps=steps)
        dist.append(ep.distance)
        rets.append(ep.ret)
        falls += ep.fell
    d, r = np.array(dist), np.array(rets)
    return {"episodes": episodes, "steps": steps, "fresh_world": env.fresh_world, "distance_mean": float(d.mean()), "distance_std": float(d.std()),
            "return_mean": float(r.mean()), "return_std": float(r.std()), "falls": falls}
