"""Priors over the generator's tokens that are a choice of the trainer, not a rule of the grammar.

The grammar's hard constraints (length bounds, no trig in trig, no inverse pairs, no
constant-only operators) and the soft length prior are in ``generator.py``; they hold for every
method that samples expressions. What is here is a log-weight per token that a method may add.
"""

from __future__ import annotations

import numpy as np

from ..spec import input_group
from ..symbolic import Library

INPUT_PRIORS = ("grouped", "uniform")


def input_prior(library: Library, names: list[str], kind: str) -> tuple[float, ...]:
    """Log-weights per token that give every sensor group the same share of the input samples.

    The total probability of "some input" is unchanged (the weights average to 1 over inputs);
    operators and constants get 0. Without it the 10 lidar rays, which matter little on this
    terrain, take half of all input draws and the one clock input a twentieth.
    """
    if kind == "uniform":
        return ()
    groups = [input_group(n) for n in names]
    size = {g: groups.count(g) for g in groups}
    weight = {g: len(names) / (len(size) * size[g]) for g in size}
    by_input = {f"s{i}": float(np.log(weight[g])) for i, g in enumerate(groups)}
    return tuple(by_input.get(tok, 0.0) for tok in library.tokens)
