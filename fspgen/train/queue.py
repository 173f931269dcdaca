"""The priority queue of FSP's search: the best distinct structures found so far (DSO's PQT).

The risk-seeking gradient learns only from the batch it just sampled: a structure that walked
once pulls the generator towards it for one step and is then forgotten, and the search waits
for the next lucky draw (the held-out distance of a 4-leg run stayed at 10.8 m for the last
7 minutes of its search). The queue keeps the ``size`` best structures by training score, and
the trainer adds their log-likelihood to the generator's loss every iteration (Abolafia et al.
2018; Petersen et al. 2021 use it beside the risk-seeking gradient), so the generator keeps
sampling around the best shapes it has seen while the entropy bonus keeps it exploring.

Structures are keyed by their canonical spelling (commutative operands sorted) and phase
pattern, so the queue never holds the same policy twice. The state is JSON (token strings and
floats): it goes into the checkpoint, and nothing in it is unpickled.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..symbolic.program import canonical_tokens


@dataclass
class Entry:
    score: float
    tokens: list[list[str]]
    pattern: str


@dataclass
class PriorityQueue:
    """The ``size`` best distinct (structure, phase pattern) pairs seen, best first."""

    size: int
    entries: list[Entry] = field(default_factory=list)

    @staticmethod
    def _key(tokens: list[list[str]], pattern: str) -> tuple:
        return tuple(canonical_tokens(e) for e in tokens), pattern

    def push(self, tokens: list[list[list[str]]], patterns: list[str], scores: np.ndarray) -> None:
        """Offer a batch; keep the best ``size`` distinct structures (a repeat keeps its best score)."""
        if self.size == 0:
            return
        best: dict[tuple, Entry] = {self._key(e.tokens, e.pattern): e for e in self.entries}
        for toks, pattern, score in zip(tokens, patterns, scores):
            if not np.isfinite(score):
                continue
            key = self._key(toks, pattern)
            if key not in best or score > best[key].score:
                best[key] = Entry(float(score), [list(e) for e in toks], pattern)
        self.entries = sorted(best.values(), key=lambda e: -e.score)[: self.size]

    def clear(self) -> None:
        self.entries = []

    def state(self) -> list[dict]:
        return [{"score": e.score, "tokens": e.tokens, "pattern": e.pattern} for e in self.entries]

    def restore(self, state: list[dict]) -> None:
        self.entries = [Entry(float(d["score"]), [[str(t) for t in e] for e in d["tokens"]], str(d["pattern"]))
                        for d in state][: self.size]
