"""FSP and FSP with Dim-X (paper §III-C/D): ``config`` holds the settings, ``trainer`` the run."""

from ..registry import MethodInfo
from .config import FSPConfig

_TRAINER = "fspgen.train.fsp.trainer:FSPTrainer"
BUDGETS = {
    # make demo's: 4 legs in about 3 minutes on 2 cores, walking >= 20 m with <= 5 falls in 100 (seed 0)
    "demo": {"iterations": 21, "polish_steps": 45, "audit_episodes": 32, "fit_objective": "walk", "fall_cost": 50.0,
             "polish_confirm_episodes": 24},
    "smoke": {"iterations": 3, "polish_steps": 2, "fit_episodes": 1, "audit_episodes": 4, "batch_size": 32, "validate_episodes": 2,
              "confirm_episodes": 4, "polish_confirm_episodes": 4},
    "default": {},  # fspgen train's own defaults (per leg count): the README's tables are what a user gets
    "paper": {"iterations": 1000, "batch_size": 1000, "fit": "none"},
}
METHODS = {
    "fsp": MethodInfo("fsp", "FSP on the global observation: 2N expressions", FSPConfig, _TRAINER, {"dimx": False},
                      BUDGETS, "batch_size"),
    "fsp-dimx": MethodInfo("fsp-dimx", "FSP with Dim-X: 2 leg-level expressions shared by every leg", FSPConfig,
                           _TRAINER, {"dimx": True}, BUDGETS, "batch_size"),
}
