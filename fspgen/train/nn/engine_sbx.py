"""TD3 on SBX (Stable-Baselines in JAX, jit-compiled updates): ``--engine sbx``, the default.

``nn-dimx``'s actor is the same shared leg MLP as SB3's (``engine_sb3.py``), written as a flax module and put
in place of SBX's actor after the model is built; the critics stay SBX's own. The checkpoint holds every
network, target network and optimiser state as the leaves of its pytree, in the order of the freshly built
model's tree, so loading needs no pickle and refuses a tree of another shape.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ... import spec
from .engine import Engine


def _single_threaded_xla() -> None:
    """Keep XLA to one thread where the user asked BLAS for one (``make test`` runs two tests side by side)."""
    if os.environ.get("OMP_NUM_THREADS") == "1":
        os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")


def _leg_actor_class() -> type:
    import flax.linen as nn

    class LegActor(nn.Module):
        """One MLP over every leg's leg-centric row; its clock ``sin(theta + phi_i)`` is formed from the
        observation's sin(theta) (first) and cos(theta) (last) channels."""

        net_arch: tuple[int, ...]
        legs: int
        phases: tuple[float, ...]

        @nn.compact
        def __call__(self, obs):
            index = spec.leg_gather_index(self.legs)   # a numpy constant of the trace
            rows = obs[:, index]                       # (B, legs, 20)
            cos_phi = np.cos(np.array(self.phases, np.float32))
            sin_phi = np.sin(np.array(self.phases, np.float32))
            rows = rows.at[..., spec.CLOCK].set(obs[:, :1] * cos_phi + obs[:, -1:] * sin_phi)
            x = rows
            for width in self.net_arch:
                x = nn.relu(nn.Dense(width)(x))
            return nn.tanh(nn.Dense(spec.LEG_ACT_DIM)(x)).reshape(obs.shape[0], -1)

    return LegActor


class SBXEngine(Engine):
    name = "sbx"
    package = "SBX (sbx-rl, JAX)"
    extra = "sbx"

    @staticmethod
    def load_library() -> None:
        _single_threaded_xla()
        import flax  # noqa: F401
        import sbx  # noqa: F401

    def build(self, config: Any, walker: Any, phases: list[float] | None, kwargs: dict) -> Any:
        from sbx import TD3

        model = TD3("MlpPolicy", walker, policy_kwargs={"net_arch": config.widths()}, **kwargs)
        if phases is not None:
            _share_actor(model, config, phases)
        return model

    def layers(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        params = self.model.policy.actor_state.params["params"]
        dense = sorted((k for k in params if k.startswith("Dense_")), key=lambda k: int(k.split("_")[1]))
        return ([np.asarray(params[k]["kernel"], np.float64).T for k in dense],
                [np.asarray(params[k]["bias"], np.float64) for k in dense])

    def parameters(self) -> dict:
        import jax
        import torch

        p = self.model.policy
        out = {"key": torch.from_numpy(np.asarray(self.model.key).astype(np.int64))}  # a raw uint32 PRNGKey
        for name in ("actor_state", "qf_state"):
            leaves = jax.tree_util.tree_leaves(_train_parts(getattr(p, name)))
            out[name] = [torch.from_numpy(np.array(leaf)) for leaf in leaves]
        return out

    def load_parameters(self, state: dict) -> None:
        import jax
        import jax.numpy as jnp

        p = self.model.policy
        for name in ("actor_state", "qf_state"):
            current = getattr(p, name)
            leaves, tree = jax.tree_util.tree_flatten(_train_parts(current))
            saved = state[name]
            if len(saved) != len(leaves) or any(tuple(s.shape) != np.shape(c) for s, c in zip(saved, leaves)):
                raise ValueError(f"{name}: the saved networks have another shape")
            step, params, target, opt = jax.tree_util.tree_unflatten(
                tree, [jnp.asarray(s.numpy(), dtype=np.asarray(c).dtype) for s, c in zip(saved, leaves)])
            setattr(p, name, current.replace(step=step, params=params, target_params=target, opt_state=opt))
        self.model.key = jnp.asarray(state["key"].numpy().astype(np.uint32))


def _train_parts(train_state: Any) -> tuple:
    """The arrays of a train state, in one fixed order."""
    return (train_state.step, train_state.params, train_state.target_params, train_state.opt_state)


def _share_actor(model: Any, config: Any, phases: list[float]) -> None:
    """Replace SBX's actor with the shared leg MLP (its own initial parameters, its own Adam)."""
    import jax
    import jax.numpy as jnp
    from sbx.common.type_aliases import RLTrainState

    p = model.policy
    actor = _leg_actor_class()(net_arch=tuple(config.widths()), legs=config.legs, phases=tuple(float(v) for v in phases))
    model.key, actor_key = jax.random.split(model.key)
    params = actor.init(actor_key, jnp.array([p.observation_space.sample()]))
    p.actor_state = RLTrainState.create(apply_fn=actor.apply, params=params, target_params=params,
                                        tx=p.optimizer_class(learning_rate=model.lr_schedule(1), **p.optimizer_kwargs))
    p.actor = model.actor = actor
