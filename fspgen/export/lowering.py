"""From a policy to the straight-line program every exporter prints.

Steps: sympy simplification (with its numeric guard), one ``cse`` over all
expressions, then a split of the common subexpressions into those that are the
same for every leg (hull, lidar: computed once per step) and those that depend on
the leg (clock with phase, joint state: computed inside the leg loop).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import sympy as sp

from ..policy import Policy
from ..spec import LEG_LOCAL_INPUTS
from ..symbolic.sympy_bridge import input_symbols, simplify_program


@dataclass
class Lowered:
    """A policy ready to print: shared temporaries, per-leg temporaries, outputs."""

    policy: Policy
    inputs: list[int]                         # input indices the program reads
    shared: list[tuple[sp.Symbol, sp.Expr]]   # computed once per step
    local: list[tuple[sp.Symbol, sp.Expr]]    # computed per leg (Dim-X) or once (global)
    outputs: list[sp.Expr]
    raw_equations: list[str]
    simplified_equations: list[str]
    tokens_before: list[int]
    tokens_after: list[int]
    digest: str
    timed_out: list[int]                      # outputs whose simplification ran out of time (kept exact)


def policy_digest(policy: Policy) -> str:
    """sha256 of the canonical policy JSON (provenance in generated files)."""
    canon = json.dumps(policy.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canon.encode()).hexdigest()


def lower(policy: Policy) -> Lowered:
    simp = simplify_program(policy.program)
    temps = sp.numbered_symbols("c")
    replacements, reduced = sp.cse(simp.simplified, symbols=temps, optimizations="basic")
    syms = input_symbols(policy.input_dim)
    sym_index = {s: i for i, s in enumerate(syms)}
    used = sorted({sym_index[s] for e in simp.simplified for s in e.free_symbols if s in sym_index})

    shared, local = [], []
    leg_dependent: set[sp.Symbol] = {syms[i] for i in LEG_LOCAL_INPUTS if i < len(syms)} if policy.dimx else set(syms)
    for sym, expr in replacements:
        if expr.free_symbols & leg_dependent:
            leg_dependent.add(sym)
            local.append((sym, expr))
        else:
            shared.append((sym, expr))
    return Lowered(
        policy=policy, inputs=used, shared=shared, local=local, outputs=list(reduced),
        raw_equations=policy.program.infix(), simplified_equations=[sp.sstr(e) for e in simp.simplified],
        tokens_before=simp.tokens_before, tokens_after=simp.tokens_after, digest=policy_digest(policy),
        timed_out=[j for j, late in enumerate(simp.timed_out) if late])

