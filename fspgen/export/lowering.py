"""From a policy to the straight-line program every exporter prints.

Steps: sympy simplification (with its numeric guard), one ``cse`` over all
expressions, then a split of the common subexpressions into those that are the
same for every leg (hull, lidar: computed once per step) and those that depend on
the leg (clock with phase, joint state: computed inside the leg loop).

With Dim-X, ``hoist_phases`` goes one step further: the subexpressions that depend on the
leg only through its phase, its clock ``s0`` and its side ``s20`` (``sin(s0)``, ``exp(1.2*s0)``,
``1.5*s0 + 0.4*s20``), are the same for every leg that shares a phase, so they become
*phase temporaries*, computed once per distinct
phase (2 for the alternating gait, whatever the leg count) and looked up per leg; and
``hoist_step_invariant`` moves the parts of a per-leg expression that read only step-wide values
(the hull and lidar terms of a trained policy's feedback law) out of the leg loop.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace

import sympy as sp

from ..policy import Policy
from ..spec import LEG_LOCAL_INPUTS, PHASE_INPUTS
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
    by_terms: list[int]                       # outputs too large to simplify whole: simplified term by term
    phase: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)  # per distinct phase (hoist_phases)
    rewritten: bool = True                    # False: past SIMPLIFY_POLICY_OPS, folded but not simplified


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
        by_terms=[j for j, partial in enumerate(simp.by_terms) if partial], rewritten=simp.rewritten)



def hoist_step_invariant(low: Lowered) -> Lowered:
    """Compute once per step what every leg computes alike: ``h0, h1, ...`` shared temporaries.

    With Dim-X a per-leg expression such as ``0.3 - 4.3*s10 + 2.6*s2 - 0.04*s5 + sin(...)`` (the
    polish's feedback law) has a part that reads only hull and lidar inputs; that part is the same
    for every leg. Maximal step-wide subtrees are replaced, and in a sum or product the step-wide
    operands (numbers included) are grouped into one temporary: a regrouping that changes float
    rounding only (~1 ulp of the sum; the C target's float32 check runs on the hoisted program).
    """
    policy = low.policy
    if not policy.dimx:
        return low
    syms = input_symbols(policy.input_dim)
    per_leg = {syms[i] for i in LEG_LOCAL_INPUTS if i < len(syms)} | {sym for sym, _ in low.local}
    hoisted: list[tuple[sp.Symbol, sp.Expr]] = []
    names = sp.numbered_symbols("h")

    def step_wide(e: sp.Expr) -> bool:
        return not (e.free_symbols & per_leg)

    def temp(e: sp.Expr) -> sp.Symbol:
        sym = next(names)
        hoisted.append((sym, e))
        return sym

    def hoist(e: sp.Expr) -> sp.Expr:
        if e.is_Atom:
            return e
        if step_wide(e):
            return temp(e)
        if isinstance(e, (sp.Add, sp.Mul)):
            wide = [a for a in e.args if step_wide(a)]
            if sum(not a.is_Number for a in wide) > 1 or any(not a.is_Atom and not a.is_Number for a in wide):
                rest = [hoist(a) for a in e.args if a not in wide]
                return e.func(temp(e.func(*wide)), *rest)
        return e.func(*[hoist(a) for a in e.args])

    local = [(sym, hoist(expr)) for sym, expr in low.local]
    outputs = [hoist(e) for e in low.outputs]
    return replace(low, shared=[*low.shared, *hoisted], local=local, outputs=outputs) if hoisted else low


MAX_PHASE_TABLE = 64
"""Most floats of the per-step phase table (distinct phases x values looked up per leg): 256 B of stack."""


def phase_table(low: Lowered) -> tuple[list[float], list[sp.Symbol]]:
    """(distinct phases, the phase values the per-leg code reads: ``s0``, ``s20`` and phase temporaries)."""
    values = [sp.Symbol(f"s{i}", real=True) for i in sorted(PHASE_INPUTS)] + [sym for sym, _ in low.phase]
    used = set().union(*(e.free_symbols for _, e in low.local), *(e.free_symbols for e in low.outputs))
    return list(dict.fromkeys(low.policy.phases)), [v for v in values if v in used]


def hoist_phases(low: Lowered) -> Lowered:
    """Move the clock-only work of every leg into phase temporaries ``q0, q1, ...`` (see the module doc).

    A subexpression is clock-only when its free symbols are ``s0`` and ``s20``, step-wide values (inputs and
    temporaries computed once per step) or earlier phase temporaries, and it depends on one of the first two.
    Maximal such subtrees are replaced; inside a sum or product the clock-only operands are
    grouped into one temporary (a regrouping that changes float rounding only, ~1 ulp; the C
    target's float32 check runs on the hoisted program).
    """
    policy = low.policy
    if not policy.dimx or not PHASE_INPUTS & set(low.inputs):
        return low
    syms = input_symbols(policy.input_dim)
    leg_inputs = {syms[i] for i in LEG_LOCAL_INPUTS - PHASE_INPUTS}
    local_syms = {sym for sym, _ in low.local}
    clocky = {syms[i] for i in PHASE_INPUTS}
    phase: list[tuple[sp.Symbol, sp.Expr]] = []
    names = sp.numbered_symbols("q")

    def clock_only(e: sp.Expr) -> bool:
        free = e.free_symbols
        return bool(free & clocky) and not (free & (leg_inputs | local_syms))

    def hoist(e: sp.Expr) -> sp.Expr:
        if e.is_Atom:
            return e
        if clock_only(e):
            sym = next(names)
            phase.append((sym, e))
            clocky.add(sym)
            return sym
        if isinstance(e, (sp.Add, sp.Mul)):
            inside = [a for a in e.args if not a.is_Number and clock_only(a)]
            if len(inside) > 1 or (inside and not inside[0].is_Atom):
                rest = [hoist(a) for a in e.args if a not in inside]
                return e.func(hoist(e.func(*inside)), *rest)
        return e.func(*[hoist(a) for a in e.args])

    if len(set(policy.phases)) >= policy.legs:
        return low                 # one phase per leg: nothing to share
    local = []
    for sym, expr in low.local:
        if clock_only(expr):       # a CSE temporary that is clock-only itself
            phase.append((sym, expr))
            clocky.add(sym)
            local_syms.discard(sym)
        else:
            local.append((sym, hoist(expr)))
    hoisted = replace(low, local=local, outputs=[hoist(e) for e in low.outputs], phase=phase)
    distinct, looked_up = phase_table(hoisted)
    return hoisted if len(distinct) * max(1, len(looked_up)) <= MAX_PHASE_TABLE else low
