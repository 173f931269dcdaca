"""Printing simplified sympy expressions in a target ``Syntax`` (C99 float32 or Python).

A small printer of our own rather than sympy's code printers: it knows the
protected functions, writes every number through the syntax's literal rule (C:
float32 with an F suffix that reads back to the same float), expands integer
powers into products (no ``powf``, no double promotion) and refuses anything
outside the language instead of guessing.
"""

from __future__ import annotations

from collections.abc import Callable

import sympy as sp

from ..errors import FspgenError
from ..symbolic.sympy_bridge import PROTECTED_FUNCTIONS
from ..symbolic.syntax import Syntax
from ..symbolic.tokens import OPERATORS

_FUNCS = {sp.sin: "sin", sp.cos: "cos", **{fn: name for name, fn in PROTECTED_FUNCTIONS.items()}}


class ExprPrinter:
    """sympy expression -> source text; ``name(sym)`` spells inputs and temporaries."""

    def __init__(self, syntax: Syntax, name: Callable[[sp.Symbol], str], helper: Callable[[str], str] | None = None):
        self.syntax = syntax
        self.name = name
        self.helper = helper  # protected op name -> helper function name; None: inline the guard

    def __call__(self, expr: sp.Expr) -> str:
        return self.print(expr)

    def print(self, e: sp.Expr) -> str:
        if e.is_Symbol:
            return self.name(e)
        if e.is_Number:
            if not e.is_finite:
                raise FspgenError(f"cannot export the non-finite constant {e}")
            return self.syntax.number(float(e))
        if e.is_Add:
            terms = sorted(e.args, key=sp.default_sort_key)
            out = self.print(terms[0])
            for term in terms[1:]:
                coeff, rest = term.as_coeff_Mul()
                if coeff.is_Number and coeff < 0:
                    out += " - " + self.print(-term)
                else:
                    out += " + " + self.print(term)
            return f"({out})"
        if e.is_Mul:
            coeff, rest = e.as_coeff_Mul()
            if coeff == -1:
                return f"(-{self.print(rest)})"
            return "(" + " * ".join(self.print(a) for a in sorted(e.args, key=sp.default_sort_key)) + ")"
        if e.is_Pow:
            base, exp = e.args
            if exp.is_Integer and exp != 0:
                product = " * ".join([self.print(base)] * abs(int(exp)))
                return f"({product})" if exp > 0 else f"({self.syntax.number(1.0)} / ({product}))"
            raise FspgenError(f"cannot export the power {e}: only integer powers arise from the token set")
        for fn, op in _FUNCS.items():
            if isinstance(e, fn):
                args = [self.print(a) for a in e.args]
                if OPERATORS[op].protected and self.helper is not None:
                    return f"{self.helper(op)}({', '.join(args)})"
                return self.syntax.render_op(op, args)
        raise FspgenError(f"cannot export {type(e).__name__} ({e}): not part of the token set")
