"""Dim-X: share one leg-level policy across every leg (paper §III-D, DESIGN.md contract 2).

The leg-centric observation of leg i has 20 values::

    [sin(omega * t + phi_i), hull(4), leg_i(5), lidar(10)]

and, for a run or policy that reads it, a 21st: the leg's side ``cos(phi_i)`` (``spec.SIDE``). The global
action is the per-leg actions concatenated in leg order. Both
directions are single numpy gathers, with no Python loop over legs, because the
evaluator calls them once per step for every policy in a batch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .errors import FspgenError
from .spec import (CLOCK, LEG_ACT_DIM, LEG_INPUT_NAMES, LEG_OBS_DIM, SIDE, clock_angle, input_group, input_names,
                   leg_gather_index, leg_side)

GAIT_PATTERNS = ("alternating", "wave", "zero")
"""The gait clocks: the patterns ``--phases learn`` picks from (``sides`` is a leg identity, not a gait clock)."""
PATTERNS = (*GAIT_PATTERNS, "sides")
__all__ = ["DimX", "GAIT_PATTERNS", "LEG_ACT_DIM", "LEG_INPUT_NAMES", "LEG_OBS_DIM", "PATTERNS", "input_group", "input_names",
           "phase_pattern"]


def phase_pattern(pattern: str | Sequence[float], legs: int) -> np.ndarray:
    """Per-leg phase offsets in radians, from a pattern name or an explicit list.

    ``alternating``: 0, pi, 0, pi, ... (the two legs of a pair in anti-phase);
    ``wave``: 2*pi*i/N (a travelling wave along the body); ``zero``: all in phase;
    ``sides``: +pi/2, -pi/2, +pi/2, ... With the still clock (``period`` = ``spec.MAX_PERIOD``) each leg's clock
    input is then a constant, +1 or -1 within 1e-4 over a 1600-step episode: the leg's side of the pair, which
    lets one shared law hold the two legs of a pair differently (the asymmetric gaits BipedalWalker-v3's light
    solutions use; docs/leg-identity-2026-12-18.md). With the 60-step clock it is ``alternating`` a quarter
    period on.
    """
    if isinstance(pattern, str):
        if pattern == "alternating":
            return np.where(np.arange(legs) % 2 == 0, 0.0, math.pi)
        if pattern == "wave":
            return 2 * math.pi * np.arange(legs) / legs
        if pattern == "zero":
            return np.zeros(legs)
        if pattern == "sides":
            return np.where(np.arange(legs) % 2 == 0, math.pi / 2, -math.pi / 2)
        raise FspgenError(f"unknown phase pattern {pattern!r}; use one of {PATTERNS} or a list of {legs} numbers")
    phases = np.asarray(pattern, dtype=np.float64)
    if phases.shape != (legs,):
        raise FspgenError(f"phases must have one value per leg ({legs}), got {phases.size}")
    if not np.all(np.isfinite(phases)):
        raise FspgenError("phases must be finite numbers")
    return phases


class DimX:
    """The leg-centric transform for one walker size and one set of phases; with ``side`` its rows carry the side
    input as a 21st value (a run that does not offer it keeps the 20-value rows it always had)."""

    def __init__(self, legs: int, period: int, phases: Sequence[float] | np.ndarray | str, side: bool = False):
        self.legs = legs
        self.period = period
        self.phases = phase_pattern(phases, legs) if isinstance(phases, str) else np.asarray(phases, np.float64)
        if self.phases.shape != (legs,):
            raise FspgenError(f"phases must have one value per leg ({legs}), got {self.phases.size}")
        self._index = leg_gather_index(legs)
        self.side = side
        if side:
            self._index = np.concatenate([self._index, np.full((legs, 1), CLOCK, dtype=np.intp)], axis=1)
            self._sides = np.array([leg_side(float(p)) for p in self.phases])

    def clock(self, t: int | np.ndarray) -> np.ndarray:
        """sin(omega * (t mod P) + phi_i) per leg."""
        return np.sin(clock_angle(np.asarray(t), self.period)[..., None] + self.phases)

    def leg_obs(self, obs: np.ndarray, t: int | np.ndarray) -> np.ndarray:
        """(..., obs_dim) global observations -> (..., legs, 20 or 21) leg-centric observations."""
        out = np.asarray(obs, dtype=np.float64)[..., self._index]
        out[..., CLOCK] = self.clock(t)
        if self.side:
            out[..., SIDE] = self._sides
        return out

    @staticmethod
    def global_action(leg_actions: np.ndarray) -> np.ndarray:
        """(..., legs, 2) per-leg actions -> (..., 2*legs) in [hip_0, knee_0, hip_1, ...] order."""
        leg_actions = np.asarray(leg_actions)
        return leg_actions.reshape(*leg_actions.shape[:-2], -1)
