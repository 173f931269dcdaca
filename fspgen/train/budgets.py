"""Work budgets per leg count: how big a default run is, in iterations and steps, not minutes.

A wall-clock budget makes what a run finds a property of the machine (the iteration count the clock
allows picks the policy); a work budget gives the same policy everywhere, later on a slower machine.
Each method keeps its table beside its config; this module holds the record type and the lookup.
"""

from __future__ import annotations

import math
from typing import NamedTuple, TypeVar


class LegBudget(NamedTuple):
    """FSP's work at one leg count."""

    iterations: int       # search iterations
    polish_steps: int     # ARS steps of the polish
    audit_episodes: int   # fresh episodes per audit finalist


T = TypeVar("T")


def for_legs(table: dict[int, T], legs: int) -> T:
    """The entry for ``legs``: its own, else that of the nearest tabulated leg count on a log scale (the
    cost of a step grows with the body; 6 legs is nearer 8 than 4), the smaller on a tie."""
    if legs in table:
        return table[legs]
    return table[min(table, key=lambda n: (abs(math.log2(n) - math.log2(legs)), n))]
