"""What an FSP run records: the best policy so far (typed, with its held-out record) and one metrics row.

The best is the one fact every phase of a run reads and writes (the search replaces it, the polish
offers its iterates to it, the audit picks among finalists), so it is a dataclass, not a dict whose
keys come and go; a checkpoint stores ``Best.state()`` (``checkpoint.upgrade`` turns the flat dict older
checkpoints held into it).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

from ...symbolic.program import canonical_tokens
from ..evaluator import Result

METRICS = ["iteration", "best_return", "best_distance", "best_validation_return", "best_validation_distance",
           "validated", "best_score", "best_validation_score", "batch_best_return", "batch_mean_return",
           "batch_mean_distance", "quantile_return", "entropy", "loss", "seconds", "env_steps", "cache_hits",
           "phase_pattern", "phase", "wall_seconds", "fitted", "fit_validation_distance", "confirmed"]


def policy_key(expressions, phases) -> tuple:
    """A policy's identity up to operand order: its canonical spelling and its phases."""
    return tuple(canonical_tokens(e) for e in expressions), None if phases is None else tuple(phases)


@dataclass
class HeldOutRecord:
    """What the held-out judgement said of a policy: its selection score and the pooled Result."""

    score: float
    ret: float
    distance: float
    falls: float
    episodes: int
    steps: int = 0  # their environment steps (0: a record from before they were kept)

    @classmethod
    def of(cls, score: float, result: Result, episodes: int) -> "HeldOutRecord":
        return cls(float(score), float(result.ret), float(result.distance), float(result.falls), int(episodes),
                   int(result.steps))

    def result(self) -> Result:
        return Result(self.ret, self.distance, self.steps, self.falls, (), self.episodes)


@dataclass
class Best:
    """The best policy so far: its expressions and phases, its training score, and (once validated) its
    held-out record; ``fit`` is the ARS template and numbers it came from, when it was fitted."""

    expressions: list
    phases: list | None
    pattern: str
    score: float
    ret: float
    distance: float
    iteration: int
    held_out: HeldOutRecord | None = None
    fit: dict | None = None

    def key(self) -> tuple:
        return policy_key(self.expressions, self.phases)

    def bar(self) -> float:
        """The held-out score a candidate must beat to replace it."""
        return self.held_out.score if self.held_out is not None else float("-inf")

    def state(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_state(cls, state: dict[str, Any] | None) -> "Best | None":
        if state is None:
            return None
        held = state["held_out"]
        return cls(**{k: v for k, v in state.items() if k != "held_out"},
                   held_out=None if held is None else HeldOutRecord(**held))


@dataclass
class Row:
    """One metrics.csv row; a column a phase does not fill stays empty."""

    iteration: int = 0
    best_return: Any = ""
    best_distance: Any = ""
    best_validation_return: Any = ""
    best_validation_distance: Any = ""
    validated: Any = 0
    best_score: Any = ""
    best_validation_score: Any = ""
    batch_best_return: Any = ""
    batch_mean_return: Any = ""
    batch_mean_distance: Any = ""
    quantile_return: Any = ""
    entropy: Any = ""
    loss: Any = ""
    seconds: float = 0.0
    env_steps: int = 0
    cache_hits: int = 0
    phase_pattern: str = ""
    phase: str = ""
    fitted: Any = ""
    fit_validation_distance: Any = ""
    confirmed: int = 0
    extra: dict = field(default_factory=dict)

    def with_best(self, best: Best | None) -> "Row":
        """The best-so-far columns from ``best``."""
        if best is not None:
            self.best_return, self.best_distance, self.best_score = best.ret, best.distance, best.score
            if best.held_out is not None:
                h = best.held_out
                self.best_validation_return, self.best_validation_distance = h.ret, h.distance
                self.best_validation_score = h.score
        return self

    def as_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "extra"}
        return out | self.extra


assert set(METRICS) == {f.name for f in fields(Row) if f.name != "extra"} | {"wall_seconds"}
