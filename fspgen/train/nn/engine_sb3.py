"""TD3 on Stable-Baselines3 (torch): ``--engine sb3``.

``nn-dimx``'s actor is one MLP applied to every leg's 20-value leg-centric row, built inside the actor from the
global observation (see ``trainer.py``), so the replay buffer stores each transition once, not once per leg.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ... import spec
from .engine import Engine


def register_leg_rows(module, legs: int, phases: list[float], dtype) -> None:
    """Give ``module`` the buffers ``leg_rows`` reads (named as the shared actor's checkpoints store them)."""
    import torch

    module.register_buffer("index", torch.from_numpy(spec.leg_gather_index(legs)).long())
    module.register_buffer("cos_phi", torch.tensor(np.cos(phases), dtype=dtype))
    module.register_buffer("sin_phi", torch.tensor(np.sin(phases), dtype=dtype))


def leg_rows(module, obs):
    """(B, legs, 20) leg-centric rows from the global observation with its cos channel last: each leg's clock
    ``sin(theta + phi_i) = sin(theta) cos(phi_i) + cos(theta) sin(phi_i)``. Any actor on Dim-X rows calls this."""
    rows = obs[:, module.index]
    rows[..., spec.CLOCK] = obs[:, :1] * module.cos_phi + obs[:, -1:] * module.sin_phi
    return rows


def _leg_policy_class():
    """An SB3 TD3 policy whose actor is one MLP over every leg's leg-centric row (Dim-X)."""
    import torch
    from stable_baselines3.common.torch_layers import create_mlp
    from stable_baselines3.td3.policies import Actor, TD3Policy

    class LegActor(Actor):
        def __init__(self, *args, legs: int, phases: list[float], **kwargs) -> None:
            super().__init__(*args, **kwargs)
            self.mu = torch.nn.Sequential(*create_mlp(spec.LEG_OBS_DIM, spec.LEG_ACT_DIM, self.net_arch,
                                                      self.activation_fn, squash_output=True))
            register_leg_rows(self, legs, phases, torch.float32)

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            return self.mu(leg_rows(self, obs)).reshape(obs.shape[0], -1)

    class LegTD3Policy(TD3Policy):
        def __init__(self, *args, legs: int, phases: list[float], **kwargs) -> None:
            self._legs, self._phases = legs, phases
            super().__init__(*args, **kwargs)

        def make_actor(self, features_extractor=None):
            kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
            return LegActor(**kwargs, legs=self._legs, phases=self._phases).to(self.device)

    return LegTD3Policy


class SB3Engine(Engine):
    name = "sb3"
    package = "Stable-Baselines3"
    extra = "baselines"

    @staticmethod
    def load_library() -> None:
        import stable_baselines3  # noqa: F401

    def build(self, config: Any, walker: Any, phases: list[float] | None, kwargs: dict) -> Any:
        from stable_baselines3 import TD3

        policy_kwargs: dict = {"net_arch": config.widths()}
        policy: Any = "MlpPolicy"
        if phases is not None:
            policy = _leg_policy_class()
            policy_kwargs |= {"legs": config.legs, "phases": phases}
        return TD3(policy, walker, policy_kwargs=policy_kwargs, device="cpu", **kwargs)

    def layers(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        import torch

        linears = [m for m in self.model.actor.mu if isinstance(m, torch.nn.Linear)]
        return ([m.weight.detach().numpy().astype(np.float64) for m in linears],
                [m.bias.detach().numpy().astype(np.float64) for m in linears])

    def parameters(self) -> dict:
        import torch

        m = self.model
        return {"policy": m.policy.state_dict(), "actor_optim": m.actor.optimizer.state_dict(),
                "critic_optim": m.critic.optimizer.state_dict(), "torch_rng": torch.get_rng_state()}

    def load_parameters(self, state: dict) -> None:
        import torch

        m = self.model
        m.policy.load_state_dict(state["policy"])
        m.actor.optimizer.load_state_dict(state["actor_optim"])
        m.critic.optimizer.load_state_dict(state["critic_optim"])
        torch.set_rng_state(state["torch_rng"])
