"""Neural-network baselines (paper §IV): TD3 (Stable-Baselines3, or SBX with ``--engine sbx``), on the
global observation (``nn``) or with one actor shared by every leg (``nn-dimx``). The result is an NN policy file
(``fspgen/nn_policy.py``) that eval, bench, verify, export and mcu accept."""

from ..registry import MethodInfo
from .config import RL_ZOO_TD3, NNConfig

_TRAINER = "fspgen.train.nn.trainer:NNTrainer"
BUDGETS = {"demo": {"timesteps": 5000, "validate_episodes": 2}, "smoke": {"timesteps": 3000, "validate_every": 1000,
                                                                      "validate_episodes": 2},
           "default": {}, "paper": {"timesteps": RL_ZOO_TD3["n_timesteps"]}}
METHODS = {
    "nn": MethodInfo("nn", "TD3 (SB3 or SBX, rl-zoo's BipedalWalker-v3 settings) on the global observation", NNConfig,
                     _TRAINER, {"dimx": False}, BUDGETS),
    "nn-dimx": MethodInfo("nn-dimx", "TD3 with one actor MLP shared by every leg (Dim-X), critic on the global "
                          "observation", NNConfig, _TRAINER, {"dimx": True}, BUDGETS),
}
