"""FSP and FSP with Dim-X training (paper §III-C, eq. 8–9).

Each iteration samples a batch of multi-expression policies, evaluates them
jointly, keeps the top-ε quantile and takes one Adam step on

    L = -E_top[(R - R_ε) · log p(π)] - β · E_top[H]

With Dim-X the generator samples 2 expressions over the 20-value leg-centric
input whatever the leg count; phases are a fixed pattern/list, or, with
``--phases learn``, a categorical over the named patterns trained by the same
gradient. Without Dim-X it samples 2N expressions over the global observation.

Which sampled policy is "the best" is decided on held-out seeds: the top of
each batch (when it beats the candidates validated so far on the training
episodes) is re-run on ``--validate-episodes`` full-length episodes of other
seeds, and policy.json holds the best by that validation return. A policy that
only fits the training episodes (a gait that falls at step 501, or on the next
seed) is then not what the user gets.

With ``--pq-size K`` the K best distinct structures found so far (``queue.py``, DSO's PQT) add their
log-likelihood to the loss every iteration, so the generator keeps sampling around them.

The numbers of a shape are fitted, not sampled (``fitting.py``): after ``--iterations`` search
iterations, ``--polish-steps`` steps of augmented random search on the constants and input gains of
the best validated policy (the polish); with ``--polish-structures K`` each of the K best distinct validated
policies gets a short trial first, and the one that validates best is polished on. With
``--fit-top K`` the K best new structures of every batch are also fitted for ``--fit-steps`` steps
during the search, and validated like any other. The generator is trained on the batch as sampled
(eq. 8–9); the fitted score of a structure replaces its sampled one in that gradient, so the RNN
learns which shapes fit well (as DSO does with its constant optimiser). With ``--polish-feedback``
the polish also adds a zero-started linear law over the chosen inputs (``all``: every one) to each
expression and searches its weights on inputs normalised by their running mean and spread (ARS V2),
folded into plain numbers in every candidate and in policy.json. The polish ends with an audit
(``--audit-finalists``, train/selection.py): its best few confirmed candidates run on fresh terrains,
and the best over all their held-out episodes is the policy the user gets.

The run directory holds metrics.csv (one row per iteration), policy.json (best
so far, rewritten whenever it improves), and checkpoint.pt (everything needed to
resume exactly: generator, optimiser, RNG states, evaluation cache, best).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from ... import __version__
from ...dimx import PATTERNS, input_names, phase_pattern
from ...errors import FspgenError
from ...policy import Policy
from ...spec import LEG_ACT_DIM, LEG_OBS_DIM, MAX_EPISODE_STEPS, act_dim, obs_dim
from ...symbolic import Library
from ...symbolic.program import canonical_tokens
from ...symbolic.tokens import parse_input
from ..base import CHECKPOINT, Trainer, read_torch_checkpoint
from ..evaluator import EnvSpec, JointEvaluator, Result, cache_from_json, cache_to_json, make_backend
from ..fitting import ARSConfig, ARSFitter, Feedback, RunningMoments, parametrize, with_feedback
from ..generator import GeneratorConfig, PolicyGenerator
from ..objectives import FALL_COST_M, objective, selection_score
from ..selection import Finalist, HeldOut, keep_finalist
from ..priors import input_prior
from ..queue import PriorityQueue
from .config import FSPConfig

FEEDBACK_SCALE = 0.6
"""Feedback terms move in units of 0.6 of a normalised input: with the polish's alpha = nu = 0.05 that is
ARS V2's nu = 0.03 (the linear baseline's, which walks) and alpha = 0.03."""
METRICS = ["iteration", "best_return", "best_distance", "best_validation_return", "best_validation_distance",
           "validated", "best_score", "best_validation_score", "batch_best_return", "batch_mean_return",
           "batch_mean_distance", "quantile_return", "entropy", "loss", "seconds", "env_steps", "cache_hits",
           "phase_pattern", "phase", "wall_seconds", "fitted", "fit_validation_distance", "confirmed"]
LEARNABLE = list(PATTERNS)


def _phases_arg(text: str, legs: int) -> str | list[float]:
    if text in PATTERNS or text == "learn":
        return text
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise FspgenError(f"--phases: {text!r} is neither a pattern ({', '.join(PATTERNS)}), 'learn', "
                          "nor a list of numbers") from None
    return phase_pattern(values, legs).tolist()


class FSPTrainer(Trainer):
    """One FSP run (search, then polish) in one run directory."""

    metrics = METRICS

    def __init__(self, config: FSPConfig) -> None:
        super().__init__(config)
        cfg = self.config  # resolved: the leg-dependent defaults filled in
        self.dimx = config.dimx
        self.phases_mode = _phases_arg(cfg.phases, cfg.legs) if self.dimx else None
        constants = tuple(c.strip() for c in cfg.constants.split(",") if c.strip())
        n_in = LEG_OBS_DIM if self.dimx else obs_dim(cfg.legs)
        n_out = LEG_ACT_DIM if self.dimx else act_dim(cfg.legs)
        self.library = Library(n_inputs=n_in, constants=constants)
        self.feedback_inputs = cfg.feedback_inputs_of(n_in)
        for tok in self.feedback_inputs:
            if parse_input(tok) >= n_in:
                raise FspgenError(f"--polish-feedback: {tok} is no input here (the policy reads s0…s{n_in - 1})")
        self.polish_moments = RunningMoments(n_in)  # of the inputs along the polish's rollouts (ARS V2)
        Policy(legs=cfg.legs, expressions=[["s0"]] * n_out, dimx=self.dimx, period=cfg.period)  # validates shapes
        torch.manual_seed(cfg.seed)
        self.torch_gen = torch.Generator().manual_seed(cfg.seed)
        self.phase_logits = torch.zeros(len(LEARNABLE), requires_grad=True)
        self._new_generator(self.searched_expressions(n_out))
        seeds = tuple(int(s) for s in np.random.SeedSequence(cfg.seed).generate_state(cfg.episodes) % (2 ** 31))
        spec = EnvSpec(cfg.legs, cfg.period, cfg.torque_cost)
        self.evaluator = JointEvaluator(spec, seeds, max_steps=cfg.episode_steps, stall_steps=cfg.stall_steps)
        self.held_out = HeldOut(spec, cfg.seed, cfg.validate_episodes, cfg.confirm_episodes, cfg.stall_steps,
                                cfg.objective)  # the search's fall cost; the polish's from start_polish on
        self.spec = spec
        self.iteration = 0
        self.best: dict | None = None
        self.validated_train_scores: list[float] = []  # training scores of every validated candidate
        self.ars = ARSConfig(cfg.fit_directions, cfg.fit_keep, cfg.fit_step_size, cfg.fit_noise)
        self.fitted: set[tuple] = set()       # canonical structures fitted so far (each is fitted once)
        self.fits = 0                         # fits started, names each fit's seed stream
        self.contenders: list[dict] = []      # the best distinct validated policies: the polish's trials
        self.polish_runs: list[dict] = []     # the polish's fitters, each with its seed stream, phases, score
        self.phase = "search"
        self.finished: str | None = None      # why the run is over, once it is
        self.fit_env_steps = 0
        self.polish_steps = 0
        self.finalists: list[Finalist] = []   # the polish's best confirmed candidates: the audit's field
        self.audit: dict | None = None        # the last audit's record, once one ran
        self.audit_seeds_used = 0             # audit terrains judged on so far: the next audit starts after them
        self.audited_at_step = -1             # polish_steps when the last audit ran

    def searched_expressions(self, n_out: int) -> int:
        """How many expressions the generator samples at once: all of them (DSP: one)."""
        return n_out

    def _new_generator(self, n: int) -> None:
        """A fresh generator of ``n`` expressions, its optimiser and its (empty) priority queue."""
        cfg = self.config
        self.generator = PolicyGenerator(self.library, n, GeneratorConfig(
            hidden=cfg.hidden, cell=cfg.cell, min_len=cfg.min_len, max_len=cfg.max_len, soft_len=cfg.soft_len,
            token_log_prior=input_prior(self.library, input_names(self.dimx, cfg.legs), cfg.input_prior)))
        params = list(self.generator.parameters()) + ([self.phase_logits] if self.phases_mode == "learn" else [])
        self.optim = torch.optim.Adam(params, lr=cfg.lr)
        self.queue = PriorityQueue(cfg.pq_size)

    # -- phases -----------------------------------------------------------------------------------
    def _sample_phases(self, batch: int) -> tuple[list, torch.Tensor, torch.Tensor, list[str]]:
        """Per-policy phases, their log-probabilities and entropy (zero unless learnable)."""
        legs = self.config.legs
        if not self.dimx:
            return [None] * batch, torch.zeros(batch), torch.zeros(batch), [""] * batch
        if self.phases_mode != "learn":
            fixed = self.phases_mode if isinstance(self.phases_mode, list) else phase_pattern(self.phases_mode, legs).tolist()
            name = self.phases_mode if isinstance(self.phases_mode, str) else "list"
            return [fixed] * batch, torch.zeros(batch), torch.zeros(batch), [name] * batch
        dist = torch.distributions.Categorical(logits=self.phase_logits)
        k = torch.multinomial(dist.probs, batch, replacement=True, generator=self.torch_gen)
        names = [LEARNABLE[i] for i in k.tolist()]
        return ([phase_pattern(n, legs).tolist() for n in names], dist.log_prob(k),
                dist.entropy().expand(batch), names)

    # -- one iteration ----------------------------------------------------------------------------
    def step(self) -> dict:
        a = self.config
        t0 = time.perf_counter()
        steps0 = self.evaluator.env_steps + self.held_out.env_steps + self.fit_env_steps
        hits0 = self.evaluator.cache_hits
        samples = self.generator.sample(a.batch_size, a.entropy_gamma, self.torch_gen)
        phases, ph_logp, ph_ent, ph_names = self._sample_phases(a.batch_size)
        results = self.evaluator.results(samples.tokens, phases)
        R, D = np.array([r.ret for r in results]), np.array([r.distance for r in results])
        S = objective(results, a.objective)
        S_sampled = S.copy()
        fitted, fit_distance = self._fit_leaders(samples.tokens, phases, ph_names, S)
        r_eps = float(np.quantile(S, 1 - a.epsilon))
        keep = torch.from_numpy(S >= r_eps)
        adv = torch.from_numpy(S - r_eps).float()
        logp = samples.log_prob + ph_logp
        ent = samples.entropy + ph_ent
        loss = -(adv * logp)[keep].mean() - a.entropy_weight * ent[keep].mean()
        self.queue.push(samples.tokens, ph_names, S)
        if self.queue.entries and a.pq_weight > 0:
            loss = loss - a.pq_weight * self._queue_log_prob().mean()
        self.optim.zero_grad()
        loss.backward()
        self.optim.step()
        self.iteration += 1
        b = int(np.argmax(S))
        validated = self._select(samples.tokens, phases, ph_names, S_sampled, R, D)
        best = self.best
        return {"iteration": self.iteration, "best_return": best["return"], "best_distance": best["distance"],
                "best_validation_return": best.get("validation_return", ""),
                "best_validation_distance": best.get("validation_distance", ""), "validated": validated,
                "batch_best_return": float(R[b]), "best_score": best["score"],
                "best_validation_score": best.get("validation_score", ""), "batch_mean_return": float(R.mean()),
                "batch_mean_distance": float(D.mean()), "quantile_return": r_eps,
                "entropy": float(samples.entropy.detach().mean()), "loss": float(loss.detach()),
                "seconds": time.perf_counter() - t0,
                "env_steps": self.evaluator.env_steps + self.held_out.env_steps + self.fit_env_steps - steps0,
                "cache_hits": self.evaluator.cache_hits - hits0,
                "phase_pattern": max(set(ph_names), key=ph_names.count), "phase": "search",
                "fitted": fitted, "fit_validation_distance": fit_distance, "confirmed": self.held_out.confirmed}

    def _queue_log_prob(self) -> torch.Tensor:
        """Log-probability under the generator (and the learnable phases) of every queued policy."""
        entries = self.queue.entries
        logp, _ = self.generator.log_prob(self.generator.encode([e.tokens for e in entries]))
        if self.phases_mode == "learn":
            log_pi = torch.log_softmax(self.phase_logits, dim=0)
            logp = logp + log_pi[torch.tensor([LEARNABLE.index(e.pattern) for e in entries])]
        return logp

    # -- constant fitting ---------------------------------------------------------------------------
    def _fit_score(self, fit_id: int, phases: list[float] | None,
                   moments: RunningMoments | None = None) -> "Callable":
        """The ARS scorer of one fit: every step runs all candidates on the same fresh terrain seeds;
        ``moments`` (if given) takes in the inputs of every rollout."""
        a = self.config

        def score(policies: list[list[list[str]]], step: int) -> np.ndarray:
            seq = np.random.SeedSequence([a.seed, 2, fit_id, step])
            seeds = tuple(int(x) for x in seq.generate_state(a.fit_episodes) % (2 ** 31))
            kind = a.fit_objective or a.objective
            ev = JointEvaluator(self.spec, seeds, max_steps=MAX_EPISODE_STEPS, stall_steps=a.stall_steps,
                                backend=self.evaluator.backend, moments=moments is not None or kind == "steady")
            results = ev.results(policies, [phases] * len(policies))
            if moments is not None:  # the step's candidates were all built with the moments from before it
                for r in results:
                    moments.add(r.moments)
            self.fit_env_steps += ev.env_steps
            return objective(results, kind)

        return score

    def _new_fitter(self, template, theta: np.ndarray) -> ARSFitter:
        """An ARS fitter with the next fit number and its own seed stream."""
        self.fits += 1
        seed = int(np.random.SeedSequence([self.config.seed, 3, self.fits]).generate_state(1)[0])
        return ARSFitter(template, theta, self.ars, seed=seed)

    def _fit_leaders(self, tokens: list, phases: list, names: list[str], S: np.ndarray) -> tuple[int, float | str]:
        """Fit the best ``--fit-top`` structures of the batch not fitted before; their fitted held-out
        score replaces the sampled one in ``S`` (in place). Returns (how many, best fitted held-out distance)."""
        a = self.config
        if a.fit == "none" or a.fit_top == 0:
            return 0, ""
        chosen = []
        for i in np.argsort(-S, kind="stable"):
            key = self._key(tokens[i], phases[i])
            if key not in self.fitted:
                self.fitted.add(key)
                chosen.append(int(i))
            if len(chosen) == a.fit_top:
                break
        best_distance: float | str = ""
        for i in chosen:
            fitter = self._new_fitter(*parametrize(tokens[i]))
            score = self._fit_score(self.fits, phases[i])
            for _ in range(a.fit_steps):
                fitter.step(score)
            policy = fitter.policy()
            val_score, held_out, _ = self.held_out.judge_one(policy, phases[i], self._bar())
            S[i] = max(S[i], val_score)
            best_distance = max(best_distance or -np.inf, held_out.distance)
            self._offer(policy, phases[i], names[i], fitter, val_score, held_out)
            self._remember(policy, phases[i], names[i], val_score,
                           {"template": fitter.template, "theta": fitter.theta.tolist()})
        return len(chosen), best_distance

    def _offer(self, policy, phases, name, fitter: ARSFitter, val_score: float, held_out: Result) -> None:
        """Make a fitted policy the best if its held-out score beats the best so far."""
        if self.best is None or val_score > self.best.get("validation_score", -np.inf):
            self._set_best(policy, phases, name, val_score, held_out.ret, held_out.distance, val_score, held_out)
            self.best["fit"] = {"template": fitter.template, "theta": fitter.numbers().tolist()}

    @staticmethod
    def _key(expressions, phases) -> tuple:
        """A policy's identity up to operand order: its canonical spelling and its phases."""
        return tuple(canonical_tokens(e) for e in expressions), None if phases is None else tuple(phases)

    def _remember(self, expressions, phases, pattern: str, val_score: float, fit: dict | None = None) -> None:
        """Keep the ``--polish-structures`` best distinct validated policies of the search."""
        k = self.config.polish_structures
        if k <= 1 or self.phase != "search":
            return
        key = self._key(expressions, phases)
        if any(self._key(c["expressions"], c["phases"]) == key and c["validation_score"] >= val_score
               for c in self.contenders):
            return
        others = [c for c in self.contenders if self._key(c["expressions"], c["phases"]) != key]
        entry = {"expressions": expressions, "phases": phases, "pattern": pattern,
                 "validation_score": float(val_score), "fit": fit}
        self.contenders = sorted(others + [entry], key=lambda c: -c["validation_score"])[:k]

    def start_polish(self) -> None:
        """From now on, ARS on the best policy's structure (its fit, when it has one); with
        ``--polish-structures K`` first a trial of each of the K best distinct validated ones.

        The search validates structures as sampled, and the one that walked best before fitting need
        not fit best: a 4-leg run's polish took its 8.3 m structure to 14.4 m at the first validation."""
        self.phase = "polish"
        self._polish_judgement()
        best = self.best
        if best is None:
            return
        if "validation_score" in best:
            self._keep_finalist(self._best_finalist())
        trials = [best] + [c for c in self.contenders
                           if self._key(c["expressions"], c["phases"]) != self._key(best["expressions"], best["phases"])]
        self.polish_runs = []
        for t in trials[: self.config.polish_structures]:
            fit = t.get("fit")
            template, theta = parametrize(t["expressions"]) if fit is None else (fit["template"], np.array(fit["theta"]))
            feedback = None
            if self.feedback_inputs:
                template, theta, feedback = with_feedback(template, theta, self.feedback_inputs)
            fitter = self._new_fitter(template, theta)
            run = {"fitter": fitter, "id": self.fits, "phases": t["phases"], "pattern": t["pattern"], "score": -np.inf,
                   "feedback": None if feedback is None else feedback.state()}
            if feedback is not None:
                fitter.scale[feedback.slots()] = FEEDBACK_SCALE
            self._attach_feedback(run)
            self.polish_runs.append(run)
        self.polish_steps = 0

    def _polish_judgement(self) -> None:
        """From the polish on, a falling held-out episode costs ``--fall-cost`` (the search's: 50 m) and a
        would-be best is confirmed on ``--polish-confirm-episodes``; the best is re-scored with the new cost, so
        any iterate that falls less and walks nearly as far replaces it.

        In the search every early walker falls: at 200 m a standing policy would out-score them all and be
        the structure the polish starts from (a 3-minute 4-leg run polished a 2 m shuffle)."""
        self.held_out.reconfigure(self.config.polish_confirm_episodes, self.config.fall_cost)
        best = self.best
        if best is None or "validation_score" not in best or self.config.objective != "walk":
            return
        d = best["validation_distance"]
        falls = best.get("validation_falls", (d - best["validation_score"]) / (d + FALL_COST_M) if d + FALL_COST_M > 0
                         else 0.0)  # checkpoints before validation_falls: from the search's score
        best["validation_falls"] = falls
        best["validation_score"] = float(selection_score([Result(best["validation_return"], d, 0, falls)], "walk",
                                                         self.config.fall_cost)[0])

    def _attach_feedback(self, run: dict) -> None:
        """Search the run's feedback terms on inputs normalised by the polish's running moments."""
        if run.get("feedback") is None:
            return
        feedback = Feedback.from_state(run["feedback"])
        run["fitter"].decode = lambda theta: feedback.fold(theta, *self.polish_moments.mean_std())

    def polish_step(self) -> dict:
        """One ARS step; every ``--validate-every`` steps the fit is validated. During the trials each
        structure has ``--validate-every`` steps in turn (one validation); then the one that validated
        best goes on alone."""
        a = self.config
        t0 = time.perf_counter()
        steps0 = self.fit_env_steps + self.held_out.env_steps
        trial = a.validate_every
        if len(self.polish_runs) > 1 and self.polish_steps == trial * len(self.polish_runs):
            self.polish_runs = [max(self.polish_runs, key=lambda r: r["score"])]
        run = self.polish_runs[self.polish_steps // trial if len(self.polish_runs) > 1 else 0]
        fitter = run["fitter"]
        moments = self.polish_moments if run.get("feedback") is not None else None
        stats = fitter.step(self._fit_score(run["id"], run["phases"], moments))
        self.polish_steps += 1
        validated, distance = 0, ""
        if self.polish_steps % a.validate_every == 0:
            policy = fitter.policy()
            val_score, held_out, confirmed = self.held_out.judge_one(policy, run["phases"], self._bar())
            run["score"] = max(run["score"], float(val_score))
            self._offer(policy, run["phases"], run["pattern"], fitter, val_score, held_out)
            if confirmed:
                self._keep_finalist(Finalist(
                    policy, run["phases"], float(val_score), held_out, self.held_out.episodes + self.held_out.confirm,
                    {"pattern": run["pattern"], "iteration": self.iteration, "score": float(val_score),
                     "return": held_out.ret, "distance": held_out.distance,
                     "fit": {"template": fitter.template, "theta": fitter.numbers().tolist()}}))
            validated, distance = 1, held_out.distance
        best = self.best
        return {"iteration": self.iteration, "best_return": best["return"], "best_distance": best["distance"],
                "best_validation_return": best.get("validation_return", ""),
                "best_validation_distance": best.get("validation_distance", ""), "validated": validated,
                "best_score": best["score"], "best_validation_score": best.get("validation_score", ""),
                "batch_best_return": "", "batch_mean_return": "", "batch_mean_distance": "",
                "quantile_return": stats["best"], "entropy": "", "loss": "", "seconds": time.perf_counter() - t0,
                "env_steps": self.fit_env_steps + self.held_out.env_steps - steps0, "cache_hits": 0,
                "phase_pattern": best["pattern"], "phase": "polish", "fitted": 1,
                "fit_validation_distance": distance, "confirmed": self.held_out.confirmed}

    # -- the audit ---------------------------------------------------------------------------------
    def _keep_finalist(self, entry: Finalist) -> None:
        if self.config.audit_finalists:
            self.finalists = keep_finalist(self.finalists, entry, self.config.audit_finalists,
                                           lambda f: self._key(f.expressions, f.phases))

    def _best_finalist(self) -> Finalist:
        """The best policy as a finalist, with its held-out record."""
        b, c = self.best, self.config
        return Finalist(b["expressions"], b["phases"], float(b["validation_score"]),
                        Result(b["validation_return"], b["validation_distance"], 0, b.get("validation_falls", 0.0)),
                        int(b.get("validation_episodes", c.validate_episodes + c.confirm_episodes)),
                        {"pattern": b["pattern"], "fit": b.get("fit"), "iteration": b["iteration"], "score": b["score"],
                         "return": b["return"], "distance": b["distance"]})

    def _audit_due(self) -> bool:
        """Whether the polish is over: its ``--polish-steps`` are spent."""
        return self.polish_steps >= self.config.polish_steps

    def audit_episodes(self) -> int:
        """Fresh episodes per finalist (``--audit-episodes``; none without finalists to keep)."""
        return self.config.audit_episodes if self.config.audit_finalists else 0

    def audit_step(self) -> dict | None:
        """Run the finalists on fresh terrains; the best over all their held-out episodes becomes the best.
        Ends the run (a row, or None when there was nothing to audit)."""
        t0 = time.perf_counter()
        steps0 = self.held_out.env_steps
        n = self.audit_episodes()
        c = self.config
        ended = f"polish done ({self.polish_steps} steps)"
        if self.polish_steps <= self.audited_at_step:  # a resumed run with nothing new to judge
            self.finished = f"{ended}, audited"
            return None
        if not self.finalists or n == 0:
            why = ("no confirmed candidate" if c.audit_finalists else "--audit-finalists 0") if not self.finalists \
                else "--audit-episodes 0"
            self.finished = f"{ended} (no audit: {why})"
            return None
        judged = self.held_out.audit(self.finalists, n, offset=self.audit_seeds_used)
        k = int(np.argmax([score for score, _, _ in judged]))
        f, (score, result, episodes) = self.finalists[k], judged[k]
        self.audit = {"finalists": len(self.finalists), "episodes": n, "first_seed": self.audit_seeds_used, "chosen": k,
                      "scores_before": [round(x.score, 3) for x in self.finalists],
                      "scores_after": [round(j[0], 3) for j in judged],
                      "distances_after": [round(j[1].distance, 3) for j in judged],
                      "falls_after": [round(j[1].falls, 4) for j in judged]}
        info = f.info
        self._set_best(f.expressions, f.phases, info["pattern"], info["score"], info["return"], info["distance"],
                       score, result, episodes=episodes, iteration=info["iteration"], fit=info.get("fit"))
        # the audit's terrains are seen now: a longer polish (--resume, a larger budget) is audited on the next ones,
        # against the pick, whose record includes these
        self.audit_seeds_used += n
        self.audited_at_step = self.polish_steps
        self.finalists = [self._best_finalist()]
        self.finished = f"{ended}; audit of {self.audit['finalists']} finalists on {n} fresh episodes kept #{k + 1}"
        best = self.best
        return {"iteration": self.iteration, "best_return": best["return"], "best_distance": best["distance"],
                "best_validation_return": best["validation_return"],
                "best_validation_distance": best["validation_distance"], "validated": self.audit["finalists"],
                "best_score": best["score"], "best_validation_score": best["validation_score"],
                "batch_best_return": "", "batch_mean_return": "", "batch_mean_distance": "", "quantile_return": "",
                "entropy": "", "loss": "", "seconds": time.perf_counter() - t0,
                "env_steps": self.held_out.env_steps - steps0, "cache_hits": 0, "phase_pattern": best["pattern"],
                "phase": "audit", "fitted": "", "fit_validation_distance": result.distance,
                "confirmed": self.held_out.confirmed}

    def _select(self, tokens: list, phases: list, names: list[str], S: np.ndarray, R: np.ndarray,
                D: np.ndarray) -> int:
        """Update the best policy from this batch (scores ``S``); returns how many were validated."""
        a = self.config
        order = [int(i) for i in np.argsort(-S, kind="stable")]
        if a.validate_episodes == 0:
            b = order[0]
            if self.best is None or S[b] > self.best["score"]:
                self._set_best(tokens[b], phases[b], names[b], S[b], R[b], D[b])
            return 0
        # a candidate is worth full-length episodes only if it is among the best seen on the training ones
        floor = sorted(self.validated_train_scores, reverse=True)[4 * a.validate_top - 1] \
            if len(self.validated_train_scores) >= 4 * a.validate_top else -np.inf
        seen, chosen = set(), []
        for i in order:
            key = (tuple(map(tuple, tokens[i])), None if phases[i] is None else tuple(phases[i]))
            if S[i] <= floor or len(chosen) == a.validate_top:
                break
            if key not in seen:
                seen.add(key)
                chosen.append(i)
        if not chosen:
            return 0
        VS, held_out, _ = self.held_out.judge([tokens[i] for i in chosen], [phases[i] for i in chosen], self._bar())
        self.validated_train_scores.extend(float(S[i]) for i in chosen)
        for k, i in enumerate(chosen):
            self._remember(tokens[i], phases[i], names[i], float(VS[k]))
        k = int(np.argmax(VS))
        if self.best is None or VS[k] > self.best["validation_score"]:
            i = chosen[k]
            self._set_best(tokens[i], phases[i], names[i], S[i], R[i], D[i], VS[k], held_out[k])
        return len(chosen)

    def _bar(self) -> float:
        """The held-out score a candidate must beat to become the best."""
        return self.best.get("validation_score", -np.inf) if self.best else -np.inf

    def _set_best(self, tokens, phases, name, score, ret, dist, val_score=None, val: Result | None = None,
                  episodes: int | None = None, iteration: int | None = None, fit: dict | None = None) -> None:
        """Make this the best policy (and write policy.json). ``episodes``: how many held-out episodes ``val``
        pools (by default every best was confirmed, as it beat the bar: the screen's and the confirmation's)."""
        self.best = {"score": float(score), "return": float(ret), "distance": float(dist), "expressions": tokens,
                     "phases": phases, "iteration": self.iteration if iteration is None else iteration, "pattern": name}
        if val is not None:
            self.best |= {"validation_score": float(val_score), "validation_return": float(val.ret),
                          "validation_distance": float(val.distance), "validation_falls": float(val.falls),
                          "validation_episodes": episodes or self.held_out.episodes + self.held_out.confirm}
        if fit is not None:
            self.best["fit"] = fit
        self.save_policy()

    # -- persistence ------------------------------------------------------------------------------
    def best_policy(self) -> Policy:
        a, best = self.config, self.best
        meta = {"method": a.method, "seed": a.seed, "iterations": self.iteration, "best_iteration": best["iteration"],
                "train_return": best["return"], "train_distance": best["distance"],
                "train_episode_steps": a.episode_steps, "phase_pattern": best["pattern"],
                "validation_return": best.get("validation_return"),
                "validation_distance": best.get("validation_distance"), "validation_falls": best.get("validation_falls"),
                "validation_episodes": best.get("validation_episodes", a.validate_episodes), "objective": a.objective,
                "fitted": "fit" in best, "phase": self.phase, "audit": self.audit, "polish_steps": self.polish_steps,
                **self.work_meta(), "timing": self.timing_meta(), "fspgen_version": __version__,
                "args": a.settings()}
        return Policy(legs=a.legs, expressions=best["expressions"], dimx=self.dimx, phases=best["phases"],
                      period=a.period, torque_cost=a.torque_cost, meta=meta)

    def save_policy(self) -> None:
        self.best_policy().save(self.dir / "policy.json")

    def save_checkpoint(self) -> None:
        """Everything needed to resume exactly; policy.json is refreshed so its meta counts every iteration."""
        if self.best is not None:
            self.save_policy()
        state = {"iteration": self.iteration, "best": self.best, "generator": self.generator.state_dict(),
                 "phase_logits": self.phase_logits.detach().clone(), "optim": self.optim.state_dict(),
                 "torch_rng": torch.get_rng_state(), "sample_rng": self.torch_gen.get_state(),
                 "cache": cache_to_json(self.evaluator.cache), "validation_cache": cache_to_json(self.held_out.screen.cache),
                 "confirm_cache": cache_to_json(self.held_out.confirmer.cache), "confirmed": self.held_out.confirmed,
                 "validated_train_scores": self.validated_train_scores, "config": asdict(self.config),
                 "fitted": sorted(self.fitted, key=repr), "fits": self.fits, "phase": self.phase,
                 "run": self.run_state(), "fit_env_steps": self.fit_env_steps,
                 "contenders": self.contenders,
                 "polish_runs": [dict(r, fitter=r["fitter"].state()) for r in self.polish_runs],
                 "polish_steps": self.polish_steps, "polish_moments": self.polish_moments.state(),
                 "finalists": [f.state() for f in self.finalists], "audit": self.audit,
                 "audit_seeds_used": self.audit_seeds_used, "audited_at_step": self.audited_at_step,
                 "queue": self.queue.state(), "extra": self.extra_state()}
        tmp = self.dir / (CHECKPOINT + ".tmp")
        torch.save(state, tmp)
        tmp.replace(self.dir / CHECKPOINT)

    @classmethod
    def read_checkpoint(cls, path: Path) -> dict:
        return read_torch_checkpoint(path, "FSP")

    def load_checkpoint(self) -> None:
        path = self.dir / CHECKPOINT
        state = self.read_checkpoint(path)
        try:
            self._restore(state)
        except (KeyError, TypeError, ValueError, IndexError, RuntimeError) as err:
            raise FspgenError(f"{path}: damaged or incompatible checkpoint ({type(err).__name__}: "
                              f"{str(err).splitlines()[0][:120] if str(err) else 'no detail'})") from None

    def extra_state(self) -> dict:
        """What a subclass adds to the checkpoint (JSON-safe)."""
        return {}

    def restore_extra(self, extra: dict) -> None:
        """Restore ``extra_state`` before the generator's weights are loaded."""

    def _restore(self, state: dict) -> None:
        self.restore_extra(state["extra"])
        self.iteration, self.best = state["iteration"], state["best"]
        self.generator.load_state_dict(state["generator"])
        with torch.no_grad():
            self.phase_logits.copy_(state["phase_logits"])
        self.optim.load_state_dict(state["optim"])
        torch.set_rng_state(state["torch_rng"])
        self.torch_gen.set_state(state["sample_rng"])
        self.evaluator.cache = cache_from_json(state["cache"])
        if state["phase"] == "polish":  # the polish's judgement (the best was re-scored when the polish began)
            self.held_out.reconfigure(self.config.polish_confirm_episodes, self.config.fall_cost)
        self.held_out.screen.cache = cache_from_json(state["validation_cache"])
        self.held_out.confirmer.cache = cache_from_json(state.get("confirm_cache", "[]"))
        self.held_out.confirmed = int(state.get("confirmed", 0))
        self.validated_train_scores = list(state["validated_train_scores"])
        self.fitted = {(tuple(map(tuple, s)), None if p is None else tuple(p)) for s, p in state["fitted"]}
        self.fits, self.phase, self.fit_env_steps = state["fits"], state["phase"], state["fit_env_steps"]
        self.restore_run_state(state.get("run", state))  # before "run": its fields at the top
        self.contenders = list(state.get("contenders", []))
        if "polish_runs" in state:
            self.polish_runs = [dict(r, fitter=ARSFitter.from_state(r["fitter"])) for r in state["polish_runs"]]
            for run in self.polish_runs:
                self._attach_feedback(run)
        else:  # a checkpoint from before --polish-structures: one fitter, on the best's phases
            self.polish_runs = [] if state["polisher"] is None else [
                {"fitter": ARSFitter.from_state(state["polisher"]), "id": state["polish_id"],
                 "phases": self.best["phases"], "pattern": self.best["pattern"], "score": -np.inf}]
        self.polish_steps = state["polish_steps"]
        if "polish_moments" in state:
            self.polish_moments = RunningMoments.from_state(state["polish_moments"])
        self.finalists = [Finalist.from_state(f) for f in state.get("finalists", [])]
        self.audit = state.get("audit")
        self.audit_seeds_used = int(state.get("audit_seeds_used", 0))
        self.audited_at_step = int(state.get("audited_at_step", -1))
        if self.audit is not None and "audit_seeds_used" not in state:  # audited before audits could follow audits
            self.audit_seeds_used, self.audited_at_step = int(self.audit["episodes"]), self.polish_steps
            self.finalists = [self._best_finalist()]
        self.queue.restore(state.get("queue", []))

    # -- the run loop's hooks (train/base.py) -------------------------------------------------------
    def start(self) -> None:
        self.evaluator.backend = self.held_out.backend = make_backend(self.config.workers, self.config.backend, self.config.address or None)

    def close(self) -> None:
        self.evaluator.backend.close()

    def iterate(self) -> dict | None:
        """One search iteration or polish step; None when the search just ended (the phase changed)."""
        c = self.config
        if self.phase == "search":
            if self.iteration >= c.iterations:
                if c.fit == "none" or c.polish_steps == 0:
                    self.finished = "search done"
                else:
                    self.start_polish()
                return None
            return self.step()
        return self.audit_step() if self._audit_due() else self.polish_step()

    def checkpoint_due(self) -> bool:
        return super().checkpoint_due() or self.phase == "polish"  # a polish step leaves the iteration as it is

    def progress(self) -> str:
        c = self.config
        if self.phase == "search":
            return f"{self.iteration} of {c.iterations} search iterations"
        return f"{self.iteration} search iterations and {self.polish_steps} of {c.polish_steps} polish steps"

    def done(self) -> str | None:
        c, best = self.config, self.best
        if self.finished:
            return self.finished
        if c.target_distance is not None and best and best.get("validation_distance", -np.inf) >= c.target_distance:
            return f"held-out distance {best['validation_distance']:.2f} m reached --target-distance {c.target_distance:g}"
        if self.phase == "polish" and not self.polish_runs:
            return "polish done"
        return None

    def summary(self) -> list[str]:
        best, c = self.best, self.config
        if best is None:
            raise FspgenError("no policy was evaluated; raise --time-budget or --iterations")
        held = (f"held-out {best.get('validation_episodes', c.validate_episodes)}×{MAX_EPISODE_STEPS} steps: distance "
                f"{best['validation_distance']:.2f} m, falls {best.get('validation_falls', 0.0):.0%}, "
                f"return {best['validation_return']:.1f}" if "validation_return" in best else
                f"training episodes: distance {best['distance']:.2f} m")
        lines = [f"{self.iteration} search iterations, {self.polish_steps} polish steps"]
        if self.audit:
            a = self.audit
            lines.append(f"audit: {a['finalists']} finalists on {a['episodes']} fresh episodes each; kept #{a['chosen'] + 1} "
                         f"(held-out scores before {', '.join(f'{x:.1f}' for x in a['scores_before'])}; "
                         f"after {', '.join(f'{x:.1f}' for x in a['scores_after'])})")
        return lines + [f"best: {held} -> {self.dir / 'policy.json'}"]
