"""FSP and FSP with Dim-X training (paper §III-C, eq. 8–9): a run is three phases over one shared context.

1. ``search.py``: the generator samples all expressions of a policy jointly; risk-seeking policy gradient.
2. ``polish.py``: ARS on the numbers of the best structure, with a linear feedback law (``--fit none``: none).
3. ``audit.py``: the polish's finalists on fresh terrains; the best over all its held-out episodes is kept.

Which sampled policy is "the best" is decided on held-out seeds (``selection.py``): a policy that only fits
its training episodes (a gait that falls at step 501, or on the next seed) is not what the user gets. The
run directory holds metrics.csv (a row per iteration, polish step and audit), policy.json (the best so far)
and checkpoint.pt: every phase's state, versioned (``CHECKPOINT_VERSION``; older files are upgraded in one
step, ``upgrade``), so a resumed run continues exactly.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any


from ... import __version__
from ...errors import FspgenError
from ...policy import Policy
from ...spec import MAX_EPISODE_STEPS
from ...reading import read_torch_checkpoint
from ..base import CHECKPOINT, Trainer
from ..backends import make_backend
from .audit import AuditPhase
from .base_law import train_base_law
from .checkpoint import CHECKPOINT_VERSION, upgrade
from .config import FSPConfig
from .polish import PolishPhase, best_finalist
from .records import METRICS
from .search import SearchPhase
from .shared import ContextIteration, RunContext


def best_policy(trainer: Trainer, expressions: list, **extra: Any) -> Policy:
    """The best policy of an FSP or DSP run (``trainer.ctx``) with ``expressions``, and its meta."""
    a, ctx = trainer.config, trainer.ctx
    best = ctx.best
    h = best.held_out
    meta = {"method": a.method, "seed": a.seed, "iterations": trainer.iteration, "best_iteration": best.iteration,
            "train_return": best.ret, "train_distance": best.distance, "train_episode_steps": a.episode_steps,
            "phase_pattern": best.pattern, "validation_return": h.ret if h else None,
            "validation_distance": h.distance if h else None, "validation_falls": h.falls if h else None,
            "validation_episodes": h.episodes if h else a.validate_episodes, "objective": a.objective,
            "fitted": best.fit is not None, "tokens": [len(e) for e in expressions], **extra, **trainer.work_meta(), "timing": trainer.timing_meta(),
            "fspgen_version": __version__, "args": a.settings()}
    return ctx.policy(expressions, best.phases, meta)


class FSPTrainer(ContextIteration, Trainer):
    """One FSP run (search, polish, audit) in one run directory."""

    metrics = METRICS

    def __init__(self, config: FSPConfig) -> None:
        super().__init__(config)
        self.ctx = RunContext(self.config, self.save_policy)
        c, ctx = self.config, self.ctx
        Policy(legs=c.legs, expressions=[["s0"]] * ctx.n_outputs, dimx=ctx.dimx, period=c.period)  # validates shapes
        self.search = SearchPhase(ctx, ctx.n_outputs)
        self.polish = PolishPhase(ctx)
        self.audit = AuditPhase(ctx)
        self.phase = "search"
        self.finished: str | None = None  # why the run is over, once it is

    # -- the run loop's hooks (train/base.py) -------------------------------------------------------
    def start(self) -> None:
        c, ctx = self.config, self.ctx
        if c.base_steps and ctx.base is None:  # a resumed run past this stage has its law in the checkpoint
            ctx.adopt_base_stage(train_base_law(c, self.dir / "base"))
            self.count_stage(self.dir / "base", first_best=True)  # the law is judged first
        ctx.backend = self.search.evaluator.backend = ctx.held_out.backend = \
            make_backend(c.workers, c.backend, c.address or None)

    def close(self) -> None:
        self.search.evaluator.backend.close()

    def iterate(self) -> dict | None:
        """One search iteration, polish step or the audit; None when only the phase changed."""
        c = self.config
        if self.phase == "search" and c.start_from:
            policy = c.start_policy()
            self._adopt(policy.expressions, None if policy.phases is None else [float(p) for p in policy.phases])
            self.phase = "polish"
            self.polish.begin([])
            return None
        if self.phase == "search" and self.ctx.base is not None and self.ctx.best is None:
            self._adopt([list(e) for e in self.ctx.base.expressions], self.ctx.run_phases())
            return None
        if self.phase == "search":
            if self.ctx.iteration < c.iterations:
                return self.search.step().as_dict()
            if c.fit == "none" or c.polish_steps == 0:
                self.finished = "search done"
            else:
                self.phase = "polish"
                self.polish.begin(self.search.contenders)
            return None
        if self.polish.spent():
            row, self.finished = self.audit.run(self.polish)
            return None if row is None else row.as_dict()
        return self.polish.step().as_dict()

    def _adopt(self, expressions: list, phases: list[float] | None) -> None:
        """A given policy (``--start-from``'s, or ``--base``'s law alone), judged on the held-out seeds, is the
        best so far, as if a search had found it: the polish starts from it, a search must beat it."""
        ctx = self.ctx
        score, result, _ = ctx.held_out.judge_one(expressions, phases, -float("inf"))
        ctx.keep_best(expressions, phases, "given", score, result.ret, result.distance, ctx.record(score, result))

    def checkpoint_due(self) -> bool:
        return super().checkpoint_due() or self.phase == "polish"  # a polish step leaves the iteration as it is

    def progress(self) -> str:
        c = self.config
        if self.phase == "search":
            return f"{self.iteration} of {c.iterations} search iterations"
        return f"{self.iteration} search iterations and {self.polish.steps} of {c.polish_steps} polish steps"

    def done(self) -> str | None:
        c, best = self.config, self.ctx.best
        if self.finished:
            return self.finished
        if c.target_distance is not None and best and best.held_out and best.held_out.distance >= c.target_distance:
            return f"held-out distance {best.held_out.distance:.2f} m reached --target-distance {c.target_distance:g}"
        if self.phase == "polish" and not self.polish.runs:
            return "polish done"
        return None

    def summary(self) -> list[str]:
        best, c = self.ctx.best, self.config
        if best is None:
            raise FspgenError("no policy was evaluated; raise --iterations")
        if not c.within_limit(best.expressions):
            raise FspgenError(f"no policy within --max-tokens {c.max_tokens} was validated (the search on the base "
                              f"law judges sample + law, {max(map(len, best.expressions))} tokens); policy.json "
                              f"was not written: resume with more --polish-steps")
        h = best.held_out
        held = (f"held-out {h.episodes}×{MAX_EPISODE_STEPS} steps: distance {h.distance:.2f} m, falls {h.falls:.0%}, "
                f"return {h.ret:.1f}" if h is not None else f"training episodes: distance {best.distance:.2f} m")
        lines = [f"{self.iteration} search iterations, {self.polish.steps} polish steps"]
        if self.audit.record:
            a = self.audit.record
            falls = f"; falls {', '.join(f'{x:.1%}' for x in a['falls_after'])}" if a.get("falls_after") else ""
            lines.append(f"audit: {a['finalists']} finalists on {a['episodes']} fresh episodes each; kept #{a['chosen'] + 1} "
                         f"(held-out scores before {', '.join(f'{x:.1f}' for x in a['scores_before'])}; "
                         f"after {', '.join(f'{x:.1f}' for x in a['scores_after'])}{falls})")
        return lines + [f"best: {held} -> {self.dir / 'policy.json'}"]

    # -- persistence ------------------------------------------------------------------------------
    def best_policy(self) -> Policy:
        return best_policy(self, self.ctx.best.expressions, phase=self.phase, audit=self.audit.record,
                           polish_steps=self.polish.steps)

    def save_policy(self) -> None:
        """policy.json is the best so far, except a best over ``--max-tokens`` (a search on a base law): a compact
        run's policy.json never holds one, and is first written once its polish validates a pruned iterate."""
        if self.config.within_limit(self.ctx.best.expressions):
            self.best_policy().save(self.dir / "policy.json")

    def save_checkpoint(self) -> None:
        """Every phase's state; policy.json is refreshed so its meta counts every iteration."""
        if self.ctx.best is not None:
            self.save_policy()
        state = {"format": "fspgen-fsp-checkpoint", "version": CHECKPOINT_VERSION, "config": asdict(self.config),
                 "phase": self.phase, "run": self.run_state(), "context": self.ctx.state(),
                 "search": self.search.state(), "polish": self.polish.state(), "audit": self.audit.state(),
                 "extra": {}}
        self.write_checkpoint(state)

    @classmethod
    def read_checkpoint(cls, path: Path) -> dict[str, Any]:
        return read_torch_checkpoint(path, "FSP")

    def load_checkpoint(self) -> None:
        path = self.dir / CHECKPOINT
        try:
            state = upgrade(self.read_checkpoint(path))
            self._restore(state)
        except (KeyError, TypeError, ValueError, IndexError, RuntimeError) as err:
            raise FspgenError(f"{path}: damaged or incompatible checkpoint ({type(err).__name__}: "
                              f"{str(err).splitlines()[0][:120] if str(err) else 'no detail'})") from None

    def _restore(self, state: dict) -> None:
        self.phase = state["phase"]
        self.ctx.restore(state["context"], polishing=self.phase == "polish")
        self.search.restore(state["search"])
        self.polish.restore(state["polish"])
        self.audit.restore(state["audit"])
        if state.get("audit_upgraded"):  # audited before audits could follow audits: that audit's terrains are seen
            self.polish.finalists = [best_finalist(self.ctx.best)]
        self.restore_run_state(state["run"])

