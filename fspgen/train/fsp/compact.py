"""``--max-tokens N``: a polish whose every expression, as policy.json stores it, has at most N tokens.

The default polish turns the search's structure into a template with a gain on every input leaf and an
output gain, then adds a linear feedback law over all 20 leg-centric inputs: ~100 tokens an expression, a
law a person reads as a table and an 8-bit MCU runs as 20 multiply-adds. A compact polish keeps what fits:

1. the structure's own numbers (its constants, then its input and output gains where they fit: ``template``);
2. the feedback law over every input for the first half of the polish (``--prune-at``), then only its largest terms
   (``prune``): ARS V2 searches the weights on inputs normalised by their running spread, so a weight's size
   is its term's effect on the action, comparable across inputs of any unit. The rest of the polish
   retunes the kept terms.

Until the law is pruned no iterate is offered as the best: each would be too long to keep.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..fitting import Feedback, Template, parametrize

BIAS_TOKENS = 2   # "add", b
TERM_TOKENS = 4   # "add", "mul", w, sK


def template(expressions: Sequence[Sequence[str]], max_tokens: int) -> tuple[Template, np.ndarray]:
    """The structure's parameters that fit in ``max_tokens`` tokens with a feedback bias: input and output
    gains if every expression still fits with them, else the output gain alone, else the constants alone."""
    room = max_tokens - BIAS_TOKENS
    for gains, out in ((True, True), (False, True), (False, False)):
        tpl, theta = parametrize(expressions, input_gains=gains, output_gain=out)
        if all(len(e) <= room for e in tpl):
            return tpl, theta
    return tpl, theta  # the structure alone exceeds the limit; the search's max_len keeps this from happening


def terms_that_fit(template: Template, feedback: Feedback, max_tokens: int) -> int:
    """How many feedback terms every expression can keep within ``max_tokens``."""
    n = len(feedback.inputs)
    base = max(len(e) - TERM_TOKENS * n for e in template)
    return max(0, min(n, (max_tokens - base) // TERM_TOKENS))


def prune(template: Template, theta: np.ndarray, feedback: Feedback,
          max_tokens: int) -> tuple[Template, Feedback, np.ndarray]:
    """(template, feedback, idle slots) with only the inputs whose normalised weight is largest in any
    expression, as many as fit. ``theta`` holds search parameters (normalised weights), so the comparison
    is in units of each input's spread. The idle slots stay in theta, frozen (their scale set to 0)."""
    k = terms_that_fit(template, feedback, max_tokens)
    effect = np.max(np.abs(np.array([[theta[s] for s in w] for w in feedback.weights])), axis=0)
    keep = sorted(np.argsort(-effect, kind="stable")[:k].tolist())
    n = len(feedback.inputs)
    out: Template = []
    for expr, w_slots in zip(template, feedback.weights):
        core = expr[n + 1: len(expr) - 3 * n]  # ["add"] * (n + 1), core, b, then "mul", w, sK per input
        tail = expr[len(expr) - 3 * n:]
        kept = [tok for i in keep for tok in tail[3 * i: 3 * i + 3]]
        out.append(["add"] * (k + 1) + core + kept)
    idle = np.array([w[i] for w in feedback.weights for i in range(n) if i not in keep], dtype=int)
    pruned = Feedback(tuple(feedback.inputs[i] for i in keep), tuple(tuple(w[i] for i in keep) for w in feedback.weights),
                      feedback.biases)
    return out, pruned, idle
