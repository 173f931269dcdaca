"""FSP's audit: the polish's finalists run on terrains no choice has seen, and the best over all of its
held-out episodes is the policy the user gets (``selection.HeldOut.audit``).

Confirmation shrinks the winner's curse without ending it, since the polish confirms dozens of near-identical
iterates on the same terrains. The audit's terrains come from their own seed stream; a resumed run with a
larger polish budget is audited again on the stream's next terrains, against the pick (whose record now
includes the first audit's episodes), so no audit judges on terrains seen before.

The pick must also be a controller the C export writes: a finalist whose float32 form does not act as the float64
policy on the states it reaches (an ill-conditioned term, e.g. the cosine of an exponential of a ratio whose
denominator nears zero on the walk) is passed over for the next best by score, with the same check the export
runs (``export.float32_refusal``). Only when no finalist exports is the best by score kept, and the export says why.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from ...export import float32_refusal
from .polish import PolishPhase, best_finalist
from .records import Row
from .shared import RunContext


class AuditPhase:
    """The last audit's record, the audit terrains used so far, and the polish step it ran at."""

    name = "audit"

    def __init__(self, ctx: RunContext) -> None:
        self.ctx = ctx
        self.record: dict | None = None
        self.seeds_used = 0       # audit terrains judged on so far: the next audit starts after them
        self.at_step = -1         # the polish's step count when the last audit ran

    def episodes(self) -> int:
        """Fresh episodes per finalist (``--audit-episodes``; none without finalists to keep)."""
        c = self.ctx.config
        return c.audit_episodes if c.audit_finalists else 0

    def run(self, polish: PolishPhase) -> tuple[Row | None, str]:
        """Audit the polish's finalists: (its metrics row, or None when there was nothing to audit; why the
        run ends)."""
        ctx, c = self.ctx, self.ctx.config
        t0 = time.perf_counter()
        steps0 = ctx.held_out.env_steps
        n = self.episodes()
        ended = f"polish done ({polish.steps} steps)"
        if polish.steps <= self.at_step:  # a resumed run with nothing new to judge
            return None, f"{ended}, audited"
        if not polish.finalists or n == 0:
            why = ("no confirmed candidate" if c.audit_finalists else "--audit-finalists 0") if not polish.finalists \
                else "--audit-episodes 0"
            return None, f"{ended} (no audit: {why})"
        finalists = polish.finalists
        judged = ctx.held_out.audit(finalists, n, offset=self.seeds_used)
        k, refused = pick([score for score, _, _ in judged],
                          lambda i: float32_refusal(ctx.policy(finalists[i].expressions, finalists[i].phases)))
        f, (score, result, episodes) = finalists[k], judged[k]
        self.record = {"finalists": len(finalists), "episodes": n, "first_seed": self.seeds_used, "chosen": k,
                       "scores_before": [round(x.score, 3) for x in finalists],
                       "scores_after": [round(j[0], 3) for j in judged],
                       "distances_after": [round(j[1].distance, 3) for j in judged],
                       "falls_after": [round(j[1].falls, 4) for j in judged],
                       "float32_refused": sorted(refused)}
        info = f.info
        ctx.keep_best(f.expressions, f.phases, info["pattern"], info["score"], info["return"], info["distance"],
                      ctx.record(score, result, episodes), iteration=info["iteration"], fit=info.get("fit"))
        self.seeds_used += n
        self.at_step = polish.steps
        polish.finalists = [best_finalist(ctx.best)]
        why = f"{ended}; audit of {len(finalists)} finalists on {n} fresh episodes kept #{k + 1}"
        if refused:
            why += (f" ({', '.join(f'#{i + 1}' for i in sorted(refused))} passed over: the float32 C form does not act "
                    "as the policy" + ("; none exports, the best kept" if k in refused else "") + ")")
        row = Row(iteration=ctx.iteration, validated=len(finalists), seconds=time.perf_counter() - t0,
                  env_steps=ctx.held_out.env_steps - steps0, phase_pattern=ctx.best.pattern, phase="audit",
                  fit_validation_distance=result.distance, confirmed=ctx.held_out.confirmed)
        return row.with_best(ctx.best), why

    def state(self) -> dict:
        return {"record": self.record, "seeds_used": self.seeds_used, "at_step": self.at_step}

    def restore(self, state: dict) -> None:
        self.record = state["record"]
        self.seeds_used, self.at_step = int(state["seeds_used"]), int(state["at_step"])


def pick(scores: Sequence[float], refusal: Callable[[int], str | None]) -> tuple[int, dict[int, str]]:
    """The best-scoring finalist that ``refusal`` lets through (the first in score order, ties to the earlier),
    and why each better one was not; the best by score when none is let through."""
    order = sorted(range(len(scores)), key=lambda i: -scores[i])
    refused: dict[int, str] = {}
    for i in order:
        why = refusal(i)
        if why is None:
            return i, refused
        refused[i] = why
    return order[0], refused
