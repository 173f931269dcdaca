"""The token library and the protected operators: the one definition of the language.

Every backend (numpy evaluator, compiled Python, sympy, C and Python exporters)
derives its code from the tables here (``Syntax`` refuses a spelling that does not cover
exactly this operator set; ``tests/test_symbolic.py`` checks every backend against
``interpret``, the reference built from ``Operator.main`` and ``Guard.holds``).

Protected operators are ``guard ? main : fallback``. The thresholds are powers of
two and the saturation bound of ``exp`` is small, so that:

* the threshold is the same number in float32 and float64 (``2**-10`` is exact
  in both, ``1e-3`` is not), so both precisions take the same branch for the
  same input;
* no protected operator overflows float32 on its own (``exp`` stops at e**20 ≈
  4.9e8; float32 would overflow past e**88.7);
* a NaN argument fails every guard and yields the fallback in every backend
  (comparisons with NaN are false in C, numpy and Python alike).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

DIV_EPS = 2.0 ** -10
"""div(a, b) = a / b if |b| > DIV_EPS else 1.0"""
LOG_EPS = 2.0 ** -10
"""log(a) = log(|a|) if |a| > LOG_EPS else 0.0"""
EXP_MAX = 20.0
"""exp(a) = exp(a) if a <= EXP_MAX else exp(EXP_MAX)"""

DEFAULT_CONSTANTS = ("0.1", "1.0", "5.0")


@dataclass(frozen=True)
class Guard:
    """Condition under which a protected operator computes its main expression.

    ``kind`` is "abs_gt" (|arg| > bound) or "le" (arg <= bound).
    """

    arg: int
    kind: str
    bound: float

    def holds(self, args: "tuple[float, ...] | list[float]") -> bool:
        """Whether the main expression applies to these (scalar) arguments; False for NaN."""
        x = args[self.arg]
        return abs(x) > self.bound if self.kind == "abs_gt" else x <= self.bound


@dataclass(frozen=True)
class Operator:
    """A function token: name, arity, and for protected operators the guard and fallback."""

    name: str
    arity: int
    main: Callable[..., float]  # scalar reference of the main expression (Python floats)
    guard: Guard | None = None
    fallback: float | None = None
    commutative: bool = False  # f(a, b) == f(b, a) bit for bit in IEEE arithmetic

    @property
    def protected(self) -> bool:
        return self.guard is not None


OPERATORS: dict[str, Operator] = {op.name: op for op in (
    Operator("add", 2, lambda a, b: a + b, commutative=True),
    Operator("sub", 2, lambda a, b: a - b),
    Operator("mul", 2, lambda a, b: a * b, commutative=True),
    Operator("div", 2, lambda a, b: a / b, Guard(1, "abs_gt", DIV_EPS), 1.0),
    Operator("sin", 1, lambda a: math.sin(a) if math.isfinite(a) else math.nan),
    Operator("cos", 1, lambda a: math.cos(a) if math.isfinite(a) else math.nan),
    Operator("exp", 1, math.exp, Guard(0, "le", EXP_MAX), math.exp(EXP_MAX)),
    Operator("log", 1, lambda a: math.log(abs(a)), Guard(0, "abs_gt", LOG_EPS), 0.0),
)}
"""Main expressions: add a+b, sub a-b, mul a*b, div a/b, sin, cos, exp, log(|a|). sin and cos of an
infinite argument are NaN (as in numpy and C; Python's math raises), so the finish rule makes them 0."""


def threshold_probes() -> tuple[float, ...]:
    """Arguments on, beside and across every protected operator's threshold (for numeric guards and tests)."""
    out: list[float] = [0.0, 1.0, -1.0]
    for op in OPERATORS.values():
        if op.guard is not None:
            b = op.guard.bound
            out += [b, -b, b * (1 + 1e-6), b * (1 - 1e-6), b + 5.0]
    return tuple(dict.fromkeys(out))

TRIG = frozenset({"sin", "cos"})
INVERSE_PAIRS = frozenset({("exp", "log"), ("log", "exp")})


def input_name(i: int) -> str:
    return f"s{i}"


_INPUT = re.compile(r"s(0|[1-9][0-9]{0,5})\Z")
_CONSTANT = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]{1,3})?\Z")
MAX_CONSTANT_CHARS = 40
"""Constants are ASCII decimals: an optional sign, digits with an optional point (or a point and
digits), an optional exponent of at most three digits, at most 40 characters in all. No spaces,
underscores, non-ASCII digits, ``inf`` or ``nan`` (each of which ``float()`` would accept)."""


def parse_input(token: str) -> int | None:
    """Index of an input token ``sK`` (ASCII digits, no leading zero), or None when the token is no input."""
    m = _INPUT.match(token)
    return int(m.group(1)) if m else None


def parse_constant(token: str) -> float | None:
    """Value of a decimal constant token (the grammar of ``MAX_CONSTANT_CHARS``'s note), or None."""
    if len(token) > MAX_CONSTANT_CHARS or not _CONSTANT.match(token):
        return None
    return float(token)


def arity(token: str) -> int:
    """Arity of any valid token (0 for inputs and constants)."""
    op = OPERATORS.get(token)
    return op.arity if op else 0


@dataclass(frozen=True)
class Library:
    """The tokens a generator may sample: operators, ``n_inputs`` inputs, constants."""

    n_inputs: int
    operators: tuple[str, ...] = tuple(OPERATORS)
    constants: tuple[str, ...] = DEFAULT_CONSTANTS

    @property
    def tokens(self) -> tuple[str, ...]:
        return self.operators + tuple(input_name(i) for i in range(self.n_inputs)) + self.constants

    def arities(self) -> list[int]:
        return [arity(t) for t in self.tokens]
