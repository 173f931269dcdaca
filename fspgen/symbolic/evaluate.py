"""Evaluating programs: a vectorised tree walker, compiled callables, a naive reference.

* ``evaluate`` walks the tree once with numpy over a whole batch of observations
  (best when there are many rows and the program is used once).
* ``compile_program`` prints the program as Python source once and compiles it:
  flavour "numpy" works on a (rows, inputs) array, flavour "math" on a plain
  sequence of floats for one row (the fastest for a single walker's step).
* ``interpret`` is the naive recursive per-row interpreter, kept as the
  benchmark baseline and as an independent check in the property tests.

Every path ends with ``spec.finish``: NaN becomes 0, then clip to [-1, 1] (an infinity saturates).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..spec import finish, finish_scalar
from .program import Node, Program
from .syntax import MATH, MATH_PRELUDE, NUMPY, Syntax
from .tokens import OPERATORS

_NUMPY_MAIN: dict[str, Callable[..., np.ndarray]] = {
    "add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide,
    "sin": np.sin, "cos": np.cos, "exp": np.exp, "log": lambda a: np.log(np.abs(a)),
}


def _numpy_apply(name: str, args: list[np.ndarray]) -> np.ndarray:
    op = OPERATORS[name]
    main = _NUMPY_MAIN[name](*args)
    if not op.protected:
        return main
    x = args[op.guard.arg]
    ok = np.abs(x) > op.guard.bound if op.guard.kind == "abs_gt" else x <= op.guard.bound
    return np.where(ok, main, op.fallback)


def evaluate_node(node: Node, X: np.ndarray) -> np.ndarray:
    """Raw (unfinished) value of one tree on every row of X (rows, inputs)."""
    if node.kind == "input":
        return X[:, node.index]
    if node.kind == "const":
        return np.full(X.shape[0], node.value)
    return _numpy_apply(node.name, [evaluate_node(c, X) for c in node.children])


def evaluate(program: Program, X: np.ndarray) -> np.ndarray:
    """(rows, inputs) -> (rows, n_outputs) finished actions."""
    X = np.atleast_2d(np.asarray(X, dtype=np.float64))
    with np.errstate(all="ignore"):
        raw = np.stack([evaluate_node(t, X) for t in program.trees], axis=-1)
    return finish(raw)


def interpret(node: Node, row: Sequence[float]) -> float:
    """Naive recursive scalar interpreter over ``tokens.OPERATORS`` (baseline and cross-check; not finished)."""
    if node.kind == "input":
        return float(row[node.index])
    if node.kind == "const":
        return node.value
    args = [interpret(c, row) for c in node.children]
    op = OPERATORS[node.name]
    if op.protected and not op.guard.holds(args):
        return op.fallback
    return op.main(*args)


def print_node(node: Node, syntax: Syntax, inputs: Callable[[int], str],
               helper: Callable[[str], str] | None = None) -> str:
    """Source text of one tree in ``syntax``; ``inputs(i)`` spells input i.

    With ``helper``, protected operators become calls of named helper functions, so
    their arguments are evaluated once (an inline guard repeats its argument, which
    grows exponentially with nested protected operators).
    """
    if node.kind == "input":
        return inputs(node.index)
    if node.kind == "const":
        return syntax.number(node.value)
    args = [print_node(c, syntax, inputs, helper) for c in node.children]
    if helper is not None and OPERATORS[node.name].protected:
        return f"{helper(node.name)}({', '.join(args)})"
    return syntax.render_op(node.name, args)


def helper_source(syntax: Syntax, name_of: Callable[[str], str] = lambda op: f"_{op}") -> str:
    """Python definitions of the protected-operator helpers for ``syntax``."""
    out = []
    for name, op in OPERATORS.items():
        if op.protected:
            params = ["a", "b"][: op.arity]
            out.append(f"def {name_of(name)}({', '.join(params)}):\n    return {syntax.render_op(name, params)}\n")
    return "\n".join(out)


def _numpy_source(program: Program) -> str:
    # broadcast_to: an expression without inputs is a scalar, still one value per row
    body = ", ".join(f"np.broadcast_to({print_node(t, NUMPY, lambda i: f'X[:, {i}]', _helper)}, rows)"
                     for t in program.trees)
    return helper_source(NUMPY) + (
        "def policy(X):\n"
        "    rows = (X.shape[0],)\n"
        "    with np.errstate(all='ignore'):\n"
        f"        raw = np.stack([{body}], axis=-1)\n"
        "    return finish(raw)\n"
    )


def _helper(op: str) -> str:
    return f"_{op}"


def _math_source(program: Program) -> str:
    lines = ["def policy(s):"]
    for j, t in enumerate(program.trees):
        lines.append(f"    v{j} = {print_node(t, MATH, lambda i: f's[{i}]', _helper)}")
    lines.append("    return [" + ", ".join(f"finish_scalar(v{j})" for j in range(program.n_outputs)) + "]")
    return MATH_PRELUDE + "\n\n" + helper_source(MATH) + "\n" + "\n".join(lines) + "\n"


def compile_program(program: Program, flavour: str = "numpy") -> Callable:
    """A callable compiled once from generated source (see the module docstring)."""
    if flavour == "numpy":
        src, scope = _numpy_source(program), {"np": np, "finish": finish}
    elif flavour == "math":
        src, scope = _math_source(program), {"math": math, "finish_scalar": finish_scalar}
    else:
        raise ValueError(f"unknown flavour {flavour!r}")
    exec(compile(src, f"<fspgen policy {flavour}>", "exec"), scope)  # noqa: S102 (our own printer's output)
    fn = scope["policy"]
    fn.source = src
    return fn
