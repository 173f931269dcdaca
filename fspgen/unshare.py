"""A Dim-X policy as the global policy it computes: every leg its own copy of the shared expressions.

Dim-X finds a gait fast because one law serves every leg; a walker with few legs may need the legs to differ
(BipedalWalker-v3's known light solution is an asymmetric, cross-coupled law). ``fspgen train --method fsp
--start-from DIMX_POLICY`` starts from the un-shared copy, so the polish can tune each leg's numbers apart and
its feedback law can read the other legs' joints.

The copy is exact: leg i's expressions read the global observation where the leg-centric row had read it
(the hull and the lidar at their global offsets, leg i's joints in leg i's block). The phased clock
``sin(omega*t + phi_i)`` is the global clock ``s0`` for a phase of 0 and ``-s0`` for pi; the global
observation has no cosine, so other phases cannot be un-shared and are refused. The side input ``s20`` is a
number per leg, ``cos(phi_i)``: leg i's copy reads it as that constant (``repr``, so it parses to the same float).
"""

from __future__ import annotations

import math

from . import spec
from .errors import FspgenError
from .policy import Policy
from .symbolic.tokens import parse_input


def _clock_tokens(phase: float, leg: int) -> list[str]:
    wrapped = math.remainder(phase, 2 * math.pi)
    if abs(wrapped) < 1e-9:
        return [f"s{spec.CLOCK}"]
    if abs(abs(wrapped) - math.pi) < 1e-9:
        return ["mul", "-1.0", f"s{spec.CLOCK}"]
    raise FspgenError(f"leg {leg}'s phase is {phase!r} rad: only phases of 0 and pi can be un-shared (the global "
                      "observation has sin(omega*t), not its cosine)")


def _global_tokens(k: int, legs: int, leg: int, clock: list[str], phase: float) -> list[str]:
    kind, where = spec.leg_input_source(k, legs)
    if kind == "clock":
        return clock
    if kind == "side":
        return [repr(spec.leg_side(phase))]
    if kind == "shared":
        return [f"s{where}"]
    return [f"s{spec.leg_start(leg) + where}"]


def _reads(policy: Policy, k: int) -> bool:
    return any(parse_input(tok) == k for e in policy.expressions for tok in e)


def unshare(policy: Policy) -> Policy:
    """The global policy (2N expressions) that acts exactly as the Dim-X ``policy`` does."""
    if not policy.dimx:
        raise FspgenError("the policy is global already: there is nothing to un-share")
    expressions: list[list[str]] = []
    for leg, phase in enumerate(policy.phases):
        clock = _clock_tokens(float(phase), leg) if _reads(policy, spec.CLOCK) else []
        for expr in policy.expressions:
            out: list[str] = []
            for tok in expr:
                k = parse_input(tok)
                out.extend([tok] if k is None else _global_tokens(k, policy.legs, leg, clock, float(phase)))
            expressions.append(out)
    meta = {"method": "fsp", "unshared_from": policy.meta.get("method", "fsp-dimx")}
    return Policy(legs=policy.legs, expressions=expressions, dimx=False, period=policy.period,
                  torque_cost=policy.torque_cost, meta=meta)
