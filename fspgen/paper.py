"""The paper's reported numbers (../shared/paper.md, Tables I–III), for comparison columns and time-to-walk.

Kept in one place so that the trainer's "time-to-walk" and every table and figure that shows
"paper" beside our value read the same figures. Keys are fspgen's ``--method`` names; ``None``
is a cell the paper did not run.
"""

from __future__ import annotations

LEGS = (2, 4, 8, 16, 32, 64, 128)
NAMES = {"nn": "NN (baseline)", "dsp": "DSP (baseline)", "nn-dimx": "NN w/ Dim-X", "dsp-dimx": "DSP w/ Dim-X",
         "fsp": "FSP", "fsp-dimx": "FSP w/ Dim-X"}


def _row(*values: float | None) -> dict[int, float | None]:
    return dict(zip(LEGS, values))


TABLE_I: dict[str, dict[int, float | None]] = {
    "nn": _row(21.5, 22.5, 20.5, 12.6, 6.7, 4.1, 2.0),
    "dsp": _row(21.3, 21.1, 19.7, 9.4, None, None, None),
    "nn-dimx": _row(20.2, 21.4, 18.2, 16.3, 14.9, 14.0, 13.8),
    "dsp-dimx": _row(19.9, 20.2, 17.1, 14.4, 12.3, 10.6, 9.9),
    "fsp": _row(20.7, 21.5, 9.4, 2.8, 1.5, 0.2, 0.2),
    "fsp-dimx": _row(21.4, 21.8, 19.9, 17.9, 16.4, 15.4, 14.3),
}
"""Distance (m) traversed in 1000 steps, mean of 100 episodes."""

TABLE_II: dict[str, dict[int, float | None]] = {
    "nn": _row(23.8, 26.2, 28.8, 30.9, 34.1, 42.7, 64.6),
    "dsp": _row(337.0, 1708.0, 8476.6, 27349.9, None, None, None),
    "nn-dimx": _row(26.4, 32.9, 38.7, 45.7, 52.5, 68.6, 89.3),
    "dsp-dimx": _row(337.4, 354.0, 1919.1, 3418.7, 5868.5, 9454.6, 15873.7),
    "fsp": _row(168.5, 277.0, 859.5, 1409.3, 2134.2, 3285.3, 7593.1),
    "fsp-dimx": _row(193.9, 304.8, 959.3, 1679.0, 2422.5, 3568.7, 8135.7),
}
"""Seconds per training iteration (batch 1000 for the symbolic methods)."""

TABLE_III: dict[str, dict[int, float | None]] = {
    "nn": _row(486.7, 495.1, 509.2, 520.2, 539.9, 553.0, 574.1),
    "dsp": _row(16.2, 34.8, 60.6, 92.0, None, None, None),
    "nn-dimx": _row(780.7, 799.1, 824.4, 855.7, 879.3, 899.4, 921.2),
    "dsp-dimx": _row(19.5, 41.4, 69.9, 111.4, 178.6, 281.8, 402.8),
    "fsp": _row(16.5, 31.4, 65.2, 97.3, 150.9, 251.3, 392.5),
    "fsp-dimx": _row(19.1, 40.7, 63.3, 93.8, 162.7, 237.2, 399.8),
}
"""Nanoseconds per inference step."""

TABLE_I_FSP_DIMX: dict[int, float] = {k: v for k, v in TABLE_I["fsp-dimx"].items() if v is not None}
"""Table I, FSP w/ Dim-X: distance (m) traversed in 1000 steps, by leg count."""


def walk_distance(legs: int) -> float:
    """The distance that counts as walking at ``legs`` legs: the paper's Table I value (nearest leg count)."""
    nearest = min(TABLE_I_FSP_DIMX, key=lambda n: abs(n - legs))
    return TABLE_I_FSP_DIMX[nearest]
