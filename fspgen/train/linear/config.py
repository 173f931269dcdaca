"""The linear ARS baseline's settings."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ...errors import FspgenError
from ..budgets import for_legs
from ..config import TrainConfig, at_least, option
from ..options import HeldOutConfig, WalkerConfig
from ..objectives import OBJECTIVES


ARS_STEPS: dict[int, int] = {2: 350, 4: 180, 8: 140, 16: 80, 32: 45, 64: 24, 128: 12}
"""The default ARS steps per leg count: what the former 20-minute wall-clock default did with one worker on a
2-core x86-64 VM (linear-dimx: 3.5, 6.6 and 8.7 s a step at 2, 4 and 8 legs; beyond, from the steps per
second of the walker). Counted in work so that a run finds the same law on any machine."""


@dataclass
class LinearConfig(WalkerConfig, HeldOutConfig, TrainConfig):
    """Linear: ARS (V2-t: inputs normalised by their running mean and spread) on a linear law per joint."""

    dimx: bool = option(True, "leg-level law shared by every leg (set by --method)", cli=False, fixed=True)
    ars_steps: int | None = option(None, "ARS steps (default: per leg count, ARS_STEPS in train/linear/config.py: "
                                   "350 at 2 legs ... 12 at 128)")
    ars_variant: str = option("v2-t", "v2-t: ARS searches the weights of the inputs normalised by their running "
                              "mean and spread over the training rollouts (Mania et al.'s V2-t); v1-t: of the raw "
                              "inputs", choices=("v2-t", "v1-t"), fixed=True)
    ars_directions: int = option(16, "ARS antithetic directions per step", fixed=True)
    ars_keep: int = option(8, "ARS directions kept per step (top b)", fixed=True)
    ars_step_size: float = option(0.02, "ARS alpha", fixed=True)
    ars_noise: float = option(0.03, "ARS nu (v2-t: per unit of normalised input)", fixed=True)
    ars_episodes: int = option(1, "full episodes per ARS candidate", fixed=True)
    ars_objective: str = option("return30", "what ARS maximises (see --objective; the best law is always picked "
                                "by held-out distance with falls costly). return30: the env's return with a fall "
                                "costing 30 instead of 100 (bench/fit_ab.py's best for linear laws)",
                                choices=OBJECTIVES, fixed=True)
    validate_every: int = option(5, "validate the current law every this many steps", fixed=True)
    start_from: str = option("", "start ARS from this policy.json's linear law instead of zero (a linear or "
                             "linear-dimx run's; its phases kept). A Dim-X law given to --method linear is "
                             "un-shared first: each leg its own copy, which ARS can then tune apart and couple "
                             "to the other legs' joints (fspgen/unshare.py)", fixed=True, metavar="POLICY")
    max_terms: int | None = option(None, "with --start-from: keep at most this many inputs in each joint's law "
                                   "(its largest weights on the normalised inputs) and train those alone: an "
                                   "expression of 4K+1 tokens (K = 7: 29)", fixed=True, metavar="K")

    def leg_defaults(self) -> dict[str, Any]:
        return super().leg_defaults() | {"ars_steps": for_legs(ARS_STEPS, self.legs)}

    def check(self) -> None:
        super().check()
        at_least(self, 1, "ars_steps", "ars_directions", "ars_keep", "ars_episodes", "validate_episodes",
                 "validate_every")
        if self.max_terms is not None:
            at_least(self, 1, "max_terms")
            if not self.start_from or self.ars_variant != "v2-t":
                raise FspgenError("--max-terms keeps the largest weights of a trained law on normalised inputs: it "
                                  "needs --start-from and --ars-variant v2-t")
        if self.ars_keep > self.ars_directions:
            raise FspgenError(f"--ars-keep {self.ars_keep} exceeds --ars-directions {self.ars_directions}")
        for name in ("ars_step_size", "ars_noise"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise FspgenError(f"--{name.replace('_', '-')} must be a positive number, got {getattr(self, name)}")
