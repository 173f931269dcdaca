"""``--base POLICY``: FSP's search on top of a trained linear law, and its polish continuing that law.

A linear law (``linear-dimx``) walks within minutes; FSP's search from nothing needs its whole budget before
the polish's zero-started feedback law can make its structure walk, and hands the polish a gait the law then
only refines. With a base, every sampled expression is added to the law (``wrap``): the search looks for the
symbolic terms that make a walking law walk better, its selection starts at the law itself (judged first, so the
run's best can only improve on it), and the polish goes on from the best structure with the law as its
feedback law, started where linear ARS left it (its weights unfolded to ARS V2's normalised units with moments
measured on the policy's own rollouts), not at zero.

``--base-steps N`` trains that law first, in the same command (``train_base_law``): the linear baseline's trainer
into ``RUN/base``, resumable like any run, then the search on top of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ...errors import FspgenError
from ...symbolic.tokens import parse_input
from ..fitting import Feedback, number_token
from ..linear.law import coefficients

if TYPE_CHECKING:
    from ..linear.config import LinearConfig
    from .config import FSPConfig

ZERO_CORE = ["0.0"]
"""The structure of a best that is the base law alone: a constant the polish may tune (an extra bias)."""


@dataclass(frozen=True)
class BaseLaw:
    """The law per output as token lists, and its numbers: ``rows[j] = (b_j, w_j0, ..., w_j(n-1))``."""

    expressions: tuple[tuple[str, ...], ...]
    rows: np.ndarray
    scale: float = 1.0
    """``--base-scale``: what a sample is multiplied by before it is added (1: as sampled)."""

    @classmethod
    def read(cls, expressions: list[list[str]], n_inputs: int, where: str, scale: float = 1.0) -> "BaseLaw":
        rows = coefficients(expressions, n_inputs, where)
        return cls(tuple(tuple(e) for e in expressions), rows, float(scale))

    def wrap(self, samples: list[list[str]]) -> list[list[str]]:
        """Each sampled expression (times ``scale``) plus its output's law. The factor is a token of the policy,
        so the polish tunes it with the structure's other numbers and every exporter prints it."""
        factor = [] if self.scale == 1.0 else ["mul", number_token(self.scale)]
        return [["add", *factor, *e, *law] for e, law in zip(samples, self.expressions)]

    def core(self, expressions: list[list[str]]) -> list[list[str]] | None:
        """The sampled part of a wrapped policy (``ZERO_CORE`` for the law alone); None if it is neither."""
        out = []
        for expr, law in zip(expressions, self.expressions):
            n = len(law)
            if list(expr) == list(law):
                out.append(list(ZERO_CORE))
            elif len(expr) > n + 1 and expr[0] == "add" and tuple(expr[-n:]) == law:
                out.append(list(expr[1:-n]))
            else:
                return None
        return out

    def seed_feedback(self, theta: np.ndarray, feedback: Feedback) -> np.ndarray:
        """``theta`` with the law's raw numbers in the feedback law's slots (``fitting.with_feedback``'s)."""
        theta = np.array(theta, dtype=np.float64)
        index = {i: k for k, i in enumerate(feedback.inputs)}
        for j, (bias, slots) in enumerate(zip(feedback.biases, feedback.weights)):
            theta[bias] = self.rows[j, 0]
            for i in np.flatnonzero(self.rows[j, 1:]):
                theta[slots[index[int(i)]]] = self.rows[j, 1 + i]
        return theta

    def check_inputs(self, inputs: tuple[str, ...], where: str) -> None:
        """The polish's feedback law must read every input the law reads, or the law could not go on in it."""
        read = {f"s{i}" for i in np.flatnonzero(np.any(self.rows[:, 1:] != 0, axis=0))}
        missing = sorted(read - set(inputs), key=lambda t: parse_input(t) or 0)
        if missing:
            raise FspgenError(f"{where}: the law reads {', '.join(missing)}, which --polish-feedback leaves out")

    def state(self) -> dict:
        return {"expressions": [list(e) for e in self.expressions], "rows": self.rows.tolist(), "scale": self.scale}

    @classmethod
    def from_state(cls, state: dict) -> "BaseLaw":
        return cls(tuple(tuple(e) for e in state["expressions"]), np.array(state["rows"], dtype=np.float64),
                   float(state.get("scale", 1.0)))


def base_law_config(config: "FSPConfig", folder: Path, resume: bool = False) -> "LinearConfig":
    """The linear ARS run of the base stage: the run's seed, walker (legs, phases, clock, torque charge, side),
    held-out judge and workers, and ``--base-steps`` ARS steps; every other setting is linear ARS's default, so
    the stage is the run ``fspgen train --method linear-dimx --ars-steps N`` with those flags would be, to the bit.
    ``FSPConfig.check`` checks it too, so that a setting the law cannot take is refused before any work."""
    from ..linear.config import LinearConfig

    c = config
    return LinearConfig(
        method="linear-dimx" if c.dimx else "linear", dimx=c.dimx, legs=c.legs, output=str(folder), seed=c.seed,
        resume=resume, workers=c.workers, backend=c.backend, address=c.address, phases=c.phases, period=c.period,
        torque_cost=c.torque_cost, side=c.side, validate_episodes=c.validate_episodes,
        confirm_episodes=c.confirm_episodes, stall_steps=c.stall_steps, ars_steps=c.base_steps)


def train_base_law(config: "FSPConfig", folder: Path) -> str:
    """Train (or resume, or find done) the base stage of ``--base-steps`` in ``folder`` (``base_law_config``'s
    run); its policy.json's path."""
    from ..base import run_stage
    from ..linear.trainer import LinearTrainer

    law = base_law_config(config, folder)
    run_stage(LinearTrainer, lambda resume: base_law_config(config, folder, resume), folder, "base law",
              f"training the base law: {law.method}, {law.ars_steps} ARS steps -> {folder}")
    return str(folder / "policy.json")
