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
    """Mean ± std of distance and return over ``episodes`` seeded episodes, and the effort it costs the motors
    (the mean torque fraction and the share of saturated motor-steps: a gait that walks far at full torque
    burns its motors and, at 2 legs, loses BipedalWalker-v3's return to the torque charge).

    ``fresh_world`` (default: the env's, which reuses one Box2D world at 2 legs as BipedalWalker-v3 does):
    with True every episode gets a new world, so its outcome depends on (policy, seed) alone and equals what
    the training evaluator saw; with one reused world the broad-phase carries state from the episodes before,
    a small change of the physics that a marginally stable 2-leg gait can feel (docs/notebook.md, Results)."""
    from .errors import FspgenError

    if episodes < 1:
        raise FspgenError(f"--episodes must be at least 1, got {episodes}")
    env = policy.make_env(fresh_world=fresh_world)
    dist, rets, falls, effort, saturated = [], [], 0, [], []
    for k in tqdm(range(episodes), desc="eval", disable=not progress, leave=False):
        ep = rollout(env, policy.act, seed=seed + k, steps=steps)
        dist.append(ep.distance)
        rets.append(ep.ret)
        falls += ep.fell
        effort.append(ep.effort)
        saturated.append(ep.saturated)
    d, r = np.array(dist), np.array(rets)
    return {"episodes": episodes, "steps": steps, "fresh_world": env.fresh_world, "distance_mean": float(d.mean()), "distance_std": float(d.std()),
            "return_mean": float(r.mean()), "return_std": float(r.std()), "falls": falls,
            "effort_mean": float(np.mean(effort)), "saturated": float(np.mean(saturated)), **policy_size(policy)}


def policy_size(policy) -> dict:
    """How big the controller is, reported beside every distance: tokens per expression (as stored in the
    policy file) for a symbolic policy, weights for a network."""
    if hasattr(policy, "expressions"):
        return {"tokens": [len(e) for e in policy.expressions], "weights": None}
    return {"tokens": None, "weights": int(policy.parameters)}


def size_text(result: dict) -> str:
    """``96+95 tokens`` or ``133,764 weights``."""
    if result.get("tokens"):
        return "+".join(map(str, result["tokens"])) + " tokens"
    return f"{result['weights']:,} weights" if result.get("weights") is not None else "size unknown"
