"""Programs as torch functions of their numbers: the evaluator that gradient-based fitting differentiates.

ARS (``train/fitting.py``) treats a template's numbers as a black box; a critic-guided fit (deterministic policy
gradient: TD3 with a symbolic actor, ``bench/critic_polish.py``) needs d action / d number. This evaluator walks a
template (token lists whose numbers are parameter slots, ``fitting.Template``) over a batch of rows in torch, one
parameter vector for all.

It derives from ``tokens.OPERATORS`` like every other backend: the main expressions and each protected operator's
guard and fallback. Two choices are about gradients, not values (``tests/test_symbolic.py`` checks the values
against the numpy evaluator):

* a protected operator evaluates its main expression on a *safe* argument where the guard fails (one the guard
  accepts), then selects the fallback there: ``where(ok, main(x), fallback)`` alone would back-propagate
  ``0 * inf = nan`` from the branch it discards (``log`` at 0, ``div`` by 0);
* the finish rule (NaN -> 0, clip to [-1, 1]) passes a saturated action's gradient through the clip only where
  a descent step would bring the action back inside: a gait that holds its motors at the limit (the zoo's
  2-leg one does in 71 % of its steps) still learns to let go, and no number drifts on a push against a limit
  that cannot move the action.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

from .tokens import OPERATORS, Guard, parse_constant, parse_input

_TORCH_MAIN: dict[str, Callable] = {
    "add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b, "div": lambda a, b: a / b,
    "sin": lambda a: a.sin(), "cos": lambda a: a.cos(), "exp": lambda a: a.exp(), "log": lambda a: a.abs().log(),
}
if set(_TORCH_MAIN) != set(OPERATORS):
    raise RuntimeError("the torch evaluator does not cover exactly tokens.OPERATORS")

Template = Sequence[Sequence["str | int"]]
Tree = Callable  # (X, theta) -> raw values


def _safe(guard: Guard) -> float:
    """An argument the guard accepts (what a protected operator computes on where it takes the fallback)."""
    return max(1.0, 2.0 * guard.bound) if guard.kind == "abs_gt" else guard.bound


def _apply(name: str, args: list):
    import torch

    op = OPERATORS[name]
    if not op.protected:
        return _TORCH_MAIN[name](*args)
    g = op.guard
    x = args[g.arg]
    ok = g.holds(args)  # elementwise on tensors: abs() and the comparisons are torch's
    safe = list(args)
    safe[g.arg] = torch.where(ok, x, torch.full_like(x, _safe(g)))
    return torch.where(ok, _TORCH_MAIN[name](*safe), torch.full_like(x, op.fallback))


def _parse(tokens: Sequence["str | int"], at: int) -> tuple[Tree, int]:
    tok = tokens[at]
    if isinstance(tok, int):
        return (lambda X, theta, k=tok: theta[k].expand(X.shape[0])), at + 1
    if tok in OPERATORS:
        children = []
        at += 1
        for _ in range(OPERATORS[tok].arity):
            child, at = _parse(tokens, at)
            children.append(child)
        return (lambda X, theta, n=tok, cs=tuple(children): _apply(n, [c(X, theta) for c in cs])), at
    index = parse_input(tok)
    if index is not None:
        return (lambda X, theta, i=index: X[:, i]), at + 1
    value = parse_constant(tok)
    if value is None:
        raise ValueError(f"unknown token {tok!r}")
    return (lambda X, theta, v=value: X.new_full((X.shape[0],), v)), at + 1


class TorchProgram:
    """A template compiled once into torch closures: ``raw(X, theta)`` -> (rows, outputs), unfinished."""

    def __init__(self, template: Template) -> None:
        self.trees: list[Tree] = []
        for expr in template:
            tree, end = _parse(list(expr), 0)
            if end != len(expr):
                raise ValueError("a template expression has tokens past its end")
            self.trees.append(tree)

    def raw(self, X, theta):
        import torch

        return torch.stack([t(X, theta) for t in self.trees], dim=-1)

    def __call__(self, X, theta):
        """Finished actions (NaN -> 0, clipped to [-1, 1]), differentiable as ``finish`` says."""
        return finish(self.raw(X, theta))


def finish(raw):
    """``spec.finish`` in value; in gradient, the identity inside [-1, 1] and, past a limit, only for a loss that
    descends inward (a loss to minimise: an actor's ``-Q``)."""
    import torch

    return _finish_function().apply(torch.nan_to_num(raw, nan=0.0, posinf=1.0, neginf=-1.0))


@functools.cache
def _finish_function():
    """The clip as an autograd function, defined on first use so that importing this module imports no torch."""
    import torch

    class Finish(torch.autograd.Function):
        @staticmethod
        def forward(ctx, raw):
            ctx.save_for_backward(raw)
            return raw.clamp(-1.0, 1.0)

        @staticmethod
        def backward(ctx, grad):
            (raw,) = ctx.saved_tensors
            inward = ((raw > 1.0) & (grad > 0)) | ((raw < -1.0) & (grad < 0))
            return torch.where((raw.abs() <= 1.0) | inward, grad, torch.zeros_like(grad))

    return Finish
