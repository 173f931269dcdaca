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

The run directory holds metrics.csv (one row per iteration), policy.json (best
so far, rewritten whenever it improves), and checkpoint.pt (everything needed to
resume exactly: generator, optimiser, RNG states, evaluation cache, best).
"""

from __future__ import annotations

import argparse
import csv
import json
import pickle
import time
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
from ..symbolic import Library

METRICS = ["iteration", "best_return", "best_distance", "best_validation_return", "best_validation_distance",
           "validated", "best_score", "best_validation_score", "batch_best_return", "batch_mean_return",
           "batch_mean_distance", "quantile_return", "entropy", "loss", "seconds", "env_steps", "cache_hits",
           "phase_pattern"]
LEARNABLE = list(PATTERNS)
OBJECTIVES = ("return", "progress", "distance")


def objective(results: list[Result], kind: str) -> np.ndarray:
    """Per-policy score the trainer maximises (see --objective)."""
    if kind == "distance":
        return np.array([r.distance for r in results])
    if kind == "progress":
        return np.array([r.ret - FALL_REWARD * r.falls for r in results])
    return np.array([r.ret for r in results])


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("FSP")
    g.add_argument("--iterations", type=int, default=60)
    g.add_argument("--batch-size", type=int, default=128)
    g.add_argument("--episodes", type=int, default=2, help="episodes per policy (N_E)")
    g.add_argument("--episode-steps", type=int, default=500, help="training episode length (eval uses 1000)")
    g.add_argument("--stall-steps", type=int, default=100, help="end a training episode after this many steps "
                   "without 0.1 m of progress (0: never)")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--objective", choices=OBJECTIVES, default="return",
                   help="what the gradient and the selection maximise: the env's return (the paper), "
                   "progress (the return without the fall penalty; a fall still ends the episode), or distance")
    g.add_argument("--validate-episodes", type=int, default=4, help="held-out 1000-step episodes that pick the "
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
    g.add_argument("--workers", type=int, default=0, help="evaluator processes (0: one per core)")
    g.add_argument("--checkpoint-every", type=int, default=5)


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
        self.iteration = 0
        self.best: dict | None = None
        self.validated_train_scores: list[float] = []  # training scores of every validated candidate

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
        steps0, hits0 = self.evaluator.env_steps + self.validator.env_steps, self.evaluator.cache_hits
        samples = self.generator.sample(a.batch_size, a.entropy_gamma, self.torch_gen)
        phases, ph_logp, ph_ent, ph_names = self._sample_phases(a.batch_size)
        results = self.evaluator.results(samples.tokens, phases)
        R, D = np.array([r.ret for r in results]), np.array([r.distance for r in results])
        S = objective(results, a.objective)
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
        validated = self._select(samples.tokens, phases, ph_names, S, R, D)
        best = self.best
        return {"iteration": self.iteration, "best_return": best["return"], "best_distance": best["distance"],
                "best_validation_return": best.get("validation_return", ""),
                "best_validation_distance": best.get("validation_distance", ""), "validated": validated,
                "batch_best_return": float(R[b]), "best_score": best["score"],
                "best_validation_score": best.get("validation_score", ""), "batch_mean_return": float(R.mean()),
                "batch_mean_distance": float(D.mean()), "quantile_return": r_eps,
                "entropy": float(samples.entropy.detach().mean()), "loss": float(loss.detach()),
                "seconds": time.perf_counter() - t0,
                "env_steps": self.evaluator.env_steps + self.validator.env_steps - steps0,
                "cache_hits": self.evaluator.cache_hits - hits0,
                "phase_pattern": max(set(ph_names), key=ph_names.count)}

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
        VS = objective(held_out, a.objective)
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
                 "validated_train_scores": self.validated_train_scores, "args": vars(self.args) | {"func": None}}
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


def _write_metrics_row(path: Path, row: dict) -> None:
    new = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=METRICS)
        if new:
            w.writeheader()
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


def train(args: argparse.Namespace) -> int:
    out = Path(args.output)
    if args.resume:
        saved = out / "checkpoint.pt"
        if saved.exists():
            old = torch.load(saved, weights_only=False)["args"]
            for k in ("method", "legs", "seed", "batch_size", "episodes", "phases", "period", "torque_cost",
                      "constants", "max_len", "min_len", "hidden", "cell", "episode_steps", "validate_episodes",
                      "validate_top", "input_prior", "objective"):
                setattr(args, k, old[k])
    elif (out / "checkpoint.pt").exists():
        raise FspgenError(f"{out} already holds a run; use --resume to continue it or pick another -o")
    out.mkdir(parents=True, exist_ok=True)
    trainer = FSPTrainer(args)
    if args.resume:
        trainer.load_checkpoint()
    trainer.evaluator.backend = trainer.validator.backend = make_backend(args.workers)
    (out / "config.json").write_text(json.dumps({k: v for k, v in vars(args).items() if k != "func"}, indent=2))
    bar = tqdm(total=args.iterations, initial=trainer.iteration, desc=f"{args.method} {args.legs} legs",
               unit="it", dynamic_ncols=True)
    try:
        while trainer.iteration < args.iterations:
            row = trainer.step()
            _write_metrics_row(out / "metrics.csv", row)
            bar.update(1)
            held_out = row["best_validation_distance"]
            bar.set_postfix(best=f"{row['best_return']:.1f}", dist=f"{row['best_distance']:.1f}m",
                            held_out=f"{held_out:.1f}m" if held_out != "" else "-",
                            mean=f"{row['batch_mean_return']:.1f}", s_it=f"{row['seconds']:.1f}")
            if trainer.iteration % args.checkpoint_every == 0:
                trainer.save_checkpoint()
    except KeyboardInterrupt:
        bar.close()
        trainer.save_checkpoint()
        trainer.evaluator.backend.close()
        print(f"interrupted at iteration {trainer.iteration}; best policy in {out / 'policy.json'}, "
              f"resume with: fspgen train --resume -o {out} --iterations {args.iterations}")
        return 130
    bar.close()
    trainer.save_checkpoint()
    trainer.evaluator.backend.close()
    best = trainer.best
    held_out = (f"; held-out {args.validate_episodes}×1000 steps: return {best['validation_return']:.1f}, "
                f"distance {best['validation_distance']:.2f} m" if "validation_return" in best else "")
    print(f"best: return {best['return']:.1f}, distance {best['distance']:.2f} m "
          f"(training episodes of {args.episode_steps} steps){held_out} -> {out / 'policy.json'}")
    return 0
