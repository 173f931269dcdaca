"""What a trainer maximises, and what picks the policy a user gets: shared by every method."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..spec import FALL_REWARD

if TYPE_CHECKING:
    from .evaluator import Result

OBJECTIVES = ("walk", "return", "progress", "distance", "return30", "upright")
SOFT_FALL_REWARD = -30.0
"""``return30``: the env's return with a fall costing 30 instead of 100 (ARS on linear laws learns to walk
with it where the full penalty makes standing still the optimum and no penalty rewards lunging)."""
CONFIRM_EPISODES = 24
CONFIRM_HELP = ("more held-out episodes that a candidate beating the best on the --validate-episodes must also "
                "pass; it is judged on all of them (0: none; see train/selection.py)")
FALL_COST_M = 50.0
"""Selection under ``walk``: a held-out episode that falls counts as -50 m instead of its distance."""


def objective(results: "list[Result]", kind: str) -> np.ndarray:
    """Per-policy score the trainer maximises (see --objective)."""
    if kind == "walk":
        return np.array([r.distance * (1.0 - 0.5 * r.falls) for r in results])
    if kind == "distance":
        return np.array([r.distance for r in results])
    if kind == "upright":  # the held-out selection's score (a fall costs 50 m), as a training objective
        return selection_score(results, "walk")
    if kind == "progress":
        return np.array([r.ret - FALL_REWARD * r.falls for r in results])
    if kind == "return30":
        return np.array([r.ret + (SOFT_FALL_REWARD - FALL_REWARD) * r.falls for r in results])
    return np.array([r.ret for r in results])


def selection_score(results: "list[Result]", kind: str) -> np.ndarray:
    """Held-out score that picks policy.json: the objective, with falls made costly under ``walk``.

    The search may trade a fall for distance (it needs the gradient from walkers that fall), the
    policy a user gets should not: with the objective's halving, a 65 m gait that fell in 16 of
    100 episodes beat every upright one (8 legs). Result holds means, so a falling episode's
    distance is approximated by the mean distance.
    """
    if kind != "walk":
        return objective(results, kind)
    return np.array([r.distance - (r.distance + FALL_COST_M) * r.falls for r in results])
