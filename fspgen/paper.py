"""The paper's reported numbers (../shared/paper.md), for comparison columns and time-to-walk.

Kept in one place so that the trainer's "time-to-walk" and every table that prints
"paper" beside our value read the same figures.
"""

from __future__ import annotations

TABLE_I_FSP_DIMX: dict[int, float] = {2: 21.4, 4: 21.8, 8: 19.9, 16: 17.9, 32: 16.4, 64: 15.4, 128: 14.3}
"""Table I, FSP w/ Dim-X: distance (m) traversed in 1000 steps, by leg count."""


def walk_distance(legs: int) -> float:
    """The distance that counts as walking at ``legs`` legs: the paper's Table I value (nearest leg count)."""
    nearest = min(TABLE_I_FSP_DIMX, key=lambda n: abs(n - legs))
    return TABLE_I_FSP_DIMX[nearest]
