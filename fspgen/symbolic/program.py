"""Prefix-order programs: one expression per action dimension, parsed and validated.

A ``Program`` is what the generator samples and what policy.json stores: a tuple
of expressions, each a pre-order token list. Parsing turns each into a small tree
(``Node``) that every backend walks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..errors import FspgenError, shown
from .tokens import OPERATORS, parse_constant, parse_input


@dataclass(frozen=True)
class Node:
    """An expression tree node: an operator with children, an input, or a constant."""

    kind: str            # "op" | "input" | "const"
    name: str            # operator name, input token, or constant token
    children: tuple["Node", ...] = ()
    index: int = -1      # input index
    value: float = 0.0   # constant value

    def walk(self):
        yield self
        for child in self.children:
            yield from child.walk()

    @property
    def depth(self) -> int:
        return 1 + max((c.depth for c in self.children), default=0)


def canonical_tokens(tokens: Sequence[str]) -> tuple[str, ...]:
    """One spelling per expression up to operand order of commutative operators.

    IEEE addition and multiplication are commutative bit for bit, so ``add s1 s0`` and
    ``add s0 s1`` give identical actions everywhere; the evaluator's cache keys on this form so
    that the second is not simulated again. (Associativity is not exact, so no regrouping.)
    Assumes a valid expression, as sampled by the generator.
    """
    pos = 0

    def take() -> tuple[str, ...]:
        nonlocal pos
        tok = tokens[pos]
        pos += 1
        op = OPERATORS.get(tok)
        if op is None:
            return (tok,)
        kids = [take() for _ in range(op.arity)]
        if op.commutative:
            kids.sort()
        return (tok,) + tuple(t for kid in kids for t in kid)

    return take()


MAX_DEPTH = 48
"""Deepest expression accepted: every evaluator and printer recurses on depth, and the compiled
evaluator's source nests parentheses (Python's parser stops at 200)."""
MAX_TOKENS = 8192
"""Longest expression accepted (a 128-leg global linear law has about 2,000 tokens)."""


def parse_expression(tokens: Sequence[str], n_inputs: int | None = None, where: str = "expression") -> Node:
    """Parse one pre-order token list; FspgenError names the position and the reason."""
    if isinstance(tokens, (str, bytes)) or not isinstance(tokens, Sequence):
        raise FspgenError(f"{where}: must be a list of tokens, got {type(tokens).__name__}")
    if len(tokens) == 0:
        raise FspgenError(f"{where}: is empty")
    if len(tokens) > MAX_TOKENS:
        raise FspgenError(f"{where}: {len(tokens)} tokens, at most {MAX_TOKENS}")
    pos = 0

    def take(depth: int = 1) -> Node:
        nonlocal pos
        if depth > MAX_DEPTH:
            raise FspgenError(f"{where}: nested deeper than {MAX_DEPTH} levels")
        if pos >= len(tokens):
            raise FspgenError(f"{where}: incomplete, an operator is missing {len(tokens) - pos + 1} or more arguments")
        tok = tokens[pos]
        here = pos
        pos += 1
        if not isinstance(tok, str):
            raise FspgenError(f"{where}[{here}]: token must be a string, got {shown(tok)}")
        op = OPERATORS.get(tok)
        if op is not None:
            return Node("op", tok, tuple(take(depth + 1) for _ in range(op.arity)))
        idx = parse_input(tok)
        if idx is not None:
            if n_inputs is not None and idx >= n_inputs:
                raise FspgenError(f"{where}[{here}]: input {tok} out of range, the policy's input has {n_inputs} values")
            return Node("input", tok, index=idx)
        value = parse_constant(tok)
        if value is not None:
            if not math.isfinite(value):
                raise FspgenError(f"{where}[{here}]: constant {shown(tok)} is not finite")
            return Node("const", tok, value=value)
        raise FspgenError(f"{where}[{here}]: unknown token {shown(tok)}")

    root = take()
    if pos != len(tokens):
        raise FspgenError(f"{where}: {len(tokens) - pos} trailing token(s) after a complete expression: {list(tokens[pos:])}")
    return root


def to_prefix(node: Node) -> list[str]:
    return [n.name for n in node.walk()]


_INFIX = {"add": "+", "sub": "-", "mul": "*", "div": "/"}


def to_infix(node: Node) -> str:
    """Readable infix text; protected operators keep their names (their guards matter)."""
    if node.kind != "op":
        return node.name
    args = [to_infix(c) for c in node.children]
    if node.name in ("add", "sub", "mul"):
        return f"({args[0]} {_INFIX[node.name]} {args[1]})"
    return f"{node.name}({', '.join(args)})"


@dataclass(frozen=True)
class Program:
    """A multi-expression policy: ``expressions[j]`` computes action j from inputs s0…s{n-1}."""

    expressions: tuple[tuple[str, ...], ...]
    n_inputs: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "trees", tuple(
            parse_expression(e, self.n_inputs, f"expressions[{j}]") for j, e in enumerate(self.expressions)))

    @classmethod
    def from_lists(cls, expressions: Sequence[Sequence[str]], n_inputs: int) -> "Program":
        if isinstance(expressions, (str, bytes)) or not isinstance(expressions, Sequence):
            raise FspgenError("expressions: must be a list of token lists")
        return cls(tuple(tuple(e) if isinstance(e, (list, tuple)) else e for e in expressions), n_inputs)

    @property
    def n_outputs(self) -> int:
        return len(self.expressions)

    @property
    def length(self) -> int:
        return sum(len(e) for e in self.expressions)

    @property
    def depth(self) -> int:
        return max(t.depth for t in self.trees)

    def infix(self) -> list[str]:
        return [to_infix(t) for t in self.trees]

    def key(self) -> tuple[tuple[str, ...], ...]:
        """Canonical identity (the evaluator's cache key)."""
        return self.expressions
