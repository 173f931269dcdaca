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
episodes) is re-run on ``--validate-episodes`` full 1000-step episodes of other
seeds, and policy.json holds the best by that validation return. A policy that
only fits the training episodes (a gait that falls at step 501, or on the next
seed) is then not what the user gets.

The numbers of a shape are fitted, not sampled (``fitting.py``): every iteration the best new
structure of the batch gets ``--fit-steps`` steps of augmented random search on its constants and
input gains, and the fitted policy is validated like any other. The last ``--polish-fraction`` of
the ``--time-budget`` goes to ARS on the best validated fit alone. The generator is trained on the
batch as sampled (eq. 8–9); the fitted score of a structure replaces its sampled one in that
gradient, so the RNN learns which shapes fit well (as DSO does with its constant optimiser).

The run directory holds metrics.csv (one row per iteration), policy.json (best
so far, rewritten whenever it improves), and checkpoint.pt (everything needed to
resume exactly: generator, optimiser, RNG states, evaluation cache, best).
"""

from __future__ import annotations

import argparse
import csv
import json
import pickle
import signal
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from .. import __version__
from ..dimx import LEG_ACT_DIM, LEG_OBS_DIM, PATTERNS, input_group, input_names, phase_pattern
from ..envs import check_legs
from ..envs.multileg_walker import FALL_REWARD
from ..errors import FspgenError
from ..evaluator import EnvSpec, JointEvaluator, Result, make_backend
from ..generator import GeneratorConfig, PolicyGenerator
from ..policy import Policy, obs_dim
from ..paper import walk_distance
from ..symbolic import Library
from ..symbolic.program import canonical_tokens
from .fitting import ARSConfig, ARSFitter, parametrize

METRICS = ["iteration", "best_return", "best_distance", "best_validation_return", "best_validation_distance",
           "validated", "best_score", "best_validation_score", "batch_best_return", "batch_mean_return",
           "batch_mean_distance", "quantile_return", "entropy", "loss", "seconds", "env_steps", "cache_hits",
           "phase_pattern", "phase", "wall_seconds", "fitted", "fit_validation_distance"]
LEARNABLE = list(PATTERNS)
OBJECTIVES = ("walk", "return", "progress", "distance")


def objective(results: list[Result], kind: str) -> np.ndarray:
    """Per-policy score the trainer maximises (see --objective)."""
    if kind == "walk":
        return np.array([r.distance * (1.0 - 0.5 * r.falls) for r in results])
    if kind == "distance":
        return np.array([r.distance for r in results])
    if kind == "progress":
        return np.array([r.ret - FALL_REWARD * r.falls for r in results])
    return np.array([r.ret for r in results])


FALL_COST_M = 50.0
"""Selection under ``walk``: a held-out episode that falls counts as -50 m instead of its distance."""


def selection_score(results: list[Result], kind: str) -> np.ndarray:
    """Held-out score that picks policy.json: the objective, with falls made costly under ``walk``.

    The search may trade a fall for distance (it needs the gradient from walkers that fall), the
    policy a user gets should not: with the objective's halving, a 65 m gait that fell in 16 of
    100 episodes beat every upright one (8 legs). Result holds means, so a falling episode's
    distance is approximated by the mean distance.
    """
    if kind != "walk":
        return objective(results, kind)
    return np.array([r.distance - (r.distance + FALL_COST_M) * r.falls for r in results])


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("FSP")
    g.add_argument("--iterations", type=int, default=1000, help="most search iterations (the time budget "
                   "usually ends the search first)")
    g.add_argument("--time-budget", type=float, default=20.0, metavar="MINUTES",
                   help="wall time of the whole run; the search stops at (1 - polish fraction) of it")
    g.add_argument("--target-distance", type=float, default=None, metavar="METRES",
                   help="stop once the best policy's held-out distance reaches this")
    g.add_argument("--batch-size", type=int, default=128)
    g.add_argument("--episodes", type=int, default=2, help="episodes per policy (N_E)")
    g.add_argument("--episode-steps", type=int, default=500, help="training episode length (eval uses 1000)")
    g.add_argument("--stall-steps", type=int, default=100, help="end a training episode after this many steps "
                   "without 0.1 m of progress (0: never)")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--objective", choices=OBJECTIVES, default="walk",
                   help="what the gradient and the selection maximise: walk (distance, halved for an "
                   "episode that falls; in the held-out selection a fall counts as -50 m), the env's return "
                   "(the paper), progress (the return without the fall penalty; a fall still ends the "
                   "episode), or distance")
    g.add_argument("--validate-episodes", type=int, default=8, help="held-out 1000-step episodes that pick the "
                   "best policy (0: pick by training return)")
    g.add_argument("--validate-top", type=int, default=2, help="batch leaders validated per iteration")
    g.add_argument("--epsilon", type=float, default=0.1, help="risk-seeking quantile")
    g.add_argument("--entropy-weight", type=float, default=0.01, help="beta")
    g.add_argument("--entropy-gamma", type=float, default=0.7, help="per-position entropy discount")
    g.add_argument("--lr", type=float, default=5e-3)
    g.add_argument("--hidden", type=int, default=32)
    g.add_argument("--cell", choices=("lstm", "gru"), default="lstm")
    g.add_argument("--min-len", type=int, default=4)
    g.add_argument("--max-len", type=int, default=30)
    g.add_argument("--soft-len", type=float, default=10.0)
    g.add_argument("--constants", default="0.1,1.0,5.0", help="comma-separated constant tokens")
    g.add_argument("--input-prior", choices=("grouped", "uniform"), default="grouped",
                   help="grouped: each sensor (clock, hull, leg joints, lidar) gets the same share of input "
                   "samples; uniform: each input does (the 10 lidar rays then take half)")
    g.add_argument("--phases", default="alternating",
                   help=f"Dim-X phases: a pattern ({', '.join(PATTERNS)}), 'learn', or comma-separated radians")
    g.add_argument("--period", type=int, default=60, help="clock period in steps")
    g.add_argument("--torque-cost", choices=("sum", "per_pair"), default="per_pair")
    f = p.add_argument_group("constant fitting (ARS on the constants and input gains of a structure)")
    f.add_argument("--fit", choices=("ars", "none"), default="ars", help="none: the paper's FSP, constants as sampled, no polish")
    f.add_argument("--fit-top", type=int, default=0, help="new structures of each batch to fit during the search "
                   "(0: none; fitting inside the search costs iterations, see the README's A/B table)")
    f.add_argument("--fit-steps", type=int, default=8, help="ARS steps per fitted structure during the search")
    f.add_argument("--fit-directions", type=int, default=8, help="ARS antithetic directions per step")
    f.add_argument("--fit-keep", type=int, default=4, help="ARS directions kept per step (top b)")
    f.add_argument("--fit-step-size", type=float, default=0.05, help="ARS alpha, relative to each parameter's scale")
    f.add_argument("--fit-noise", type=float, default=0.05, help="ARS nu, relative to each parameter's scale")
    f.add_argument("--fit-episodes", type=int, default=1, help="1000-step episodes per ARS candidate")
    f.add_argument("--polish-fraction", type=float, default=0.25,
                   help="share of --time-budget spent fitting the best structure alone after the search")
    f.add_argument("--polish-steps", type=int, default=0, help="most ARS steps of the polish (0: until the budget)")
    f.add_argument("--validate-every", type=int, default=5, help="polish: validate the fit every this many steps")
    g.add_argument("--workers", type=int, default=0, help="evaluator processes (0: one per core)")
    g.add_argument("--checkpoint-every", type=int, default=1, help="iterations between checkpoints; an "
                   "interrupt inside an iteration resumes from the last one")


def _phases_arg(text: str, legs: int) -> str | list[float]:
    if text in PATTERNS or text == "learn":
        return text
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise FspgenError(f"--phases: {text!r} is neither a pattern ({', '.join(PATTERNS)}), 'learn', "
                          "nor a list of numbers") from None
    return phase_pattern(values, legs).tolist()


def _check(args: argparse.Namespace) -> None:
    check_legs(args.legs)
    for name in ("iterations", "batch_size", "episodes", "episode_steps", "hidden", "min_len", "max_len", "period"):
        if getattr(args, name) < 1:
            raise FspgenError(f"--{name.replace('_', '-')} must be at least 1, got {getattr(args, name)}")
    for name in ("validate_episodes", "validate_top"):
        if getattr(args, name) < 0 or (name == "validate_top" and args.validate_top < 1):
            raise FspgenError(f"--{name.replace('_', '-')} must be at least {int(name == 'validate_top')}, "
                              f"got {getattr(args, name)}")
    if args.fit_top < 0:
        raise FspgenError(f"--fit-top must be at least 0, got {args.fit_top}")
    for name in ("fit_steps", "fit_directions", "fit_keep", "fit_episodes", "validate_every"):
        if getattr(args, name) < 1:
            raise FspgenError(f"--{name.replace('_', '-')} must be at least 1, got {getattr(args, name)}")
    if args.fit_keep > args.fit_directions:
        raise FspgenError(f"--fit-keep {args.fit_keep} exceeds --fit-directions {args.fit_directions}")
    for name in ("fit_step_size", "fit_noise", "time_budget"):
        if not (getattr(args, name) > 0 and np.isfinite(getattr(args, name))):
            raise FspgenError(f"--{name.replace('_', '-')} must be a positive number, got {getattr(args, name)}")
    if not 0 <= args.polish_fraction < 1:
        raise FspgenError(f"--polish-fraction must be in [0, 1), got {args.polish_fraction}")
    if args.polish_steps < 0:
        raise FspgenError(f"--polish-steps must be at least 0, got {args.polish_steps}")
    if args.target_distance is not None and not np.isfinite(args.target_distance):
        raise FspgenError(f"--target-distance must be a finite number, got {args.target_distance}")
    if not 0 < args.epsilon <= 1:
        raise FspgenError(f"--epsilon must be in (0, 1], got {args.epsilon}")
    if args.min_len > args.max_len:
        raise FspgenError(f"--min-len {args.min_len} exceeds --max-len {args.max_len}")


def input_prior(library: Library, names: list[str], kind: str) -> tuple[float, ...]:
    """Log-weights per token that give every sensor group the same share of the input samples.

    The total probability of "some input" is unchanged (the weights average to 1 over inputs);
    operators and constants get 0. Without it the 10 lidar rays, which matter little on this
    terrain, take half of all input draws and the one clock input a twentieth.
    """
    if kind == "uniform":
        return ()
    groups = [input_group(n) for n in names]
    size = {g: groups.count(g) for g in groups}
    weight = {g: len(names) / (len(size) * size[g]) for g in size}
    by_input = {f"s{i}": float(np.log(weight[g])) for i, g in enumerate(groups)}
    return tuple(by_input.get(tok, 0.0) for tok in library.tokens)


class FSPTrainer:
    """One training run in one run directory."""

    def __init__(self, args: argparse.Namespace) -> None:
        _check(args)
        self.args = args
        self.dir = Path(args.output)
        self.dimx = args.method == "fsp-dimx"
        self.phases_mode = _phases_arg(args.phases, args.legs) if self.dimx else None
        constants = tuple(c.strip() for c in args.constants.split(",") if c.strip())
        n_in = LEG_OBS_DIM if self.dimx else obs_dim(args.legs)
        n_out = LEG_ACT_DIM if self.dimx else 2 * args.legs
        self.library = Library(n_inputs=n_in, constants=constants)
        Policy(legs=args.legs, expressions=[["s0"]] * n_out, dimx=self.dimx, period=args.period)  # validates shapes
        torch.manual_seed(args.seed)
        self.torch_gen = torch.Generator().manual_seed(args.seed)
        self.generator = PolicyGenerator(self.library, n_out, GeneratorConfig(
            hidden=args.hidden, cell=args.cell, min_len=args.min_len, max_len=args.max_len, soft_len=args.soft_len,
            token_log_prior=input_prior(self.library, input_names(self.dimx, args.legs), args.input_prior)))
        self.phase_logits = torch.zeros(len(LEARNABLE), requires_grad=True)
        params = list(self.generator.parameters()) + ([self.phase_logits] if self.phases_mode == "learn" else [])
        self.optim = torch.optim.Adam(params, lr=args.lr)
        seeds = tuple(int(s) for s in np.random.SeedSequence(args.seed).generate_state(args.episodes) % (2 ** 31))
        spec = EnvSpec(args.legs, args.period, args.torque_cost)
        self.evaluator = JointEvaluator(spec, seeds, max_steps=args.episode_steps, stall_steps=args.stall_steps)
        held_out = np.random.SeedSequence([args.seed, 1]).generate_state(args.validate_episodes) % (2 ** 31)
        self.validator = JointEvaluator(spec, tuple(int(s) for s in held_out), max_steps=1000,
                                        stall_steps=args.stall_steps)
        self.spec = spec
        self.iteration = 0
        self.best: dict | None = None
        self.validated_train_scores: list[float] = []  # training scores of every validated candidate
        self.ars = ARSConfig(args.fit_directions, args.fit_keep, args.fit_step_size, args.fit_noise)
        self.fitted: set[tuple] = set()       # canonical structures fitted so far (each is fitted once)
        self.fits = 0                         # fits started, names each fit's seed stream
        self.polisher: ARSFitter | None = None
        self.phase = "search"
        self.wall = 0.0                       # seconds of training so far, over every resume
        self.walked_at: float | None = None   # wall seconds when the held-out distance passed the paper's
        self.fit_env_steps = 0
        self.polish_id = 0
        self.polish_steps = 0

    # -- phases -----------------------------------------------------------------------------------
    def _sample_phases(self, batch: int) -> tuple[list, torch.Tensor, torch.Tensor, list[str]]:
        """Per-policy phases, their log-probabilities and entropy (zero unless learnable)."""
        legs = self.args.legs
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
        a = self.args
        t0 = time.perf_counter()
        steps0 = self.evaluator.env_steps + self.validator.env_steps + self.fit_env_steps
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
                "env_steps": self.evaluator.env_steps + self.validator.env_steps + self.fit_env_steps - steps0,
                "cache_hits": self.evaluator.cache_hits - hits0,
                "phase_pattern": max(set(ph_names), key=ph_names.count), "phase": "search",
                "fitted": fitted, "fit_validation_distance": fit_distance}

    # -- constant fitting ---------------------------------------------------------------------------
    def _fit_score(self, fit_id: int, phases: list[float] | None) -> "Callable":
        """The ARS scorer of one fit: every step runs all candidates on the same fresh terrain seeds."""
        a = self.args

        def score(policies: list[list[list[str]]], step: int) -> np.ndarray:
            seq = np.random.SeedSequence([a.seed, 2, fit_id, step])
            seeds = tuple(int(x) for x in seq.generate_state(a.fit_episodes) % (2 ** 31))
            ev = JointEvaluator(self.spec, seeds, max_steps=1000, stall_steps=a.stall_steps,
                                backend=self.evaluator.backend)
            results = ev.results(policies, [phases] * len(policies))
            self.fit_env_steps += ev.env_steps
            return objective(results, a.objective)

        return score

    def _new_fitter(self, template, theta: np.ndarray) -> ARSFitter:
        """An ARS fitter with the next fit number and its own seed stream."""
        self.fits += 1
        seed = int(np.random.SeedSequence([self.args.seed, 3, self.fits]).generate_state(1)[0])
        return ARSFitter(template, theta, self.ars, seed=seed)

    def _fit_leaders(self, tokens: list, phases: list, names: list[str], S: np.ndarray) -> tuple[int, float | str]:
        """Fit the best ``--fit-top`` structures of the batch not fitted before; their fitted held-out
        score replaces the sampled one in ``S`` (in place). Returns (how many, best fitted held-out distance)."""
        a = self.args
        if a.fit == "none" or a.fit_top == 0:
            return 0, ""
        chosen = []
        for i in np.argsort(-S, kind="stable"):
            key = (tuple(canonical_tokens(e) for e in tokens[i]), None if phases[i] is None else tuple(phases[i]))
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
            held_out = self.validator.results([policy], [phases[i]])[0]
            val_score = float(selection_score([held_out], a.objective)[0])
            S[i] = max(S[i], val_score)
            best_distance = max(best_distance or -np.inf, held_out.distance)
            self._offer(policy, phases[i], names[i], fitter, val_score, held_out)
        return len(chosen), best_distance

    def _offer(self, policy, phases, name, fitter: ARSFitter, val_score: float, held_out: Result) -> None:
        """Make a fitted policy the best if its held-out score beats the best so far."""
        if self.best is None or val_score > self.best.get("validation_score", -np.inf):
            self._set_best(policy, phases, name, val_score, held_out.ret, held_out.distance, val_score, held_out)
            self.best["fit"] = {"template": fitter.template, "theta": fitter.theta.tolist()}

    def start_polish(self) -> None:
        """From now on, ARS on the best policy's structure alone (its fit, when it has one)."""
        self.phase = "polish"
        best = self.best
        if best is None:
            return
        fit = best.get("fit")
        start = parametrize(best["expressions"]) if fit is None else (fit["template"], np.array(fit["theta"]))
        self.polisher = self._new_fitter(*start)
        self.polish_id = self.fits
        self.polish_steps = 0

    def polish_step(self) -> dict:
        """One ARS step on the best structure; every ``--validate-every`` steps the fit is validated."""
        a = self.args
        t0 = time.perf_counter()
        steps0 = self.fit_env_steps + self.validator.env_steps
        fitter = self.polisher
        stats = fitter.step(self._fit_score(self.polish_id, self.best["phases"]))
        self.polish_steps += 1
        validated, distance = 0, ""
        if self.polish_steps % a.validate_every == 0:
            policy = fitter.policy()
            held_out = self.validator.results([policy], [self.best["phases"]])[0]
            val_score = float(selection_score([held_out], a.objective)[0])
            self._offer(policy, self.best["phases"], self.best["pattern"], fitter, val_score, held_out)
            validated, distance = 1, held_out.distance
        best = self.best
        return {"iteration": self.iteration, "best_return": best["return"], "best_distance": best["distance"],
                "best_validation_return": best.get("validation_return", ""),
                "best_validation_distance": best.get("validation_distance", ""), "validated": validated,
                "best_score": best["score"], "best_validation_score": best.get("validation_score", ""),
                "batch_best_return": "", "batch_mean_return": "", "batch_mean_distance": "",
                "quantile_return": stats["best"], "entropy": "", "loss": "", "seconds": time.perf_counter() - t0,
                "env_steps": self.fit_env_steps + self.validator.env_steps - steps0, "cache_hits": 0,
                "phase_pattern": best["pattern"], "phase": "polish", "fitted": 1,
                "fit_validation_distance": distance}

    def _select(self, tokens: list, phases: list, names: list[str], S: np.ndarray, R: np.ndarray,
                D: np.ndarray) -> int:
        """Update the best policy from this batch (scores ``S``); returns how many were validated."""
        a = self.args
        order = [int(i) for i in np.argsort(-S, kind="stable")]
        if a.validate_episodes == 0:
            b = order[0]
            if self.best is None or S[b] > self.best["score"]:
                self._set_best(tokens[b], phases[b], names[b], S[b], R[b], D[b])
            return 0
        # a candidate is worth 1000-step episodes only if it is among the best seen on the training ones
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
        held_out = self.validator.results([tokens[i] for i in chosen], [phases[i] for i in chosen])
        VS = selection_score(held_out, a.objective)
        self.validated_train_scores.extend(float(S[i]) for i in chosen)
        k = int(np.argmax(VS))
        if self.best is None or VS[k] > self.best["validation_score"]:
            i = chosen[k]
            self._set_best(tokens[i], phases[i], names[i], S[i], R[i], D[i], VS[k], held_out[k])
        return len(chosen)

    def _set_best(self, tokens, phases, name, score, ret, dist, val_score=None, val: Result | None = None) -> None:
        self.best = {"score": float(score), "return": float(ret), "distance": float(dist), "expressions": tokens,
                     "phases": phases, "iteration": self.iteration, "pattern": name}
        if val is not None:
            self.best |= {"validation_score": float(val_score), "validation_return": float(val.ret),
                          "validation_distance": float(val.distance)}
        self.save_policy()

    # -- persistence ------------------------------------------------------------------------------
    def best_policy(self) -> Policy:
        a, best = self.args, self.best
        meta = {"method": a.method, "seed": a.seed, "iterations": self.iteration, "best_iteration": best["iteration"],
                "train_return": best["return"], "train_distance": best["distance"],
                "train_episode_steps": a.episode_steps, "phase_pattern": best["pattern"],
                "validation_return": best.get("validation_return"),
                "validation_distance": best.get("validation_distance"),
                "validation_episodes": a.validate_episodes, "objective": a.objective,
                "fitted": "fit" in best, "phase": self.phase, "wall_seconds": round(self.wall, 1),
                "time_to_walk_seconds": self.walked_at,
                "fspgen_version": __version__,
                "args": {k: v for k, v in vars(a).items() if k != "func" and isinstance(v, (int, float, str, bool))}}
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
                 "cache": pickle.dumps(self.evaluator.cache), "validation_cache": pickle.dumps(self.validator.cache),
                 "validated_train_scores": self.validated_train_scores, "args": vars(self.args) | {"func": None},
                 "fitted": sorted(self.fitted, key=repr), "fits": self.fits, "phase": self.phase, "wall": self.wall,
                 "walked_at": self.walked_at, "fit_env_steps": self.fit_env_steps,
                 "polisher": None if self.polisher is None else self.polisher.state(),
                 "polish_id": self.polish_id, "polish_steps": self.polish_steps}
        tmp = self.dir / "checkpoint.pt.tmp"
        torch.save(state, tmp)
        tmp.replace(self.dir / "checkpoint.pt")

    def load_checkpoint(self) -> None:
        path = self.dir / "checkpoint.pt"
        if not path.exists():
            raise FspgenError(f"--resume: no checkpoint.pt in {self.dir}")
        state = torch.load(path, weights_only=False)
        self.iteration, self.best = state["iteration"], state["best"]
        self.generator.load_state_dict(state["generator"])
        with torch.no_grad():
            self.phase_logits.copy_(state["phase_logits"])
        self.optim.load_state_dict(state["optim"])
        torch.set_rng_state(state["torch_rng"])
        self.torch_gen.set_state(state["sample_rng"])
        self.evaluator.cache = pickle.loads(state["cache"])
        self.validator.cache = pickle.loads(state["validation_cache"])
        self.validated_train_scores = list(state["validated_train_scores"])
        self.fitted = set(state["fitted"])
        self.fits, self.phase, self.wall = state["fits"], state["phase"], state["wall"]
        self.walked_at, self.fit_env_steps = state["walked_at"], state["fit_env_steps"]
        self.polisher = None if state["polisher"] is None else ARSFitter.from_state(state["polisher"])
        self.polish_id, self.polish_steps = state["polish_id"], state["polish_steps"]


def _write_metrics_row(path: Path, row: dict) -> None:
    new = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=METRICS)
        if new:
            w.writeheader()
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


RESUME_KEYS = ("method", "legs", "seed", "batch_size", "episodes", "phases", "period", "torque_cost", "constants",
               "max_len", "min_len", "hidden", "cell", "episode_steps", "validate_episodes", "validate_top",
               "input_prior", "objective", "fit", "fit_top", "fit_steps", "fit_directions", "fit_keep",
               "fit_step_size", "fit_noise", "fit_episodes", "validate_every")
"""What a resumed run keeps from its first start; other options keep theirs unless given on the command line."""


class _Stop(Exception):
    """SIGTERM, raised in the main loop so that it ends like Ctrl-C."""


def _on_sigterm(signum, frame):  # noqa: ARG001 (signal handler signature)
    raise _Stop


def _done(trainer: FSPTrainer, args: argparse.Namespace) -> str | None:
    """Why the run should stop now, or None."""
    best = trainer.best
    if args.target_distance is not None and best and best.get("validation_distance", -np.inf) >= args.target_distance:
        return f"held-out distance {best['validation_distance']:.2f} m reached --target-distance {args.target_distance:g}"
    if trainer.wall >= args.time_budget * 60:
        return f"time budget of {args.time_budget:g} min spent"
    if trainer.phase == "polish" and (trainer.polisher is None or
                                      (args.polish_steps and trainer.polish_steps >= args.polish_steps)):
        return "polish done"
    return None


def train(args: argparse.Namespace) -> int:
    out = Path(args.output)
    if args.resume:
        saved = out / "checkpoint.pt"
        if saved.exists():
            from ..cli import build_parser

            old = torch.load(saved, weights_only=False)["args"]
            defaults = vars(build_parser().parse_args(["train"]))
            for k, v in old.items():
                # the run's own settings always; budgets and stopping rules unless given again now
                if k in RESUME_KEYS or (k in defaults and k not in ("resume", "output", "func")
                                        and getattr(args, k) == defaults[k]):
                    setattr(args, k, v)
    elif (out / "checkpoint.pt").exists():
        raise FspgenError(f"{out} already holds a run; use --resume to continue it or pick another -o")
    out.mkdir(parents=True, exist_ok=True)
    trainer = FSPTrainer(args)
    if args.resume:
        trainer.load_checkpoint()
    trainer.evaluator.backend = trainer.validator.backend = make_backend(args.workers)
    (out / "config.json").write_text(json.dumps({k: v for k, v in vars(args).items() if k != "func"}, indent=2))
    walk = walk_distance(args.legs)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    bar = tqdm(initial=trainer.iteration, desc=f"{args.method} {args.legs} legs",
               unit="it", dynamic_ncols=True)
    search_end = args.time_budget * 60 * (1 - args.polish_fraction) if args.fit == "ars" else np.inf
    reason, in_step = None, False
    try:
        while (reason := _done(trainer, args)) is None:
            if trainer.phase == "search" and (trainer.iteration >= args.iterations or trainer.wall >= search_end):
                if args.fit == "none" or args.polish_fraction == 0:
                    reason = "search done"
                    break
                trainer.start_polish()
                continue
            in_step = True
            row = trainer.step() if trainer.phase == "search" else trainer.polish_step()
            in_step = False
            trainer.wall += row["seconds"]
            row["wall_seconds"] = trainer.wall
            held_out = row["best_validation_distance"]
            if trainer.walked_at is None and held_out != "" and held_out >= walk:
                trainer.walked_at = round(trainer.wall, 1)
            _write_metrics_row(out / "metrics.csv", row)
            if row["phase"] == "search":
                bar.update(1)
            bar.set_postfix(phase=row["phase"], held_out=f"{held_out:.1f}m" if held_out != "" else "-",
                            wall=f"{trainer.wall / 60:.1f}min", s_it=f"{row['seconds']:.1f}")
            if trainer.iteration % args.checkpoint_every == 0 or row["phase"] == "polish":
                trainer.save_checkpoint()
    except (KeyboardInterrupt, _Stop) as stop:
        bar.close()
        if not in_step:  # a half-done iteration is not saved: resuming redoes it exactly
            trainer.save_checkpoint()
        trainer.evaluator.backend.close()
        signal.signal(signal.SIGTERM, previous)
        what = "terminated" if isinstance(stop, _Stop) else "interrupted"
        print(f"{what} at iteration {trainer.iteration} ({trainer.phase}); best policy in {out / 'policy.json'}, "
              f"resume with: fspgen train --resume -o {out}")
        return 130
    bar.close()
    signal.signal(signal.SIGTERM, previous)
    trainer.save_checkpoint()
    trainer.evaluator.backend.close()
    best = trainer.best
    if best is None:
        raise FspgenError("no policy was evaluated; raise --time-budget or --iterations")
    held = (f"held-out {args.validate_episodes}×1000 steps: distance {best['validation_distance']:.2f} m, "
            f"return {best['validation_return']:.1f}" if "validation_return" in best else
            f"training episodes: distance {best['distance']:.2f} m")
    walked = (f"time-to-walk {trainer.walked_at / 60:.1f} min (held-out distance ≥ {walk} m, paper Table I)"
              if trainer.walked_at is not None else f"held-out distance never reached {walk} m (paper Table I)")
    print(f"stopped: {reason}; {trainer.wall / 60:.1f} min, {trainer.iteration} search iterations, "
          f"{trainer.polish_steps} polish steps")
    print(f"best: {held} -> {out / 'policy.json'}")
    print(walked)
    return 0
