"""FSP's polish: augmented random search on the numbers of the search's best structure.

The search samples a shape with three constant tokens; ARS (``fitting.py``) fits its constants and input
gains for ``--polish-steps`` steps. With ``--polish-feedback`` it also adds a zero-started linear law over the
chosen inputs to every expression and searches its weights on inputs normalised by their running mean and
spread (ARS V2), folded into plain numbers in every candidate and in policy.json. With ``--polish-structures
K`` each of the K best distinct validated policies first gets ``--validate-every`` steps, and the one that
validates best goes on alone. Every ``--validate-every`` steps the iterate is judged on the held-out seeds,
with the polish's stricter judgement (``--polish-confirm-episodes``, ``--fall-cost``); the confirmed ones
are kept as the audit's finalists. With ``--fit-scale effect`` the structure's numbers get ARS steps no larger in
effect on the action than a feedback weight's (``--feedback-scale``; ``fitting.cap_effects``, measured on one
rollout of the start policy).
With ``--base`` the feedback law starts as the base law, not at zero (``base_law.py``).
"""

from __future__ import annotations

import time

import numpy as np

from ...rollout import rollout
from ...symbolic.evaluate import compile_program
from ...symbolic.program import Program
from ..evaluator import measure_moments
from ..fitting import Actions, ARSFitter, Feedback, RunningMoments, cap_effects, parametrize, with_feedback
from ..streams import Stream
from ..objectives import selection_score
from ..selection import Finalist, held_out_seeds, keep_finalist
from . import compact
from .records import Best, Row, policy_key
from .shared import RunContext


def best_finalist(best: Best) -> Finalist:
    """The best policy as a finalist, with its held-out record."""
    h = best.held_out
    return Finalist(best.expressions, best.phases, float(h.score), h.result(), int(h.episodes),
                    {"pattern": best.pattern, "fit": best.fit, "iteration": best.iteration, "score": best.score,
                     "return": best.ret, "distance": best.distance})


class PolishPhase:
    """The polish's fitters, its step count, the running moments of its inputs, and its finalists."""

    name = "polish"

    def __init__(self, ctx: RunContext) -> None:
        self.ctx = ctx
        self.runs: list[dict] = []           # fitters, each with its seed stream, phases, pattern and best score
        self.steps = 0
        self.moments = RunningMoments(ctx.n_inputs)
        self.finalists: list[Finalist] = []  # the best confirmed candidates: the audit's field

    def begin(self, contenders: list[dict]) -> None:
        """From now on, ARS on the best policy's structure (its fit, when it has one), after a trial of each
        ``--polish-structures`` best distinct validated one. The search validates structures as sampled, and
        the one that walked best before fitting need not fit best."""
        ctx = self.ctx
        self._judgement()
        best = ctx.best
        if best is None:
            return
        if not ctx.config.within_limit(best.expressions):
            # sample + base law, over --max-tokens: never a finalist, and the first compact iterate the polish
            # validates replaces it as the run's best
            best.held_out = None
        if best.held_out is not None:
            self.keep_finalist(best_finalist(best))
        trials = [{"expressions": best.expressions, "phases": best.phases, "pattern": best.pattern, "fit": best.fit}]
        trials += [c for c in contenders if policy_key(c["expressions"], c["phases"]) != best.key()]
        self.runs = []
        limit = ctx.config.max_tokens
        if ctx.base is not None and ctx.feedback_inputs:
            self._measure(best.expressions, best.phases)
        for t in trials[: ctx.config.polish_structures]:
            fit = t.get("fit")
            # the base law goes on as the feedback law; with none (a law of no inputs, --polish-feedback ''), in
            # the structure's numbers
            core = ctx.base.core(t["expressions"]) if ctx.base is not None and ctx.feedback_inputs else None
            structure = t["expressions"] if core is None else core
            if fit is not None:
                template, theta = fit["template"], np.array(fit["theta"])
            elif limit:
                template, theta = compact.template(structure, limit)
            else:
                template, theta = parametrize(structure)
            feedback = None
            if ctx.feedback_inputs:
                template, theta, feedback = with_feedback(template, theta, ctx.feedback_inputs)
                if core is not None:  # the base law goes on as the feedback law, in normalised units
                    theta = feedback.unfold(ctx.base.seed_feedback(theta, feedback), *self.moments.mean_std())
            fitter = ctx.new_fitter(template, theta)
            run = {"fitter": fitter, "id": ctx.fits, "phases": t["phases"], "pattern": t["pattern"], "score": -np.inf,
                   "feedback": None if feedback is None else feedback.state(),
                   "pruned": not (limit and feedback is not None)}  # a compact polish prunes its law at --prune-at
            if feedback is not None:
                fitter.scale[feedback.slots()] = ctx.config.feedback_scale
            self._attach_feedback(run)
            if ctx.config.fit_scale == "effect":
                own = np.setdiff1d(np.arange(theta.size), feedback.slots() if feedback else [])
                cap_effects(fitter, self._actions_on(self._rows(t["expressions"], t["phases"])), own,
                            ctx.config.feedback_scale)
            self.runs.append(run)
        self.steps = 0

    def _measure(self, expressions, phases) -> None:
        """The running moments of the inputs, from one ARS step's worth of full episodes of this policy (a
        stream of their own): with ``--base`` the law's weights are unfolded with them, so the first candidates
        are the policy plus noise in the units a zero-started law's weights move in."""
        ctx, c = self.ctx, self.ctx.config
        seeds = held_out_seeds(c.seed, Stream.START, 2 * c.fit_directions * c.fit_episodes)
        ctx.fit_env_steps += measure_moments(ctx.spec, seeds, expressions, phases, self.moments, ctx.backend,
                                             c.stall_steps)

    def _rows(self, expressions, phases) -> np.ndarray:
        """The policy's inputs along one full rollout of it (a terrain of its own stream): leg rows with Dim-X."""
        ctx, c = self.ctx, self.ctx.config
        policy = ctx.policy(expressions, phases)
        seed = int(np.random.SeedSequence([c.seed, int(Stream.EFFECT)]).generate_state(1)[0] % (2 ** 31))
        observations = rollout(policy.make_env(), policy.act, seed=seed, record=True).observations
        return np.concatenate([policy.program_rows(o, t) for t, o in enumerate(observations)])

    def _actions_on(self, rows: np.ndarray) -> Actions:
        """Token lists -> their actions on ``rows`` (a compiled program ends in ``spec.finish``: clipped)."""
        n = self.ctx.n_inputs

        def actions(expressions: list[list[str]]) -> np.ndarray:
            return compile_program(Program(expressions, n), "numpy")(rows)

        return actions

    def _judgement(self) -> None:
        """From the polish on, a falling held-out episode costs ``--fall-cost`` (the search's: 50 m) and a
        would-be best is confirmed on ``--polish-confirm-episodes``; the best is re-scored with the new cost, so
        any iterate that falls less and walks nearly as far replaces it. In the search every early walker falls:
        at 200 m a standing policy would out-score them all and be the structure the polish starts from."""
        ctx, c = self.ctx, self.ctx.config
        ctx.held_out.reconfigure(c.polish_confirm_episodes, c.fall_cost, c.polish_objective)
        best = ctx.best
        if best is None or best.held_out is None:
            return
        h = best.held_out
        h.score = float(selection_score([h.result()], ctx.held_out.kind, c.fall_cost)[0])

    def _prune(self, run: dict) -> None:
        """``--max-tokens``: keep the feedback terms that fit, by the size of their normalised weights
        (``compact.prune``); the dropped weights are frozen at 0 effect."""
        fitter = run["fitter"]
        feedback = Feedback.from_state(run["feedback"])
        template, kept, idle = compact.prune(fitter.template, fitter.theta, feedback, self.ctx.config.max_tokens)
        fitter.template = template
        fitter.theta[idle] = 0.0
        fitter.scale[idle] = 0.0
        run["feedback"], run["pruned"] = kept.state(), True
        self._attach_feedback(run)

    def _attach_feedback(self, run: dict) -> None:
        """Search the run's feedback terms on inputs normalised by the polish's running moments."""
        if run.get("feedback") is None:
            return
        feedback = Feedback.from_state(run["feedback"])
        run["fitter"].decode = lambda theta: feedback.fold(theta, *self.moments.mean_std())

    def keep_finalist(self, entry: Finalist) -> None:
        k = self.ctx.config.audit_finalists
        if k:
            self.finalists = keep_finalist(self.finalists, entry, k, lambda f: policy_key(f.expressions, f.phases))

    def spent(self) -> bool:
        return self.steps >= self.ctx.config.polish_steps

    def step(self) -> Row:
        """One ARS step; every ``--validate-every`` steps the fit is validated."""
        ctx, a = self.ctx, self.ctx.config
        t0 = time.perf_counter()
        steps0 = ctx.env_steps()
        trial = a.validate_every
        if len(self.runs) > 1 and self.steps == trial * len(self.runs):
            self.runs = [max(self.runs, key=lambda r: r["score"])]
        run = self.runs[self.steps // trial if len(self.runs) > 1 else 0]
        fitter = run["fitter"]
        moments = self.moments if run.get("feedback") is not None else None
        stats = fitter.step(ctx.fit_score(run["id"], run["phases"], moments))
        self.steps += 1
        if not run.get("pruned", True) and self.steps >= max(1, int(a.polish_steps * a.prune_at)):
            self._prune(run)
        validated, distance = 0, ""
        if self.steps % a.validate_every == 0 and run.get("pruned", True):
            policy = fitter.policy()
            val_score, held_out, confirmed = ctx.held_out.judge_one(policy, run["phases"], ctx.bar())
            run["score"] = max(run["score"], float(val_score))
            ctx.offer(policy, run["phases"], run["pattern"], fitter, val_score, held_out)
            if confirmed:
                self.keep_finalist(Finalist(
                    policy, run["phases"], float(val_score), held_out, ctx.held_out.episodes + ctx.held_out.confirm,
                    {"pattern": run["pattern"], "iteration": ctx.iteration, "score": float(val_score),
                     "return": held_out.ret, "distance": held_out.distance,
                     "fit": {"template": fitter.template, "theta": fitter.numbers().tolist()}}))
            validated, distance = 1, held_out.distance
        return Row(iteration=ctx.iteration, validated=validated, quantile_return=stats["best"],
                   seconds=time.perf_counter() - t0, env_steps=ctx.env_steps() - steps0,
                   phase_pattern=ctx.best.pattern, phase="polish", fitted=1, fit_validation_distance=distance,
                   confirmed=ctx.held_out.confirmed).with_best(ctx.best)

    # -- persistence ------------------------------------------------------------------------------
    def state(self) -> dict:
        return {"runs": [dict(r, fitter=r["fitter"].state()) for r in self.runs], "steps": self.steps,
                "moments": self.moments.state(), "finalists": [f.state() for f in self.finalists]}

    def restore(self, state: dict) -> None:
        self.runs = [dict(r, fitter=ARSFitter.from_state(r["fitter"])) for r in state["runs"]]
        for run in self.runs:
            self._attach_feedback(run)
        self.steps = int(state["steps"])
        if state["moments"] is not None:  # None: a checkpoint from before the moments were kept
            self.moments = RunningMoments.from_state(state["moments"])
        self.finalists = [Finalist.from_state(f) for f in state["finalists"]]

