"""FSP and FSP with Dim-X (paper §III-C/D): ``config`` holds the settings, ``trainer`` the run."""

from ..registry import MethodInfo
from .config import FSPConfig

_TRAINER = "fspgen.train.fsp.trainer:FSPTrainer"
BUDGETS = {
    # make demo's: 4 legs seed 0 in about 3 minutes on 2 cores, 20.98 ± 1.35 m with 0 falls in 100 (fspgen eval).
    # It names the walk objective, so that --budget demo at any leg count is what it was tuned as: under return30
    # its 21-iteration 4-leg search ended on a 2.5 m shuffle that 34 polish steps did not lift (3.13 m in 10
    # episodes, docs/fsp-dimx-recipe-2026-12-22.md), and the search from nothing without the side input (the 4-leg
    # recipe's law first is three times the demo's whole work).
    "demo": {"iterations": 21, "polish_steps": 34, "validate_every": 2, "audit_episodes": 16, "fit_objective": "walk",
             "fall_cost": 50.0, "polish_confirm_episodes": 24, "objective": "walk", "polish_objective": "",
             "base_steps": 0, "side": False},
    "smoke": {"iterations": 3, "polish_steps": 2, "base_steps": 0, "fit_episodes": 1, "fit_directions": 4, "fit_keep": 2,
              "audit_episodes": 4, "batch_size": 32, "validate_episodes": 2,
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
