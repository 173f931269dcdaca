"""TD3 on the walker, globally or with one actor shared by every leg.

``nn``: TD3 with an MLP policy on the global observation, rl-zoo's BipedalWalker-v3 hyper-parameters,
on Stable-Baselines3 (torch) or SBX (JAX): ``--engine``, ``engines.py``. ``nn-dimx``: the critic still sees
the global observation and action, the actor is one MLP applied to every leg's 20-value leg-centric row, built inside the actor from the global
observation (so the replay buffer stores each transition once, not once per leg); the env gets a
``cos(theta)`` channel so that the actor can form each leg's phase-shifted clock
``sin(theta + phi_i) = sin(theta) cos(phi_i) + cos(theta) sin(phi_i)``.

The run loop is the common one (``train/base.py``): one iteration is ``--chunk`` environment
steps; every ``--validate-every`` chunks the actor is exported to an NN policy and walked on the
held-out seeds, and the best by held-out score is policy.json. The checkpoint is torch tensors
only (weights, optimiser states, the filled part of the replay buffer, RNG states), loaded with
``weights_only=True``; the libraries' own zip formats are not used because loading them unpickles. A resumed
run continues from the checkpoint but restarts the episode it was in (Box2D's state is not saved),
so it is not bit-identical to an uninterrupted one.
"""

from __future__ import annotations

import collections
import math
import time
from dataclasses import asdict
from pathlib import Path

import gymnasium as gym
import numpy as np
from ... import __version__, spec
from ...dimx import PATTERNS, phase_pattern
from ...errors import FspgenError
from ...nn_policy import NNPolicy
from ...rollout import rollout
from ...reading import read_torch_checkpoint
from ..base import CHECKPOINT, Trainer
from ..objectives import selection_score
from ..selection import held_out_seeds
from ..streams import Stream
from .config import NNConfig
from .engines import engine_class

METRICS = ["iteration", "timesteps", "episode_return", "episode_distance", "episodes", "best_validation_return",
           "best_validation_distance", "best_validation_score", "validated", "seconds", "env_steps",
           "wall_seconds"]


class TD3Walker(gym.Wrapper):
    """The walker with a 1000-step limit, the distance of finished episodes, and (Dim-X) cos(theta)."""

    def __init__(self, env, period: int, with_cos: bool) -> None:
        super().__init__(env)
        self.period, self.with_cos = period, with_cos
        self.distances: collections.deque = collections.deque(maxlen=20)
        self.returns: collections.deque = collections.deque(maxlen=20)
        self.episodes = 0
        self._ret = 0.0
        self._t = 0
        if with_cos:
            low = np.append(env.observation_space.low, -1.0).astype(np.float32)
            high = np.append(env.observation_space.high, 1.0).astype(np.float32)
            self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)

    def _obs(self, obs):
        if not self.with_cos:
            return obs
        return np.append(obs, np.float32(math.cos(spec.clock_angle(self.env.unwrapped.t, self.period))))

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._ret, self._t = 0.0, 0
        return self._obs(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._t += 1
        self._ret += reward
        truncated = truncated or self._t >= spec.MAX_EPISODE_STEPS
        if terminated or truncated:
            self.distances.append(info["distance"])
            self.returns.append(self._ret)
            self.episodes += 1
        return self._obs(obs), reward, terminated, truncated, info


def _phases(text: str, legs: int) -> list[float]:
    if text in PATTERNS:
        return phase_pattern(text, legs).tolist()
    try:
        return phase_pattern([float(v) for v in text.split(",")], legs).tolist()
    except ValueError:
        raise FspgenError(f"--phases: {text!r} is neither a pattern nor a list of numbers") from None


class NNTrainer(Trainer):
    """One TD3 run in one run directory."""

    metrics = METRICS

    def __init__(self, config: NNConfig) -> None:
        super().__init__(config)
        from ...envs import MultiLegWalker

        c = self.config
        engine = engine_class(c.engine)
        self.phases = _phases(c.phases, c.legs) if c.dimx else None
        env = MultiLegWalker(legs=c.legs, period=c.period, torque_cost=c.torque_cost)
        self.walker = TD3Walker(env, c.period, with_cos=c.dimx)
        self.engine = engine(c, self.walker, self.phases)
        self.held_out = list(held_out_seeds(c.seed, Stream.SCREEN, c.validate_episodes))
        self.best: dict | None = None
        self.timesteps = 0

    # -- the actor as a policy file ----------------------------------------------------------------
    def actor_policy(self) -> NNPolicy:
        c = self.config
        weights, biases = self.engine.layers()
        return NNPolicy(legs=c.legs, weights=weights, biases=biases, dimx=c.dimx, phases=self.phases,
                        period=c.period, torque_cost=c.torque_cost)

    def _validate(self) -> dict:
        policy = self.actor_policy()
        env = policy.make_env(fresh_world=True)
        eps = [rollout(env, policy.act, seed=s) for s in self.held_out]
        from ..evaluator import Result

        res = Result(float(np.mean([e.ret for e in eps])), float(np.mean([e.distance for e in eps])),
                     sum(e.steps for e in eps), float(np.mean([e.fell for e in eps])), (), len(eps))
        return {"policy": policy, "result": res, "score": float(selection_score([res], "walk")[0])}

    # -- the run loop's hooks ---------------------------------------------------------------------
    def iterate(self) -> dict:
        c = self.config
        t0 = time.perf_counter()
        steps = min(c.chunk, c.timesteps - self.timesteps)
        self.timesteps = self.engine.learn(steps)
        self.iteration += 1
        validated = 0
        if self.iteration % c.validate_every == 0 or self.timesteps >= c.timesteps or self.best is None:
            v = self._validate()
            validated = 1
            if self.best is None or v["score"] > self.best["validation_score"]:
                self.best = {"policy": v["policy"].to_dict(), "validation_score": v["score"],
                             "validation_return": v["result"].ret, "validation_distance": v["result"].distance,
                             "iteration": self.iteration, "timesteps": self.timesteps}
                self.save_policy()
        w, b = self.walker, self.best
        return {"iteration": self.iteration, "timesteps": self.timesteps,
                "episode_return": float(np.mean(w.returns)) if w.returns else "",
                "episode_distance": float(np.mean(w.distances)) if w.distances else "", "episodes": w.episodes,
                "best_validation_return": b["validation_return"], "best_validation_distance": b["validation_distance"],
                "best_validation_score": b["validation_score"], "validated": validated,
                "seconds": time.perf_counter() - t0, "env_steps": steps}

    def done(self) -> str | None:
        return "timesteps done" if self.timesteps >= self.config.timesteps else None

    def progress(self) -> str:
        return f"{self.timesteps} of {self.config.timesteps} environment steps"

    def summary(self) -> list[str]:
        b = self.best
        if b is None:
            raise FspgenError("no policy was validated; raise --time-budget or --timesteps")
        return [f"{self.timesteps} environment steps ({self.iteration} chunks)",
                f"best: held-out {len(self.held_out)}×{spec.MAX_EPISODE_STEPS} steps: distance "
                f"{b['validation_distance']:.2f} m, return {b['validation_return']:.1f} -> {self.dir / 'policy.json'}"]

    # -- persistence ------------------------------------------------------------------------------
    def save_policy(self) -> None:
        c, b = self.config, self.best
        policy = NNPolicy.from_dict(b["policy"])
        policy.meta = {"method": c.method, "seed": c.seed, "timesteps": b["timesteps"], "iterations": self.iteration,
                       "best_iteration": b["iteration"], "validation_return": b["validation_return"],
                       "validation_distance": b["validation_distance"], "validation_episodes": c.validate_episodes,
                       **self.work_meta(), "timing": self.timing_meta(), "fspgen_version": __version__, "args": c.settings()}
        policy.save(self.dir / "policy.json")

    def save_checkpoint(self) -> None:
        if self.best is not None:
            self.save_policy()
        state = {"format": "fspgen-nn-checkpoint", "config": asdict(self.config), "iteration": self.iteration,
                 "timesteps": self.timesteps, **self.engine.state(), "best": self.best, "run": self.run_state(),
                 "episodes": self.walker.episodes}
        self.write_checkpoint(state)

    @classmethod
    def read_checkpoint(cls, path: Path) -> dict:
        state = read_torch_checkpoint(path, "NN")
        if state.get("format") != "fspgen-nn-checkpoint":
            raise FspgenError(f"{path}: not an fspgen NN checkpoint")
        return state

    def load_checkpoint(self) -> None:
        path = self.dir / CHECKPOINT
        state = self.read_checkpoint(path)
        try:
            self.timesteps = int(state["timesteps"])
            self.engine.restore(state, self.timesteps)
            self.iteration, self.best = state["iteration"], state["best"]
            self.restore_run_state(state["run"] if "run" in state else state)  # before "run": its fields at the top
            self.walker.episodes = state["episodes"]
        except (KeyError, TypeError, ValueError, RuntimeError) as err:
            raise FspgenError(f"{path}: damaged or incompatible checkpoint ({type(err).__name__})") from None
