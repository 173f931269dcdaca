"""Programs as sympy expressions, simplification, and the numeric guard that vets it.

Protected operators become sympy Functions (``pdiv``, ``plog``, ``pexp``) rather
than ``a/b``, ``log(a)``, ``exp(a)``, so no rewrite can silently drop a guard.
They fold only when their guarded argument is a number, using the thresholds of
``tokens.py``. A simplified form is accepted only if it reproduces the original
actions on a few thousand sampled observations, including points on and next to
every threshold; otherwise the original is kept.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .evaluate import _numpy_apply, evaluate, finish
from .program import Node, Program
from .tokens import OPERATORS, threshold_probes


def _fold(name: str, args: tuple) -> sp.Expr:
    """The main expression of a protected operator whose guarded argument is a number that passes."""
    if name == "div":
        return args[0] / args[1]  # exact (rational) for two numbers, symbolic otherwise
    return sp.Float(OPERATORS[name].main(*(float(a) for a in args)))  # unary: the argument is the number


def _protected_function(name: str) -> type[sp.Function]:
    """A sympy Function for protected operator ``name`` whose folding follows ``tokens.OPERATORS``."""
    op = OPERATORS[name]

    def eval_(cls, *args):  # noqa: ARG001 (sympy's classmethod signature)
        x = args[op.guard.arg]
        if not x.is_Number:
            return None
        if not op.guard.holds([float(a) if a.is_Number else 0.0 for a in args]):
            return sp.Float(op.fallback)
        return _fold(name, args)

    return type(f"p{name}", (sp.Function,), {
        "nargs": op.arity, "eval": classmethod(eval_), "__module__": __name__,
        "__doc__": f"Protected {name} (tokens.OPERATORS[{name!r}]): folds only on a numeric guarded argument."})


PROTECTED_FUNCTIONS: dict[str, type[sp.Function]] = {
    name: _protected_function(name) for name, op in OPERATORS.items() if op.protected}
pdiv, plog, pexp = PROTECTED_FUNCTIONS["div"], PROTECTED_FUNCTIONS["log"], PROTECTED_FUNCTIONS["exp"]
_PLAIN = {"add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
          "sin": sp.sin, "cos": sp.cos}
assert set(_PLAIN) | set(PROTECTED_FUNCTIONS) == set(OPERATORS)


def input_symbols(n: int) -> list[sp.Symbol]:
    return [sp.Symbol(f"s{i}", real=True) for i in range(n)]


def to_sympy(node: Node, symbols: list[sp.Symbol]) -> sp.Expr:
    if node.kind == "input":
        return symbols[node.index]
    if node.kind == "const":
        # whole numbers as Integers so that 1.0*x simplifies to x and 5.0 - 5.0 cancels exactly
        v = node.value
        return sp.Integer(int(v)) if v.is_integer() and abs(v) < 2 ** 53 else sp.Float(v)
    args = [to_sympy(c, symbols) for c in node.children]
    fn = PROTECTED_FUNCTIONS.get(node.name) or _PLAIN[node.name]
    return fn(*args)


_NUMPY_MODULE = {fn.__name__: (lambda name: lambda *a: _numpy_apply(name, [np.asarray(x, float) for x in a]))(name)
                 for name, fn in PROTECTED_FUNCTIONS.items()}


def numeric(exprs: list[sp.Expr], n_inputs: int):
    """Vectorised numpy function X (rows, inputs) -> finished (rows, n) for sympy forms."""
    syms = input_symbols(n_inputs)
    fns = [sp.lambdify([syms], e, modules=[_NUMPY_MODULE, "numpy"]) for e in exprs]

    def run(X: np.ndarray) -> np.ndarray:
        cols = X.T
        with np.errstate(all="ignore"):
            raw = [np.broadcast_to(np.asarray(f(cols), dtype=float), (X.shape[0],)) for f in fns]
        return finish(np.stack(raw, axis=-1))

    return run


def probe_points(n_inputs: int, rows: int = 2000, seed: int = 0) -> np.ndarray:
    """Observations for the numeric guard: typical values plus threshold neighbourhoods."""
    rng = np.random.default_rng(seed)
    X = rng.normal(0.0, 1.0, (rows, n_inputs))
    X[: rows // 4] *= 5.0
    edges = np.array(threshold_probes())
    k = rows // 4
    X[k: 2 * k] = rng.choice(edges, size=(k, n_inputs))
    return X


def count_tokens(expr: sp.Expr) -> int:
    """Size of a sympy expression in the prefix language's tokens, so before/after counts compare.

    sympy stores ``a - b`` as ``Add(a, Mul(-1, b))`` and ``a / b`` as ``Mul(a, Pow(b, -1))``; counted
    node by node those would look bigger than the ``sub``/``div`` they are. Here an n-ary sum or
    product costs n-1 binary operators, a subtracted term or a divisor costs what it holds, a
    leading minus one token, and ``x**k`` (k a small positive integer) the k-1 ``mul`` it means.
    """
    if not expr.args:
        return 1
    if isinstance(expr, sp.Add):
        return len(expr.args) - 1 + sum(count_tokens(-a if a.could_extract_minus_sign() else a) for a in expr.args)
    if isinstance(expr, sp.Mul):
        coeff, rest = expr.as_coeff_Mul()
        if coeff == -1:
            return 1 + count_tokens(rest)
        factors = expr.args
        return len(factors) - 1 + sum(count_tokens(f.base) if f.is_Pow and f.exp == -1 else count_tokens(f)
                                      for f in factors)
    if expr.is_Pow and expr.exp.is_Integer and 1 < expr.exp <= 8:
        return int(expr.exp) - 1 + int(expr.exp) * count_tokens(expr.base)
    return 1 + sum(count_tokens(a) for a in expr.args)


SIMPLIFY_SECONDS = 2.0
"""CPU-time budget of sympy's rewrites per expression: ``simplify`` of 20 nested sin/exp does not
finish in a minute. Past it the exact, unsimplified form is kept (and reported). CPU time of this
process, not wall time: an export must not change because other jobs share the machine (a wall-time
budget kept a shipped controller unsimplified while two trainings ran)."""


@dataclass
class Simplified:
    original: list[sp.Expr]
    simplified: list[sp.Expr]
    accepted: list[bool]
    tokens_before: list[int]
    tokens_after: list[int]
    timed_out: list[bool]


class _OutOfTime(Exception):
    pass


@contextmanager
def _time_limit(seconds: float):
    """Raise _OutOfTime in this block after ``seconds`` of this process's user CPU time (a SIGVTALRM
    timer; main thread only, else no limit)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def expire(signum, frame):  # noqa: ARG001
        raise _OutOfTime

    previous = signal.signal(signal.SIGVTALRM, expire)
    signal.setitimer(signal.ITIMER_VIRTUAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_VIRTUAL, 0)
        signal.signal(signal.SIGVTALRM, previous)


def _simplify_one(expr: sp.Expr, seconds: float) -> tuple[sp.Expr, bool]:
    """(smallest candidate, whether the budget ran out)."""
    candidates = [expr]
    try:
        with _time_limit(seconds):
            for rewrite in (lambda e: sp.simplify(e, ratio=1.0), sp.expand, sp.factor_terms):
                try:
                    candidates.append(rewrite(expr))
                except _OutOfTime:
                    raise
                except Exception:  # noqa: BLE001 (a rewrite that fails is just not a candidate)
                    continue
    except _OutOfTime:
        return expr, True
    return min(candidates, key=count_tokens), False


def simplify_program(program: Program, probes: int = 2000, tolerance: float = 1e-6,
                     seconds: float = SIMPLIFY_SECONDS) -> Simplified:
    """Simplify every expression; keep the original where the numeric guard disagrees or time runs out."""
    syms = input_symbols(program.n_inputs)
    original = [to_sympy(t, syms) for t in program.trees]
    X = probe_points(program.n_inputs, probes)
    reference = evaluate(program, X)
    simplified, accepted, timed_out = [], [], []
    for j, expr in enumerate(original):
        cand, late = _simplify_one(expr, seconds)
        ok = not late and np.allclose(numeric([cand], program.n_inputs)(X)[:, 0], reference[:, j],
                                      rtol=tolerance, atol=tolerance)
        simplified.append(cand if ok else expr)
        accepted.append(bool(ok))
        timed_out.append(late)
    return Simplified(original, simplified, accepted,
                      [len(e) for e in program.expressions], [count_tokens(e) for e in simplified], timed_out)


def to_latex(expr: sp.Expr) -> str:
    return sp.latex(expr)
