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


def balanced_sum(terms: list[list[str]]) -> list[str]:
    """Prefix tokens of the sum of ``terms`` as a balanced tree of ``add``."""
    if len(terms) == 1:
        return terms[0]
    mid = len(terms) // 2
    return ["add", *balanced_sum(terms[:mid]), *balanced_sum(terms[mid:])]


def linear_law(n_inputs: int) -> list[str]:
    """``b + sum_k w_k s_k`` with every number a constant token (0 to start)."""
    return balanced_sum([["0.0"]] + [["mul", "0.0", f"s{k}"] for k in range(n_inputs)])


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
            raise FspgenError(f"{where}: expression {j} is not a linear law of the inputs (a linear run starts only "
                              "from b + sum of w*s terms)")
        row = [float(poly.coeff_monomial(1))] + [float(poly.coeff_monomial(s)) for s in symbols]
        rows.append(row)
    return np.array(rows, dtype=np.float64)
