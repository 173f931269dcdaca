"""Running a policy in its environment: the one rollout loop behind eval, verify and tests."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .envs import MAX_EPISODE_STEPS

Controller = Callable[[np.ndarray, int], np.ndarray]
"""(raw observation, step counter t) -> global action."""
SATURATED = 0.99
"""An action at or past this magnitude drives its motor at (nearly) full torque: the env's motors take
min(|a|, 1) as the fraction of their torque, and the benchmark's return charges that fraction."""


@dataclass
class Episode:
    distance: float
    ret: float
    steps: int
    fell: bool
    effort: float = 0.0       # mean torque fraction, |action| clipped to 1, over motors and steps
    saturated: float = 0.0    # share of motor-steps at full torque (|action| >= SATURATED)
    observations: list[np.ndarray] = field(default_factory=list)
    actions: list[np.ndarray] = field(default_factory=list)


def rollout(env, controller: Controller, seed: int, steps: int = MAX_EPISODE_STEPS, record: bool = False,
            frames: list | None = None, frame_every: int = 2) -> Episode:
    """One episode of at most ``steps`` steps; ends early on a fall or at the terrain's end."""
    obs, info = env.reset(seed=seed)
    ep = Episode(distance=0.0, ret=0.0, steps=0, fell=False)
    effort, saturated = 0.0, 0
    for t in range(steps):
        act = controller(obs, env.t)
        torque = np.minimum(np.abs(np.nan_to_num(np.asarray(act, dtype=np.float64))), 1.0)
        effort += float(torque.mean())
        saturated += int(np.count_nonzero(torque >= SATURATED))
        if record:
            ep.observations.append(obs)
            ep.actions.append(np.asarray(act, dtype=np.float64))
        if frames is not None and t % frame_every == 0:
            frames.append(env.render())
        obs, reward, terminated, _, info = env.step(act)
        ep.ret += reward
        ep.steps = t + 1
        if terminated:
            ep.fell = env.fell
            break
    ep.distance = info["distance"]
    ep.effort = effort / max(ep.steps, 1)
    ep.saturated = saturated / max(ep.steps * env.action_space.shape[0], 1)
    return ep
