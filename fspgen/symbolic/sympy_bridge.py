"""Programs as sympy expressions, simplification, and the numeric guard that vets it.

Protected operators become sympy Functions (``pdiv``, ``plog``, ``pexp``) rather
than ``a/b``, ``log(a)``, ``exp(a)``, so no rewrite can silently drop a guard.
They fold only when their guarded argument is a number, using the thresholds of
``tokens.py``. A simplified form is accepted only if it reproduces the original
actions on a few thousand sampled observations, including points on and next to
every threshold; otherwise the original is kept.
"""

from __future__ import annotations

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


SIMPLIFY_MAX_OPS = 32
"""sympy's ``simplify`` runs on an expression (or, past this, on each additive term) of at most 32 operations
(``sympy.count_ops``) ..."""
SIMPLIFY_POLICY_OPS = 512
"""A policy of more operations than this in all (a global 128-leg law of 256 expressions: ~4,000; any Dim-X policy
of the zoo: under 120) gets the cheap
candidates only (``factor_terms``, ``expand``), no ``simplify``: at ~0.8 s an expression the rewrite of 256 would
take minutes, and a big linear law has little to fold. Counted, not timed, so the result is the same everywhere."""
SIMPLIFY_MAX_NESTING = 10
"""... and at most 10 nested function calls: ``simplify`` of 14 nested sin/exp takes a second, each 4 more
levels about 15 times longer. The bounds are sizes, not seconds, so one policy.json gives the same export on
every machine, idle or loaded (a CPU-time budget once left a shipped controller unsimplified on one machine
and simplified on another). Random 30-token programs within them simplify in under 1.5 s of CPU here."""
EXPAND_MAX_TERMS = 64
"""``expand`` runs where the expanded form has at most 64 terms, counted before expanding (a product of four
two-term sums is 16 terms, of 30 such sums 10^9)."""


@dataclass
class Simplified:
    original: list[sp.Expr]
    simplified: list[sp.Expr]
    accepted: list[bool]
    tokens_before: list[int]
    tokens_after: list[int]
    by_terms: list[bool]     # past the size bound as a whole: simplified one additive term at a time
    rewritten: bool = True   # False: the policy is past SIMPLIFY_POLICY_OPS, only the cheap candidates were tried


def _nesting(expr: sp.Expr) -> int:
    """The deepest chain of nested function calls (sin, cos, the protected operators)."""
    inner = max((_nesting(a) for a in expr.args), default=0)
    return inner + 1 if isinstance(expr, sp.Function) else inner


def _expanded_terms(expr: sp.Expr, cap: int = EXPAND_MAX_TERMS + 1) -> int:
    """How many terms ``expand`` makes of ``expr`` at its top level, and no fewer than inside any function
    argument (``expand`` goes into those too); counted, not computed, and capped at ``cap``."""
    if isinstance(expr, sp.Function):
        return min(cap, max((_expanded_terms(a, cap) for a in expr.args), default=1))
    if expr.is_Add:
        return min(cap, sum(_expanded_terms(a, cap) for a in expr.args))
    if expr.is_Mul:
        n = 1
        for a in expr.args:
            n = min(cap, n * _expanded_terms(a, cap))
        return n
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        return min(cap, _expanded_terms(expr.base, cap) ** min(int(expr.exp), 64))
    return 1


def _affordable(expr: sp.Expr) -> bool:
    return sp.count_ops(expr) <= SIMPLIFY_MAX_OPS and _nesting(expr) <= SIMPLIFY_MAX_NESTING


def _try(rewrite, expr: sp.Expr) -> sp.Expr | None:
    try:
        return rewrite(expr)
    except Exception:  # noqa: BLE001 (a rewrite that fails is just not a candidate)
        return None


def _simplify_one(expr: sp.Expr, rewrite: bool = True) -> tuple[sp.Expr, bool]:
    """(the smallest candidate, whether ``simplify`` ran term by term). Candidates: the expression, its
    ``factor_terms``, its ``expand`` (within ``EXPAND_MAX_TERMS``), and ``simplify`` of the whole (within the
    size bounds) or else of each additive term of the expanded form that is within them; the first smallest
    by tokens wins, so the choice is the same everywhere."""
    candidates = [expr, _try(sp.factor_terms, expr)]
    expanded = _try(sp.expand, expr) if _expanded_terms(expr) <= EXPAND_MAX_TERMS else None
    candidates.append(expanded)
    by_terms = not _affordable(expr)
    if not rewrite:
        pass
    elif not by_terms:
        candidates.append(_try(lambda e: sp.simplify(e, ratio=1.0), expr))
    else:
        terms = sp.Add.make_args(expanded if expanded is not None else expr)
        simplified = [(_try(lambda e: sp.simplify(e, ratio=1.0), t) if _affordable(t) else None) for t in terms]
        candidates.append(sp.Add(*[t if u is None else u for t, u in zip(terms, simplified)]))
    return min((c for c in candidates if c is not None), key=count_tokens), by_terms


def simplify_program(program: Program, probes: int = 2000, tolerance: float = 1e-6) -> Simplified:
    """Simplify every expression; keep the original where the numeric guard disagrees."""
    syms = input_symbols(program.n_inputs)
    original = [to_sympy(t, syms) for t in program.trees]
    X = probe_points(program.n_inputs, probes)
    reference = evaluate(program, X)
    simplified, accepted, by_terms = [], [], []
    rewrite = sum(sp.count_ops(e) for e in original) <= SIMPLIFY_POLICY_OPS
    for j, expr in enumerate(original):
        cand, partial = _simplify_one(expr, rewrite)
        ok = np.allclose(numeric([cand], program.n_inputs)(X)[:, 0], reference[:, j], rtol=tolerance, atol=tolerance)
        simplified.append(cand if ok else expr)
        accepted.append(bool(ok))
        by_terms.append(partial)
    return Simplified(original, simplified, accepted, [len(e) for e in program.expressions],
                      [count_tokens(e) for e in simplified], [b and rewrite for b in by_terms], rewrite)


def to_latex(expr: sp.Expr) -> str:
    return sp.latex(expr)
