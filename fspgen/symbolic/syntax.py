"""How each target language spells the operators of ``tokens.py``.

A ``Syntax`` gives the main expression of every operator and how to write a
guarded selection; ``render_op`` combines them with the guard and fallback of
``tokens.OPERATORS``. The compiled Python callables, the C helpers and the
Python export all print through here, so a protected operator cannot mean
different things in different places.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import FspgenError
from .tokens import OPERATORS


def float32_literal(value: float) -> str:
    """Shortest decimal that reads back to the same float32, with C's F suffix.

    A value outside float32's range is refused: printed, it would be ``inf`` (no C literal)."""
    if not abs(value) <= float(np.finfo(np.float32).max):
        raise FspgenError(f"the constant {value!r} is outside float32's range (|x| <= 3.4e38); "
                          "the C export cannot represent it")
    v = np.float32(value)
    text = np.format_float_positional(v, unique=True, trim="0") if 1e-4 <= abs(v) < 1e7 or v == 0 else \
        np.format_float_scientific(v, unique=True, trim="0")
    if text.endswith("."):
        text += "0"
    if "." not in text and "e" not in text:
        text += ".0"
    return text + "F"


def float64_literal(value: float) -> str:
    return repr(float(value))


@dataclass(frozen=True)
class Syntax:
    """One language's spelling of the operator set."""

    prims: dict[str, str]          # operator -> format of its main expression, args {0} {1}
    abs_fmt: str                   # |x|
    select_fmt: str                # guard ? main : fallback, fields {c} {a} {b}
    number: Callable[[float], str]

    def __post_init__(self) -> None:
        missing = set(OPERATORS) ^ set(self.prims)
        if missing:
            raise ValueError(f"syntax does not cover exactly the operator set: {sorted(missing)}")

    def guard(self, name: str, args: Sequence[str]) -> str:
        g = OPERATORS[name].guard
        x = args[g.arg]
        if g.kind == "abs_gt":
            return f"{self.abs_fmt.format(x)} > {self.number(g.bound)}"
        return f"{x} <= {self.number(g.bound)}"

    def render_op(self, name: str, args: Sequence[str]) -> str:
        op = OPERATORS[name]
        main = self.prims[name].format(*args)
        if not op.protected:
            return main
        return self.select_fmt.format(c=self.guard(name, args), a=main, b=self.number(op.fallback))


NUMPY = Syntax(
    prims={"add": "({0} + {1})", "sub": "({0} - {1})", "mul": "({0} * {1})", "div": "({0} / {1})",
           "sin": "np.sin({0})", "cos": "np.cos({0})", "exp": "np.exp({0})", "log": "np.log(np.abs({0}))"},
    abs_fmt="np.abs({0})",
    select_fmt="np.where({c}, {a}, {b})",
    # numpy scalars, not Python floats: np.where evaluates both branches, and 1.0 / 0.0 must give inf, not raise
    number=lambda v: f"np.float64({float(v)!r})",
)

MATH = Syntax(
    prims={"add": "({0} + {1})", "sub": "({0} - {1})", "mul": "({0} * {1})", "div": "({0} / {1})",
           "sin": "_sin({0})", "cos": "_cos({0})", "exp": "math.exp({0})", "log": "math.log(abs({0}))"},
    abs_fmt="abs({0})",
    select_fmt="(({a}) if ({c}) else {b})",
    number=float64_literal,
)
"""Scalar Python. ``_sin``/``_cos`` return NaN for infinite arguments like numpy does
(math.sin raises there); they are defined wherever this syntax is printed."""

MATH_PRELUDE = '''\
def _sin(x):
    return math.sin(x) if -1e308 < x < 1e308 else math.nan


def _cos(x):
    return math.cos(x) if -1e308 < x < 1e308 else math.nan
'''

C99 = Syntax(
    prims={"add": "({0} + {1})", "sub": "({0} - {1})", "mul": "({0} * {1})", "div": "({0} / {1})",
           "sin": "f32_sin({0})", "cos": "f32_cos({0})", "exp": "f32_exp({0})", "log": "f32_log(f32_abs({0}))"},
    abs_fmt="f32_abs({0})",
    select_fmt="(({c}) ? ({a}) : {b})",
    number=float32_literal,
)
"""C99 float32. The f32_* math wrappers are defined in the generated file (templates/c/policy.c.j2):
sinf & co. everywhere, explicit casts on avr-libc where the *f names are macros for double functions."""

C_MATH_FUNCTIONS = ("sin", "cos", "exp", "log", "abs")
