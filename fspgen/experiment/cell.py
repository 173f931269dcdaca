"""A cell of an experiment grid: one method at one leg count and seed, and the folder that holds its run.

Its own module because both ways a cell gets its run need it: the grid trains it (``grid.py``), or a run trained
apart is adopted into it (``adopt.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Cell:
    method: str
    legs: int
    seed: int

    def folder(self, root: Path) -> Path:
        """``root/<method>/legs<N>/seed<S>``: the run's folder, its result.json and its stages inside."""
        return root / self.method / f"legs{self.legs}" / f"seed{self.seed}"
