"""DSP (Landajuela et al. 2021), the paper's symbolic baseline: one action dimension at a time,
the other dimensions driven by a neural-network anchor; ``dsp-dimx`` over the 2 leg-level dimensions
with an ``nn-dimx`` anchor. Automated end to end; the result is an ordinary policy.json."""

from ..registry import MethodInfo
from .config import DSPConfig

_TRAINER = "fspgen.train.dsp.trainer:DSPTrainer"
BUDGETS = {"demo": {"iterations": 3, "batch_size": 32, "validate_episodes": 2, "anchor_timesteps": 3000},
           "smoke": {"iterations": 1, "batch_size": 8, "episodes": 1, "episode_steps": 200, "validate_episodes": 2, "confirm_episodes": 2,
                     "anchor_timesteps": 2000},
           "default": {"anchor_timesteps": 50000},
           "paper": {"iterations": 1000, "batch_size": 1000, "anchor_timesteps": 1000000}}
METHODS = {
    "dsp": MethodInfo("dsp", "DSP: one expression per action dimension in turn, an NN (TD3) anchor for the rest",
                      DSPConfig, _TRAINER, {"dimx": False, "fit": "none"}, BUDGETS, "batch_size", "nn"),
    "dsp-dimx": MethodInfo("dsp-dimx", "DSP over the 2 leg-level dimensions with an nn-dimx anchor", DSPConfig,
                           _TRAINER, {"dimx": True, "fit": "none"}, BUDGETS, "batch_size", "nn-dimx"),
}
