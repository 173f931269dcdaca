"""The linear law ``a_j = b_j + sum_k w_jk * s_k`` as tokens, and read back from any policy's expressions.

The law is a token list (a balanced ``add`` tree of ``mul(w, sK)`` terms and a bias, so a 128-leg global law of
655 inputs nests 11 deep, not 655). ``coefficients`` reads a policy's expressions back as one such law (a linear
run's own policy.json, or a Dim-X law un-shared into the global one), which is how ``--start-from`` resumes ARS
from a law trained elsewhere.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy as sp

from ...errors import FspgenError
from ...symbolic.program import parse_expression
from ...symbolic.sympy_bridge import input_symbols, to_sympy
from ..fitting import Feedback, Template, parametrize


def balanced_sum(terms: list[list[str]]) -> list[str]:
    """Prefix tokens of the sum of ``terms`` as a balanced tree of ``add``."""
    if len(terms) == 1:
        return terms[0]
    mid = len(terms) // 2
    return ["add", *balanced_sum(terms[:mid]), *balanced_sum(terms[mid:])]


def linear_law(n_inputs: int | Sequence[int]) -> list[str]:
    """``b + sum_k w_k s_k`` over inputs ``0 .. n-1`` (or the given ones), every number a constant token (0)."""
    inputs = range(n_inputs) if isinstance(n_inputs, int) else n_inputs
    return balanced_sum([["0.0"]] + [["mul", "0.0", f"s{k}"] for k in inputs])


def law_template(terms: Sequence[Sequence[int]]) -> tuple[Template, np.ndarray, list[Feedback]]:
    """One zero law per joint over its own inputs (``terms[j]``): the template, its numbers, and where the biases
    and weights sit, for ARS V2's fold: one ``Feedback`` for all joints when they read the same inputs (every
    candidate is folded once, not once per joint: a 128-leg global law has 256 joints), else one per joint."""
    template, theta = parametrize([linear_law(ks) for ks in terms], input_gains=False, output_gain=False)
    weights, biases, slot = [], [], 0
    for ks in terms:  # parametrize numbers the constants in token order: the bias, then each term's weight
        biases.append(slot)
        weights.append(tuple(range(slot + 1, slot + 1 + len(ks))))
        slot += 1 + len(ks)
    if all(list(ks) == list(terms[0]) for ks in terms):
        return template, theta, [Feedback(tuple(terms[0]), tuple(weights), tuple(biases))]
    return template, theta, [Feedback(tuple(ks), (w,), (b,)) for ks, w, b in zip(terms, weights, biases)]


def strongest_terms(weights: np.ndarray, k: int) -> list[list[int]]:
    """Per joint (a row of ``weights`` on normalised inputs), the ``k`` inputs of largest |weight|, in input order:
    on normalised inputs a weight's size is its effect on the action."""
    return [sorted(int(i) for i in np.argsort(-np.abs(row), kind="stable")[:k] if row[i] != 0) for row in weights]


def coefficients(expressions: Sequence[Sequence[str]], n_inputs: int, where: str = "policy") -> np.ndarray:
    """``(joints, 1 + n_inputs)``: each expression's bias, then its weight on every input.

    Read exactly (sympy expands the expression), so any spelling of a linear law reads back, and anything else
    (a product of two inputs, a sine of one) is refused by name rather than approximated."""
    symbols = input_symbols(n_inputs)
    rows = []
    for j, tokens in enumerate(expressions):
        expr = sp.expand(to_sympy(parse_expression(tokens, n_inputs, f"{where}: expression {j}"), symbols))
        try:
            poly = sp.Poly(expr, *symbols)
        except sp.PolynomialError:
            poly = None
        if poly is None or poly.total_degree() > 1:
            raise FspgenError(f"{where}: expression {j} is not a linear law of the inputs (b + a sum of "
                              "w*s terms)")
        row = [float(poly.coeff_monomial(1))] + [float(poly.coeff_monomial(s)) for s in symbols]
        rows.append(row)
    return np.array(rows, dtype=np.float64)
