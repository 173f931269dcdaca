"""Which policy the user gets: held-out judgement in two stages, shared by the FSP, DSP and linear trainers.

A trainer compares many candidates (batch leaders, ARS iterates every few steps) with the best so
far on the same held-out seeds. With 8 seeds that comparison has a winner's curse: the candidate
that wins is often the one that was lucky on those 8 terrains, and a gait that falls in 1 of 10
episodes passes 8 seeds without a fall 43 % of the time (0.9⁸). So a candidate that *screens* above
the best on the first ``episodes`` seeds is *confirmed* on ``confirm`` more, and is judged by all
of them together; the best policy's score is always such a confirmed score. The screen stays cheap
(most candidates stop there); the confirmation costs full episodes only for would-be winners.

Confirmation shrinks the curse without ending it: FSP's polish confirms dozens of near-identical ARS
iterates on the same 64 terrains, and the luckiest wins (a 2-leg pick fell in 1 of its 64 held-out
episodes and in 16 of 100 evaluation ones; commit c947164). So the polish ends with an *audit*
(``audit``): its few best confirmed candidates (``Finalists``) run on fresh terrains no choice has
seen, and the best over all of its held-out episodes is the policy the user gets.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from ..spec import MAX_EPISODE_STEPS
from .evaluator import Backend, EnvSpec, JointEvaluator, Result
from .objectives import FALL_COST_M, selection_score
from .streams import Stream

SCREEN_STREAM, CONFIRM_STREAM, AUDIT_STREAM = Stream.SCREEN, Stream.CONFIRM, Stream.AUDIT
"""The held-out judge's seed streams (``streams.Stream``)."""


def held_out_seeds(seed: int, stream: int, n: int) -> tuple[int, ...]:
    return tuple(int(s) for s in np.random.SeedSequence([seed, int(stream)]).generate_state(n) % (2 ** 31)) if n else ()


def pooled(a: Result, n_a: int, b: Result, n_b: int) -> Result:
    """The Result of ``n_a`` episodes and ``n_b`` more, as if run together (Result holds means)."""
    n = n_a + n_b

    def mean(x: float, y: float) -> float:
        return (x * n_a + y * n_b) / n

    return Result(mean(a.ret, b.ret), mean(a.distance, b.distance), a.steps + b.steps, mean(a.falls, b.falls), (), n)


class HeldOut:
    """Screen on ``episodes`` held-out seeds, confirm would-be winners on ``confirm`` more."""

    def __init__(self, spec: EnvSpec, seed: int, episodes: int, confirm: int, stall_steps: int, kind: str,
                 fall_cost: float = FALL_COST_M) -> None:
        self.kind, self.fall_cost = kind, fall_cost
        self.episodes, self.confirm = episodes, confirm
        self.seed, self.stall_steps = seed, stall_steps
        self.screen = JointEvaluator(spec, held_out_seeds(seed, SCREEN_STREAM, episodes), max_steps=MAX_EPISODE_STEPS,
                                     stall_steps=stall_steps)
        self.confirmer = self._confirmer(confirm)
        self.confirmed = 0
        self.retired_steps = 0  # env steps of a confirmer that reconfigure replaced, and of audits

    def _confirmer(self, n: int) -> JointEvaluator:
        return JointEvaluator(self.screen.env, held_out_seeds(self.seed, CONFIRM_STREAM, n), max_steps=MAX_EPISODE_STEPS,
                              stall_steps=self.stall_steps, backend=self.screen.backend)

    def reconfigure(self, confirm: int, fall_cost: float, kind: str | None = None) -> None:
        """A stricter judgement from now on (FSP's polish): ``confirm`` confirmation episodes, of which the
        first are the old ones (seed streams are prefix-stable), a fall costing ``fall_cost``, and (if given)
        another objective ``kind``."""
        self.fall_cost = fall_cost
        self.kind = kind or self.kind
        if confirm != self.confirm:
            self.retired_steps += self.confirmer.env_steps
            self.confirm, self.confirmer = confirm, self._confirmer(confirm)

    @property
    def evaluators(self) -> tuple[JointEvaluator, JointEvaluator]:
        return self.screen, self.confirmer

    @property
    def backend(self) -> Backend:
        return self.screen.backend

    @backend.setter
    def backend(self, backend: Backend) -> None:
        self.screen.backend = self.confirmer.backend = backend

    @property
    def env_steps(self) -> int:
        return self.screen.env_steps + self.confirmer.env_steps + self.retired_steps

    def judge(self, policies: Sequence, phases: Sequence, bar: float) -> tuple[np.ndarray, list[Result], list[bool]]:
        """Selection scores and Results of ``policies``, and which were confirmed: every one that screens
        above ``bar`` (the best's score), whose score and Result are then those of all its held-out episodes."""
        results = self.screen.results(policies, phases)
        scores = selection_score(results, self.kind, self.fall_cost)
        above = [i for i, s in enumerate(scores) if s > bar] if self.confirm else []
        if above:
            more = self.confirmer.results([policies[i] for i in above], [phases[i] for i in above])
            self.confirmed += len(above)
            for i, extra in zip(above, more):
                results[i] = pooled(results[i], self.episodes, extra, self.confirm)
            scores = selection_score(results, self.kind, self.fall_cost)
        return scores, results, [i in above for i in range(len(policies))]

    def judge_one(self, policy, phases, bar: float) -> tuple[float, Result, bool]:
        """``judge`` of a single policy: its selection score, Result, and whether it was confirmed."""
        scores, results, confirmed = self.judge([policy], [phases], bar)
        return float(scores[0]), results[0], confirmed[0]

    def audit(self, finalists: "Sequence[Finalist]", episodes: int, offset: int = 0) -> list[tuple[float, Result, int]]:
        """Per finalist: its score and Result over its held-out episodes and ``episodes`` fresh ones (the
        audit stream from its ``offset``-th seed on, the same for every finalist), and how many episodes that is."""
        ev = JointEvaluator(self.screen.env, held_out_seeds(self.seed, AUDIT_STREAM, offset + episodes)[offset:],
                            max_steps=MAX_EPISODE_STEPS, stall_steps=self.stall_steps, backend=self.screen.backend)
        fresh = ev.results([f.expressions for f in finalists], [f.phases for f in finalists])
        self.retired_steps += ev.env_steps
        out = []
        for f, extra in zip(finalists, fresh):
            result = pooled(f.result, f.episodes, extra, episodes)
            out.append((float(selection_score([result], self.kind, self.fall_cost)[0]), result, f.episodes + episodes))
        return out


@dataclass
class Finalist:
    """A confirmed candidate the audit may pick: its policy, what it scored on ``episodes`` held-out
    episodes, and what its trainer needs to make it the best (``info``, JSON-safe)."""

    expressions: list
    phases: list | None
    score: float
    result: Result
    episodes: int
    info: dict = field(default_factory=dict)

    def state(self) -> dict:
        return asdict(self)

    @classmethod
    def from_state(cls, state: dict) -> "Finalist":
        r = state["result"]  # older checkpoints: no episodes in the Result (the finalist's own count)
        r = {"episodes": state["episodes"], **r, "moments": tuple(r.get("moments", ()))}
        return cls(**{**state, "result": Result(**r)})


def keep_finalist(finalists: list[Finalist], entry: Finalist, k: int, key) -> list[Finalist]:
    """The ``k`` best of ``finalists`` and ``entry`` by score, one per ``key`` (the better one)."""
    mine = key(entry)
    if any(key(f) == mine and f.score >= entry.score for f in finalists):
        return finalists
    return sorted([f for f in finalists if key(f) != mine] + [entry], key=lambda f: -f.score)[:k]
