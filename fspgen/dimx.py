"""Dim-X: share one leg-level policy across every leg (paper §III-D, DESIGN.md contract 2).

The leg-centric observation of leg i has 20 values::

    [sin(omega * t + phi_i), hull(4), leg_i(5), lidar(10)]

and the global action is the per-leg actions concatenated in leg order. Both
directions are single numpy gathers, with no Python loop over legs, because the
evaluator calls them once per step for every policy in a batch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .errors import FspgenError

LEG_OBS_DIM = 20
LEG_ACT_DIM = 2
PATTERNS = ("alternating", "wave", "zero")
HULL_NAMES = ("hull_angle", "hull_angvel", "hull_vx", "hull_vy")
LEG_NAMES = ("hip_angle", "hip_speed", "knee_angle", "knee_speed", "contact")
LIDAR_NAMES = tuple(f"lidar{i}" for i in range(10))
LEG_INPUT_NAMES = ("clock", *HULL_NAMES, *LEG_NAMES, *LIDAR_NAMES)


def input_names(dimx: bool, legs: int) -> list[str]:
    """Readable name of every policy input s0, s1, ... (leg-centric with Dim-X, else the global obs)."""
    if dimx:
        return list(LEG_INPUT_NAMES)
    return ["clock", *HULL_NAMES, *(f"{n}_{i}" for i in range(legs) for n in LEG_NAMES), *LIDAR_NAMES]


def input_group(name: str) -> str:
    """clock / hull / leg / lidar: the sensor an input comes from."""
    if name == "clock":
        return "clock"
    if name.startswith("hull"):
        return "hull"
    return "lidar" if name.startswith("lidar") else "leg"


def phase_pattern(pattern: str | Sequence[float], legs: int) -> np.ndarray:
    """Per-leg phase offsets in radians, from a pattern name or an explicit list.

    ``alternating``: 0, pi, 0, pi, ... (the two legs of a pair in anti-phase);
    ``wave``: 2*pi*i/N (a travelling wave along the body); ``zero``: all in phase.
    """
    if isinstance(pattern, str):
        if pattern == "alternating":
            return np.where(np.arange(legs) % 2 == 0, 0.0, math.pi)
        if pattern == "wave":
            return 2 * math.pi * np.arange(legs) / legs
        if pattern == "zero":
            return np.zeros(legs)
        raise FspgenError(f"unknown phase pattern {pattern!r}; use one of {PATTERNS} or a list of {legs} numbers")
    phases = np.asarray(pattern, dtype=np.float64)
    if phases.shape != (legs,):
        raise FspgenError(f"phases must have one value per leg ({legs}), got {phases.size}")
    if not np.all(np.isfinite(phases)):
        raise FspgenError("phases must be finite numbers")
    return phases


def _leg_index(legs: int) -> np.ndarray:
    """Gather index mapping a global observation to the (legs, 20) leg-centric matrix.

    Column 0 is filled with the clock afterwards; the index there is a placeholder.
    """
    idx = np.empty((legs, LEG_OBS_DIM), dtype=np.intp)
    idx[:, 0] = 0
    idx[:, 1:5] = np.arange(1, 5)
    idx[:, 5:10] = 5 + 5 * np.arange(legs)[:, None] + np.arange(5)
    idx[:, 10:20] = 5 + 5 * legs + np.arange(10)
    return idx


class DimX:
    """The leg-centric transform for one walker size and one set of phases."""

    def __init__(self, legs: int, omega: float, phases: Sequence[float] | np.ndarray, period: int | None = None):
        self.legs = legs
        self.omega = float(omega)
        self.period = period
        self.phases = phase_pattern(phases, legs) if isinstance(phases, str) else np.asarray(phases, np.float64)
        if self.phases.shape != (legs,):
            raise FspgenError(f"phases must have one value per leg ({legs}), got {self.phases.size}")
        self._index = _leg_index(legs)

    def clock(self, t: int | np.ndarray) -> np.ndarray:
        """sin(omega * t + phi_i) per leg; t is reduced modulo the period when one is known."""
        t = np.asarray(t)
        if self.period is not None:
            t = t % self.period
        return np.sin(self.omega * t[..., None] + self.phases)

    def leg_obs(self, obs: np.ndarray, t: int | np.ndarray) -> np.ndarray:
        """(..., obs_dim) global observations -> (..., legs, 20) leg-centric observations."""
        out = np.asarray(obs, dtype=np.float64)[..., self._index]
        out[..., 0] = self.clock(t)
        return out

    @staticmethod
    def global_action(leg_actions: np.ndarray) -> np.ndarray:
        """(..., legs, 2) per-leg actions -> (..., 2*legs) in [hip_0, knee_0, hip_1, ...] order."""
        leg_actions = np.asarray(leg_actions)
        return leg_actions.reshape(*leg_actions.shape[:-2], -1)
