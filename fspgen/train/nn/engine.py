"""What a TD3 engine is: the part of the NN trainer that differs between the libraries that run TD3.

Both engines are the same algorithm with the same settings (rl-zoo's, ``config.RL_ZOO_TD3``; TD3's own
constants - tau 0.005, policy delay 2, target noise 0.2 clipped at 0.5 - are both libraries' defaults) on
the same replay buffer (SB3's) and the same walker; they differ in how a gradient step is computed:

* ``sb3`` (the default): Stable-Baselines3 on torch.
* ``sbx``: SBX, Stable-Baselines' JAX port, whose updates are jit-compiled.

``bench/td3_speed.py`` times both per CPU second (docs/nn-engines-2026-12-17.md): ~97 % of a TD3 step is its
gradient step, two 400-300 critics on a batch of 256, which is matrix products that torch and XLA run alike
(SBX 1.06x at 2 legs, 0.99x with the shared 4-leg actor). SB3 stays the default: as fast, and no JAX to
install; SBX is there for machines where it is faster (a GPU, or XLA's threads on idle cores).

The run loop, the held-out validation and the policy file do not know which one trained: an engine hands over
its actor as (out, in) weight matrices and biases, the layout ``NNPolicy`` stores, and its state as tensors
for the checkpoint (``state`` / ``restore``); the replay buffer, the update counters and numpy's random state
are common and saved here.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np


ENGINES = ("sb3", "sbx")
LEGACY_ENGINE = "sb3"
"""The engine of a checkpoint that predates the choice: every such run trained on SB3."""
BUFFER_FIELDS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


class Engine:
    """One TD3 model on one walker; subclasses build it and move its parameters in and out."""

    name: ClassVar[str]
    package: ClassVar[str]   # the library, named in the error when it is missing
    extra: ClassVar[str]     # fspgen's extra that installs it

    def __init__(self, config: Any, walker: Any, phases: list[float] | None) -> None:
        from stable_baselines3.common.noise import NormalActionNoise

        c = config
        n_act = walker.action_space.shape[0]
        self.model = self.build(c, walker, phases, dict(
            learning_rate=c.learning_rate, buffer_size=c.buffer_size, learning_starts=c.learning_starts,
            batch_size=c.nn_batch_size, gamma=c.gamma, train_freq=c.train_freq, gradient_steps=c.gradient_steps,
            action_noise=NormalActionNoise(np.zeros(n_act), c.action_noise * np.ones(n_act)), seed=c.seed,
            verbose=0))

    # -- what each engine provides ------------------------------------------------------------------
    def build(self, config: Any, walker: Any, phases: list[float] | None, kwargs: dict) -> Any:
        raise NotImplementedError

    def layers(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """The actor's (out, in) weight matrices and biases, first layer first."""
        raise NotImplementedError

    def parameters(self) -> dict:
        """The networks' and optimisers' state, and the engine's own random state, as tensors."""
        raise NotImplementedError

    def load_parameters(self, state: dict) -> None:
        raise NotImplementedError

    # -- common to both -----------------------------------------------------------------------------
    def learn(self, steps: int) -> int:
        """Train ``steps`` more environment steps; the total so far."""
        self.model.learn(total_timesteps=steps, reset_num_timesteps=False, progress_bar=False)
        return int(self.model.num_timesteps)

    def state(self) -> dict:
        m, rb = self.model, self.model.replay_buffer
        import torch

        filled = rb.buffer_size if rb.full else rb.pos
        buffer = {k: torch.from_numpy(np.ascontiguousarray(getattr(rb, k)[:filled])) for k in BUFFER_FIELDS}
        return {"engine": self.name, "n_updates": int(m._n_updates), "episode_num": int(m._episode_num),
                "buffer": buffer, "buffer_pos": int(rb.pos), "buffer_full": bool(rb.full),
                "numpy_rng": _np_state(np.random.get_state()), **self.parameters()}

    def restore(self, state: dict, timesteps: int) -> None:
        """Load ``state`` (KeyError, TypeError, ValueError or RuntimeError where it does not fit this model)."""
        engine = state.get("engine", LEGACY_ENGINE)
        if engine != self.name:
            raise ValueError(f"a checkpoint of the {engine} engine")
        m, rb = self.model, self.model.replay_buffer
        self.load_parameters(state)
        for key, value in state["buffer"].items():
            getattr(rb, key)[: len(value)] = value.numpy()
        rb.pos, rb.full = state["buffer_pos"], state["buffer_full"]
        m.num_timesteps = timesteps
        m._n_updates, m._episode_num = state["n_updates"], state["episode_num"]
        np.random.set_state(_np_restore(state["numpy_rng"]))


def _np_state(state: tuple) -> dict:
    import torch

    return {"key": torch.from_numpy(state[1].astype(np.int64)), "pos": int(state[2]), "gauss": int(state[3]),
            "cached": float(state[4])}


def _np_restore(d: dict) -> tuple:
    return ("MT19937", d["key"].numpy().astype(np.uint32), d["pos"], d["gauss"], d["cached"])
