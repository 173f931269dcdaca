"""``fspgen show``: a policy as readable equations, raw and simplified, per leg."""

from __future__ import annotations

import math

import sympy as sp

from .policy import Policy
from .spec import LEG_INPUT_NAMES, action_names, leg_side
from .symbolic.sympy_bridge import simplify_program, to_latex


def show_nn(policy) -> str:
    """A neural-network policy has no equations to show: its shape and size."""
    sizes = " -> ".join(str(n) for n in [policy.input_dim] + [w.shape[0] for w in policy.weights])
    what = "Dim-X: one network for every leg's 20-value observation" if policy.dimx else "global observation"
    return (f"neural-network policy for {policy.legs} legs ({what})\n"
            f"MLP {sizes}, ReLU hidden layers, tanh output: {policy.parameters} weights, "
            f"{4 * policy.parameters} bytes as float32")


def show(policy: Policy, latex: bool = False) -> str:
    """Text block: the equations before/after simplification, token counts, phases."""
    from .nn_policy import NNPolicy

    if isinstance(policy, NNPolicy):
        return show_nn(policy)
    result = simplify_program(policy.program)
    lines = [f"policy for {policy.legs} legs, {'Dim-X' if policy.dimx else 'global observation'}, "
             f"clock omega = 2*pi/{policy.period}"]
    if policy.dimx:
        lines.append("inputs: " + ", ".join(f"s{i}={n}" for i, n in enumerate(LEG_INPUT_NAMES)))
    for name, raw, simp, ok, partial, n0, n1 in zip(action_names(policy.dimx, policy.legs), result.original,
                                                     result.simplified, result.accepted, result.by_terms,
                                                     result.tokens_before, result.tokens_after):
        lines.append(f"{name:>8s} = {sp.sstr(raw)}")
        tag = ("simplified term by term" if partial else "simplified") if ok \
            else "kept (no smaller form passed the numeric guard)"
        lines.append(f"{'':>8s} = {sp.sstr(simp)}    [{tag}; {n0} -> {n1} tokens]")
        if latex:
            lines.append(f"{'':>8s}   LaTeX: {to_latex(simp)}")
    if policy.dimx:
        side_rule = "; side: s20 = cos(phi_i)" if policy.reads_side else ""
        lines.append(f"per-leg clock: s0 = sin(omega*t + phi_i){side_rule}")
        for i, phi in enumerate(policy.phases):
            side = f", s20 = {leg_side(phi):+.6f}" if policy.reads_side else ""
            lines.append(f"  leg {i:3d}: phi = {phi:.6f} rad ({math.degrees(phi):7.2f} deg){side}")
    return "\n".join(lines)
