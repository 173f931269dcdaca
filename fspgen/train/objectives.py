"""What a trainer maximises, and what picks the policy a user gets: shared by every method."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..envs.terrain import SCALE, TERRAIN_GRASS, TERRAIN_LENGTH, TERRAIN_STARTPAD, TERRAIN_STEP
from ..spec import FALL_REWARD, MAX_EPISODE_STEPS, PROGRESS_REWARD

if TYPE_CHECKING:
    from .evaluator import Result

OBJECTIVES = ("walk", "return", "progress", "distance", "return30", "upright", "course")
FIT_OBJECTIVES = OBJECTIVES + ("steady",)
"""What the polish may maximise besides: ``steady`` reads the inputs' moments, which only ARS rollouts carry."""
SOFT_FALL_REWARD = -30.0
"""``return30``: the env's return with a fall costing 30 instead of 100 (ARS on linear laws learns to walk
with it where the full penalty makes standing still the optimum and no penalty rewards lunging)."""
COURSE_M = (TERRAIN_LENGTH - TERRAIN_GRASS - TERRAIN_STARTPAD / 2) * TERRAIN_STEP
COURSE_STEPS = 1600
"""``course``: BipedalWalker-v3's course, start to finish (84 m), and its step limit."""
PROGRESS_PER_M = PROGRESS_REWARD / SCALE
"""The env's reward for a metre of progress (its shaping, ``spec.PROGRESS_REWARD * x / SCALE``)."""
CONFIRM_EPISODES = 24
POLISH_CONFIRM_EPISODES = 56
"""FSP's polish confirms on 56 (commit f0d1af4): with 8 + 24 held-out episodes a 2-leg polish picked an iterate with
0 falls in 32 that fell in 12 of 100 evaluation episodes; of 20 confirmed iterates that fall in 10 % of episodes,
one passes 32 episodes unfallen with probability 0.50 (1 - (1 - 0.9^32)^20), 64 episodes with 0.02. The search
keeps 24: its candidates differ by far more than a fall rate, and 56 there tripled a short run's iterations."""
AUDIT_FINALISTS, AUDIT_EPISODES = 4, 64
"""The polish's audit (train/selection.py): its 4 best confirmed candidates run 64 fresh episodes each, so the
pick is judged on 128 held-out episodes of which half no choice has seen. From 16 legs on the default is fewer
(an episode costs more; ``FSP_BUDGETS``), so that the audit stays about a tenth of a default run."""
CONFIRM_HELP = ("more held-out episodes that a candidate beating the best on the --validate-episodes must also "
                "pass; it is judged on all of them (0: none; see train/selection.py)")
PITCH_WEIGHT = 0.5
"""``steady``: the ``walk`` score times ``1 - 0.5 * (the hull's mean squared pitch in rad²)`` (input s1).

A fall is a rare event (2-leg polish iterates fall in ~10 % of episodes, mid-episode, with early pitch
statistics no different from upright episodes): one rollout per candidate tells ARS little about it.
The hull's pitch is a dense signal every rollout carries: the 2-leg gaits pitch 0.55 rad RMS and fall
when it passes ~1.3 rad, so a gait that pitches less has more margin. Relative, not in metres: an absolute
20 m per rad² (the same charge at 40 m) kept a 4-leg polish that started from a 3 m shuffle from climbing
(`make demo`: 3.6 m against 21.2 m with ``walk``)."""
PITCH_INPUT = 1
"""The Dim-X input of the hull's pitch (``s1``)."""
FALL_COST_M = 50.0
"""Selection under ``walk``: a held-out episode that falls counts as -50 m instead of its distance (the
default of the DSP, linear and NN trainers, and the ``upright`` objective)."""
SELECTION_FALL_COST_M = 200.0
"""FSP's held-out selection in the polish (``--fall-cost``; the search keeps 50 m, where every early walker
falls and 200 m would crown a standing policy): with 50 m, a 40 m gait falling in 2 of 32 held-out episodes
beats an upright 34 m one, and such picks fell in 12-13 of 100 evaluation episodes (2 legs); at 200 m one
fall in 32 costs a 40 m gait 7.5 m."""


def objective(results: "list[Result]", kind: str) -> np.ndarray:
    """Per-policy score the trainer maximises (see --objective)."""
    if kind == "walk":
        return np.array([r.distance * (1.0 - 0.5 * r.falls) for r in results])
    if kind == "distance":
        return np.array([r.distance for r in results])
    if kind == "upright":  # the held-out selection's score (a fall costs 50 m), as a training objective
        return selection_score(results, "walk")
    if kind == "steady":
        pitch = np.array([mean_square(r, PITCH_INPUT) for r in results])
        return objective(results, "walk") * np.maximum(0.0, 1.0 - PITCH_WEIGHT * pitch)
    if kind == "progress":
        return np.array([r.ret - FALL_REWARD * r.falls for r in results])
    if kind == "course":
        return np.array([course_return(r) for r in results])
    if kind == "return30":
        return np.array([r.ret + (SOFT_FALL_REWARD - FALL_REWARD) * r.falls for r in results])
    return np.array([r.ret for r in results])


def course_return(result: "Result") -> float:
    """The return the gait would score on BipedalWalker-v3's course (``COURSE_M`` within ``COURSE_STEPS``) at the
    pace and the charge per step (torque and posture: the progress reward minus the return) of its episodes.

    Why: BipedalWalker-v3 is scored over its 1600 steps, and a gait that finishes earns the course's full progress
    reward, so its score is that reward minus the torque it spends *per metre*. Over a fixed 1000-step episode the
    return rewards pace instead: of two side laws, the one that walked 61 m a thousand steps for a return of 216 scored
    297 on the stock env, the 55 m one with a return of ~203 scored 308. The projection reads off the same episodes
    (the 61 m gait projects to 297.5). A falling episode is scored at the episodes' mean return (a Result holds means),
    an upright one as projected; a record without its steps (an older checkpoint's) is taken to have run full episodes.
    """
    per_episode = max(1.0, result.steps / result.episodes if result.steps else MAX_EPISODE_STEPS)
    upright = result.ret - FALL_REWARD * result.falls
    charge = max(0.0, PROGRESS_PER_M * result.distance - upright) / per_episode
    pace = result.distance / per_episode
    if pace * COURSE_STEPS >= COURSE_M:
        finish = PROGRESS_PER_M * COURSE_M - charge * COURSE_M / pace
    else:
        finish = (PROGRESS_PER_M * pace - charge) * COURSE_STEPS
    return (1.0 - result.falls) * finish + result.falls * result.ret


def mean_square(result: "Result", index: int) -> float:
    """Mean of input ``index`` squared over the rows a policy read (the Result must carry moments)."""
    m = result.moments
    if not m:
        raise ValueError("the steady objective needs the inputs' moments (the ARS scorer collects them)")
    n = (len(m) - 1) // 2
    return m[1 + n + index] / max(m[0], 1.0)


def selection_score(results: "list[Result]", kind: str, fall_cost: float = FALL_COST_M) -> np.ndarray:
    """Held-out score that picks policy.json: the objective, with falls made costly under ``walk``.

    The search may trade a fall for distance (it needs the gradient from walkers that fall), the
    policy a user gets should not: with the objective's halving, a 65 m gait that fell in 16 of
    100 episodes beat every upright one (8 legs). Result holds means, so a falling episode's
    distance is approximated by the mean distance.
    """
    if kind != "walk":
        return objective(results, kind)
    return np.array([r.distance - (r.distance + fall_cost) * r.falls for r in results])
