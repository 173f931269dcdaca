"""Hand-written Dim-X gaits: proof that every body walks, and example policies to export.

The gait is a pair of proportional controllers that track a clock-driven target
for each joint (leg-centric inputs: s0 clock, s5 hip angle, s7 knee angle + 1)::

    hip  = 3 * (0.5 * s0 - s5)
    knee = 3 * ((0.5 - 0.5 * s0) - s7)

with the two legs of every pair in anti-phase ("alternating").
"""

from __future__ import annotations

from .dimx import phase_pattern
from .policy import Policy

HIP = ["mul", "3.0", "sub", "mul", "0.5", "s0", "s5"]
KNEE = ["mul", "3.0", "sub", "sub", "0.5", "mul", "0.5", "s0", "s7"]


def hand_gait(legs: int, pattern: str = "alternating") -> Policy:
    """The hand-written periodic gait for ``legs`` legs as a Dim-X policy."""
    return Policy(legs=legs, expressions=[HIP, KNEE], dimx=True, phases=phase_pattern(pattern, legs).tolist(),
                  meta={"method": "hand-written", "pattern": pattern})
