"""Linear policies by augmented random search (Mania et al. 2018): the cheapest strong baseline.

``linear-dimx``: one linear law per joint over the 20-value leg-centric observation, shared by every
leg; ``linear``: one per joint over the global observation. The result is an ordinary policy.json
(a linear law is an expression of ``add``/``mul``), so export, verify and mcu take it unchanged.
"""

from ..registry import MethodInfo
from .config import LinearConfig

_TRAINER = "fspgen.train.linear.trainer:LinearTrainer"
BUDGETS = {"demo": {"ars_steps": 30}, "smoke": {"ars_steps": 3, "ars_directions": 4, "ars_keep": 2,
                                                 "validate_episodes": 2, "confirm_episodes": 4},
           "default": {}, "paper": {"ars_steps": 1000}}
METHODS = {
    "linear": MethodInfo("linear", "ARS on a linear law over the global observation", LinearConfig, _TRAINER,
                         {"dimx": False}, BUDGETS),
    "linear-dimx": MethodInfo("linear-dimx", "ARS on a linear leg-level law shared by every leg (Dim-X)",
                              LinearConfig, _TRAINER, {"dimx": True}, BUDGETS),
}
