"""TD3's settings: rl-zoo's BipedalWalker-v3 hyper-parameters as the defaults."""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import FspgenError
from ..config import TrainConfig, at_least, option
from ..options import HeldOutConfig, WalkerConfig
from .engine import ENGINES


RL_ZOO_TD3: dict = {"n_timesteps": 1_000_000, "gamma": 0.98, "buffer_size": 200_000, "learning_starts": 10_000,
                    "noise_type": "normal", "noise_std": 0.1, "gradient_steps": 1, "train_freq": 1,
                    "learning_rate": 1e-3, "net_arch": [400, 300]}
"""rl-zoo's TD3 hyper-parameters for BipedalWalker-v3, in rl-zoo's own names: the one table the defaults below
come from, pinned here (rl_zoo3 is not a dependency) and compared with ``rl_zoo3/hyperparams/td3.yml`` by
``tests/test_nn.py``. SB3's TD3 batch size (256) is rl-zoo's too: its entry names none."""

DEFAULT_TIMESTEPS = 75_000
"""What the former 20-minute wall-clock default did on a 2-core x86-64 VM (SB3's TD3 at ~64 steps per second
after learning starts, one thread: bench/td3_speed.py). A first look, not a baseline: TD3 walks after a few
hundred thousand steps (rl-zoo trains 1M, ``--budget paper``)."""


@dataclass
class NNConfig(WalkerConfig, HeldOutConfig, TrainConfig):
    """NN: TD3 on SBX or Stable-Baselines3 (rl-zoo's BipedalWalker-v3 hyper-parameters by default)."""

    NOT_APPLICABLE = frozenset({"confirm_episodes", "stall_steps", "side"})  # the actor reads the 20-value row
    """TD3 validates its actor on --validate-episodes alone and trains on full episodes."""

    dimx: bool = option(True, "one actor shared by every leg (set by --method)", cli=False, fixed=True)
    engine: str = option("sb3", "the TD3 implementation: sb3 (Stable-Baselines3, torch) or sbx (SBX, JAX, "
                         "jit-compiled updates; as fast per CPU second here, bench/td3_speed.py); the same "
                         "algorithm, settings and policy file", choices=ENGINES, fixed=True)
    timesteps: int = option(DEFAULT_TIMESTEPS, "environment steps to train for (rl-zoo: 1M, --budget paper)")
    net: str = option(",".join(map(str, RL_ZOO_TD3["net_arch"])), "hidden layer widths of actor and critic",
                      fixed=True)
    learning_rate: float = option(RL_ZOO_TD3["learning_rate"], "Adam learning rate (actor and critic)", fixed=True)
    gamma: float = option(RL_ZOO_TD3["gamma"], "discount", fixed=True)
    buffer_size: int = option(RL_ZOO_TD3["buffer_size"], "replay buffer transitions", fixed=True)
    learning_starts: int = option(RL_ZOO_TD3["learning_starts"], "random-action steps before the first update",
                                  fixed=True)
    action_noise: float = option(RL_ZOO_TD3["noise_std"], "std of the Gaussian exploration noise", fixed=True)
    nn_batch_size: int = option(256, "minibatch of each gradient step", fixed=True)
    train_freq: int = option(RL_ZOO_TD3["train_freq"], "environment steps between updates", fixed=True)
    gradient_steps: int = option(RL_ZOO_TD3["gradient_steps"], "gradient steps per update", fixed=True)
    chunk: int = option(1000, "environment steps per metrics row and checkpoint", fixed=True)
    validate_every: int = option(5, "validate the actor on held-out episodes every this many chunks", fixed=True)

    def widths(self) -> list[int]:
        return parse_widths(self.net, "--net")

    def check(self) -> None:
        super().check()
        self.widths()
        at_least(self, 1, "timesteps", "buffer_size", "nn_batch_size", "train_freq", "gradient_steps", "chunk",
                 "validate_every", "validate_episodes")
        at_least(self, 0, "learning_starts")
        if not 0 < self.gamma <= 1:
            raise FspgenError(f"--gamma must be in (0, 1], got {self.gamma}")
        if not self.learning_rate > 0 or not self.action_noise >= 0:
            raise FspgenError("--learning-rate must be positive and --action-noise at least 0")


def parse_widths(text: str, flag: str) -> list[int]:
    """Hidden widths from ``"400,300"``; a one-line error naming ``flag`` otherwise."""
    try:
        out = [int(v) for v in text.split(",")]
    except ValueError:
        raise FspgenError(f"{flag}: {text!r} is not a comma-separated list of widths") from None
    if not out or any(not 1 <= w <= 4096 for w in out):
        raise FspgenError(f"{flag}: widths must be from 1 to 4096, got {text!r}")
    return out
