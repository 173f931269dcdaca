"""DSP's settings: FSP's generator and search, per dimension, plus the anchor."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ...spec import LEG_ACT_DIM, act_dim
from ..budgets import for_legs
from ..config import at_least, option
from ..fsp.config import FSP_BUDGETS, FSPConfig
from ..nn.config import parse_widths


@dataclass
class DSPConfig(FSPConfig):
    """DSP: the FSP generator with one expression, dimension by dimension, beside a TD3 anchor."""

    NOT_APPLICABLE = frozenset({
        "fit", "fit_top", "fit_steps", "fit_scale", "fit_directions", "fit_keep", "fit_step_size", "fit_noise", "fit_objective",
        "fit_episodes", "polish_steps", "polish_structures", "validate_every", "polish_feedback",
        "polish_confirm_episodes", "fall_cost", "audit_finalists", "audit_episodes", "max_tokens", "start_from",
        "polish_objective", "base_steps"})
    """FSP's polish and audit: DSP as published has neither."""

    anchor: str = option("", "run directory (or NN policy file) of an nn / nn-dimx run to use as the anchor; "
                         "empty: train one first, with --anchor-timesteps", fixed=True)
    anchor_timesteps: int = option(20000, "TD3 steps of the anchor trained when --anchor is not given", fixed=True)
    anchor_net: str = option("400,300", "hidden widths of the anchor trained when --anchor is not given "
                             "(rl-zoo's TD3)", fixed=True)

    def recipe(self) -> dict[str, Any]:
        return {}  # DSP as published: no base law, no side, no polish, the paper's objective

    def leg_defaults(self) -> dict[str, Any]:
        """``--iterations`` is per dimension: twice FSP's search iterations for the leg count, shared out over
        the dimensions (the search of a 20-minute wall-clock run, as it was), at least 3 each."""
        out = super().leg_defaults()
        if self.iterations is None:
            dims = LEG_ACT_DIM if self.dimx else act_dim(self.legs)
            out["iterations"] = max(3, round(2 * for_legs(FSP_BUDGETS, self.legs).iterations / dims))
        return out

    def check(self) -> None:
        super().check()
        at_least(self, 1, "anchor_timesteps")
        parse_widths(self.anchor_net, "--anchor-net")
