"""DSP's settings: FSP's generator and search, per dimension, plus the anchor."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...spec import LEG_ACT_DIM, act_dim
from ..budgets import for_legs
from ..config import at_least, option
from ..fsp.config import FSPConfig
from ..nn.config import NNConfig, parse_widths


DSP_SEARCH_ITERATIONS: dict[int, int] = {2: 182, 4: 130, 8: 60, 16: 44, 32: 14, 64: 6, 128: 6}
"""DSP's default search work per leg count: iterations over all its dimensions, shared out per dimension (at
least 3 each): twice the search of FSP's former 20-minute wall-clock runs, what DSP's wall-clock default did.
A table of its own so that FSP's budget moving (8 legs: 30 -> 50 search iterations, the linear baseline's work)
does not move DSP's."""


@dataclass
class DSPConfig(FSPConfig):
    """DSP: the FSP generator with one expression, dimension by dimension, beside a TD3 anchor."""

    NOT_APPLICABLE = frozenset({
        "fit", "fit_top", "fit_steps", "fit_scale", "fit_directions", "fit_keep", "fit_step_size", "fit_noise", "fit_objective",
        "fit_episodes", "polish_steps", "polish_structures", "validate_every", "polish_feedback",
        "polish_confirm_episodes", "fall_cost", "audit_finalists", "audit_episodes", "max_tokens", "start_from",
        "polish_objective", "base_steps", "feedback_scale"})
    """FSP's polish and audit: DSP as published has neither."""

    anchor: str = option("", "run directory (or NN policy file) of an nn / nn-dimx run to use as the anchor; "
                         "empty: train one first, with --anchor-timesteps", fixed=True)
    anchor_timesteps: int = option(20000, "TD3 steps of the anchor trained when --anchor is not given", fixed=True)
    anchor_net: str = option("400,300", "hidden widths of the anchor trained when --anchor is not given "
                             "(rl-zoo's TD3)", fixed=True)

    def recipe(self) -> dict[str, Any]:
        return {}  # DSP as published: no base law, no side, no polish, the paper's objective

    def leg_defaults(self) -> dict[str, Any]:
        """``--iterations`` is per dimension: ``DSP_SEARCH_ITERATIONS`` for the leg count, shared out over the
        dimensions, at least 3 each."""
        out = super().leg_defaults()
        if self.iterations is None:
            dims = LEG_ACT_DIM if self.dimx else act_dim(self.legs)
            out["iterations"] = max(3, round(for_legs(DSP_SEARCH_ITERATIONS, self.legs) / dims))
        return out

    def check(self) -> None:
        super().check()
        at_least(self, 1, "anchor_timesteps")
        parse_widths(self.anchor_net, "--anchor-net")
        if not self.anchor:  # the anchor's own trainer would refuse it only after the run's folder is made
            anchor_config(self, Path(self.output) / "anchor").resolved().check()


def anchor_config(c: DSPConfig, folder: Path, resume: bool = False) -> NNConfig:
    """The TD3 run of the anchor stage (no ``--anchor`` given): the run's walker and seed, ``--anchor-timesteps``
    and ``--anchor-net``; every other setting is TD3's default."""
    return NNConfig(method="nn-dimx" if c.dimx else "nn", legs=c.legs, output=str(folder), resume=resume, seed=c.seed,
                    time_budget=c.time_budget, dimx=c.dimx, timesteps=c.anchor_timesteps, net=c.anchor_net,
                    learning_starts=min(10000, c.anchor_timesteps // 2), phases=c.phases, period=c.period,
                    torque_cost=c.torque_cost)
