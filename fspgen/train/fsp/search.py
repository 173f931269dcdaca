"""FSP's search (paper §III-C, eq. 8–9): the generator samples a batch of multi-expression policies, they
are evaluated jointly, and the top-ε quantile takes one Adam step on

    L = -E_top[(R - R_ε) · log p(π)] - β · E_top[H]

With Dim-X the generator samples 2 expressions over the 20-value leg-centric input whatever the leg count;
phases are a fixed pattern or list or, with ``--phases learn``, a categorical over the named patterns trained
by the same gradient. With ``--pq-size K`` the K best distinct structures so far (``queue.py``, DSO's PQT)
add their log-likelihood to the loss. The batch leaders that beat the best validated so far on their training
episodes are judged on held-out seeds (``selection.HeldOut``); the best by that judgement is the run's best.
With ``--fit-top K`` the K best new structures of a batch are also fitted by ARS for ``--fit-steps`` steps.
With ``--base`` every sample is evaluated, judged and kept on top of that law (``base_law.py``); the generator
and its queue see the samples alone.
DSP uses this phase with one expression per generator, one generator per action dimension.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from ...dimx import GAIT_PATTERNS, input_names, phase_pattern
from ..evaluator import JointEvaluator, cache_from_json, cache_to_json
from ..fitting import parametrize
from ..generator import GeneratorConfig, PolicyGenerator
from ..objectives import objective
from ..priors import input_prior
from ..queue import PriorityQueue
from .records import Row, policy_key
from .shared import RunContext

LEARNABLE = list(GAIT_PATTERNS)


class SearchPhase:
    """The generator, its optimiser and queue, the training evaluator, and what the search remembers."""

    name = "search"

    def __init__(self, ctx: RunContext, n_expressions: int) -> None:
        self.ctx = ctx
        c = ctx.config
        torch.manual_seed(c.seed)
        self.torch_gen = torch.Generator().manual_seed(c.seed)
        self.phase_logits = torch.zeros(len(LEARNABLE), requires_grad=True)
        self.new_generator(n_expressions)
        seeds = tuple(int(s) for s in np.random.SeedSequence(c.seed).generate_state(c.episodes) % (2 ** 31))
        self.evaluator = JointEvaluator(ctx.spec, seeds, max_steps=c.episode_steps, stall_steps=c.stall_steps)
        self.validated_train_scores: list[float] = []  # training scores of every validated candidate
        self.fitted: set[tuple] = set()                 # canonical structures fitted so far (each once)
        self.contenders: list[dict] = []                # the best distinct validated policies: polish trials

    def new_generator(self, n: int) -> None:
        """A fresh generator of ``n`` expressions, its optimiser and its (empty) priority queue."""
        ctx, c = self.ctx, self.ctx.config
        self.generator = PolicyGenerator(ctx.library, n, GeneratorConfig(
            hidden=c.hidden, cell=c.cell, min_len=c.min_len, max_len=c.search_max_len(), soft_len=c.soft_len,
            token_log_prior=input_prior(ctx.library, input_names(ctx.dimx, c.legs)[: ctx.n_inputs], c.input_prior)))
        params = list(self.generator.parameters()) + ([self.phase_logits] if ctx.phases_mode == "learn" else [])
        self.optim = torch.optim.Adam(params, lr=c.lr)
        self.queue = PriorityQueue(c.pq_size)

    def forget(self) -> None:
        """A new dimension (DSP): nothing validated yet, no contenders."""
        self.validated_train_scores = []
        self.contenders = []

    def _sample_phases(self, batch: int) -> tuple[list, torch.Tensor, torch.Tensor, list[str]]:
        """Per-policy phases, their log-probabilities and entropy (zero unless learnable)."""
        ctx, legs = self.ctx, self.ctx.config.legs
        if not ctx.dimx:
            return [None] * batch, torch.zeros(batch), torch.zeros(batch), [""] * batch
        mode = ctx.phases_mode
        if mode != "learn":
            name = mode if isinstance(mode, str) else "list"
            return [ctx.run_phases()] * batch, torch.zeros(batch), torch.zeros(batch), [name] * batch
        dist = torch.distributions.Categorical(logits=self.phase_logits)
        k = torch.multinomial(dist.probs, batch, replacement=True, generator=self.torch_gen)
        names = [LEARNABLE[i] for i in k.tolist()]
        return ([phase_pattern(n, legs).tolist() for n in names], dist.log_prob(k),
                dist.entropy().expand(batch), names)

    def step(self) -> Row:
        """One search iteration."""
        ctx, a = self.ctx, self.ctx.config
        t0 = time.perf_counter()
        steps0 = self.evaluator.env_steps + ctx.env_steps()
        hits0 = self.evaluator.cache_hits
        samples = self.generator.sample(a.batch_size, a.entropy_gamma, self.torch_gen)
        phases, ph_logp, ph_ent, ph_names = self._sample_phases(a.batch_size)
        policies = ctx.policies(samples.tokens)
        results = self.evaluator.results(policies, phases)
        R, D = np.array([r.ret for r in results]), np.array([r.distance for r in results])
        S = objective(results, a.objective)
        S_sampled = S.copy()
        fitted, fit_distance = self._fit_leaders(policies, phases, ph_names, S)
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
        ctx.iteration += 1
        b = int(np.argmax(S))
        validated = self._select(policies, phases, ph_names, S_sampled, R, D)
        return Row(iteration=ctx.iteration, validated=validated, batch_best_return=float(R[b]),
                   batch_mean_return=float(R.mean()), batch_mean_distance=float(D.mean()), quantile_return=r_eps,
                   entropy=float(samples.entropy.detach().mean()), loss=float(loss.detach()),
                   seconds=time.perf_counter() - t0, env_steps=self.evaluator.env_steps + ctx.env_steps() - steps0,
                   cache_hits=self.evaluator.cache_hits - hits0,
                   phase_pattern=max(set(ph_names), key=ph_names.count), phase="search", fitted=fitted,
                   fit_validation_distance=fit_distance, confirmed=ctx.held_out.confirmed).with_best(ctx.best)

    def _queue_log_prob(self) -> torch.Tensor:
        """Log-probability under the generator (and the learnable phases) of every queued policy."""
        entries = self.queue.entries
        logp, _ = self.generator.log_prob(self.generator.encode([e.tokens for e in entries]))
        if self.ctx.phases_mode == "learn":
            log_pi = torch.log_softmax(self.phase_logits, dim=0)
            logp = logp + log_pi[torch.tensor([LEARNABLE.index(e.pattern) for e in entries])]
        return logp

    def _fit_leaders(self, tokens: list, phases: list, names: list[str], S: np.ndarray) -> tuple[int, float | str]:
        """Fit the best ``--fit-top`` structures of the batch not fitted before; their fitted held-out
        score replaces the sampled one in ``S`` (in place). Returns (how many, best fitted held-out distance)."""
        ctx, a = self.ctx, self.ctx.config
        if a.fit == "none" or a.fit_top == 0:
            return 0, ""
        chosen = []
        for i in np.argsort(-S, kind="stable"):
            key = policy_key(tokens[i], phases[i])
            if key not in self.fitted:
                self.fitted.add(key)
                chosen.append(int(i))
            if len(chosen) == a.fit_top:
                break
        best_distance: float | str = ""
        for i in chosen:
            fitter = ctx.new_fitter(*parametrize(tokens[i]))
            score = ctx.fit_score(ctx.fits, phases[i])
            for _ in range(a.fit_steps):
                fitter.step(score)
            policy = fitter.policy()
            val_score, held_out, _ = ctx.held_out.judge_one(policy, phases[i], ctx.bar())
            S[i] = max(S[i], val_score)
            best_distance = max(best_distance or -np.inf, held_out.distance)
            ctx.offer(policy, phases[i], names[i], fitter, val_score, held_out)
            self.remember(policy, phases[i], names[i], val_score,
                          {"template": fitter.template, "theta": fitter.theta.tolist()})
        return len(chosen), best_distance

    def remember(self, expressions, phases, pattern: str, val_score: float, fit: dict | None = None) -> None:
        """Keep the ``--polish-structures`` best distinct validated policies."""
        k = self.ctx.config.polish_structures
        if k <= 1:
            return
        key = policy_key(expressions, phases)
        if any(policy_key(c["expressions"], c["phases"]) == key and c["validation_score"] >= val_score
               for c in self.contenders):
            return
        others = [c for c in self.contenders if policy_key(c["expressions"], c["phases"]) != key]
        entry = {"expressions": expressions, "phases": phases, "pattern": pattern,
                 "validation_score": float(val_score), "fit": fit}
        self.contenders = sorted(others + [entry], key=lambda c: -c["validation_score"])[:k]

    def _select(self, tokens: list, phases: list, names: list[str], S: np.ndarray, R: np.ndarray,
                D: np.ndarray) -> int:
        """Update the best policy from this batch (scores ``S``); returns how many were validated."""
        ctx, a = self.ctx, self.ctx.config
        order = [int(i) for i in np.argsort(-S, kind="stable")]
        if a.validate_episodes == 0:
            b = order[0]
            if ctx.best is None or S[b] > ctx.best.score:
                ctx.keep_best(tokens[b], phases[b], names[b], S[b], R[b], D[b])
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
        VS, held_out, _ = ctx.held_out.judge([tokens[i] for i in chosen], [phases[i] for i in chosen], ctx.bar())
        self.validated_train_scores.extend(float(S[i]) for i in chosen)
        for k, i in enumerate(chosen):
            self.remember(tokens[i], phases[i], names[i], float(VS[k]))
        k = int(np.argmax(VS))
        if ctx.best is None or VS[k] > ctx.bar():
            i = chosen[k]
            ctx.keep_best(tokens[i], phases[i], names[i], S[i], R[i], D[i], ctx.record(VS[k], held_out[k]))
        return len(chosen)

    # -- persistence ------------------------------------------------------------------------------
    def state(self) -> dict:
        return {"generator": self.generator.state_dict(), "phase_logits": self.phase_logits.detach().clone(),
                "optim": self.optim.state_dict(), "torch_rng": torch.get_rng_state(),
                "sample_rng": self.torch_gen.get_state(), "cache": cache_to_json(self.evaluator.cache),
                "validated_train_scores": self.validated_train_scores, "fitted": sorted(self.fitted, key=repr),
                "contenders": self.contenders, "queue": self.queue.state()}

    def restore(self, state: dict) -> None:
        self.generator.load_state_dict(state["generator"])
        with torch.no_grad():
            self.phase_logits.copy_(state["phase_logits"])
        self.optim.load_state_dict(state["optim"])
        torch.set_rng_state(state["torch_rng"])
        self.torch_gen.set_state(state["sample_rng"])
        self.evaluator.cache = cache_from_json(state["cache"])
        self.validated_train_scores = list(state["validated_train_scores"])
        self.fitted = {(tuple(map(tuple, s)), None if p is None else tuple(p)) for s, p in state["fitted"]}
        self.contenders = list(state["contenders"])
        self.queue.restore(state["queue"])
