"""FSP and FSP with Dim-X (paper §III-C/D): ``config`` holds the settings, ``trainer`` the run."""

from ..registry import MethodInfo
from .config import FSPConfig

_TRAINER = "fspgen.train.fsp.trainer:FSPTrainer"
BUDGETS = {
    "smoke": {"time_budget": 0.75, "batch_size": 32, "validate_episodes": 2, "confirm_episodes": 4},
    "default": {},  # fspgen train's own defaults (per leg count): the README's tables are what a user gets
    "paper": {"time_budget": 100000.0, "iterations": 1000, "batch_size": 1000, "fit": "none"},
}
METHODS = {
    "fsp": MethodInfo("fsp", "FSP on the global observation: 2N expressions", FSPConfig, _TRAINER, {"dimx": False},
                      BUDGETS, "batch_size"),
    "fsp-dimx": MethodInfo("fsp-dimx", "FSP with Dim-X: 2 leg-level expressions shared by every leg", FSPConfig,
                           _TRAINER, {"dimx": True}, BUDGETS, "batch_size"),
}
