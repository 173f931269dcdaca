"""FSP and FSP with Dim-X training (paper §III-C, eq. 8–9).

Each iteration samples a batch of multi-expression policies, evaluates them
jointly, keeps the top-ε quantile and takes one Adam step on

    L = -E_top[(R - R_ε) · log p(π)] - β · E_top[H]

With Dim-X the generator samples 2 expressions over the 20-value leg-centric
input whatever the leg count; phases are a fixed pattern/list, or, with
``--phases learn``, a categorical over the named patterns trained by the same
gradient. Without Dim-X it samples 2N expressions over the global observation.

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
from ..dimx import LEG_ACT_DIM, LEG_OBS_DIM, PATTERNS, phase_pattern
from ..envs import check_legs
from ..errors import FspgenError
from ..evaluator import EnvSpec, JointEvaluator, make_backend
from ..generator import GeneratorConfig, PolicyGenerator
from ..policy import Policy, obs_dim
from ..symbolic import Library

METRICS = ["iteration", "best_return", "best_distance", "batch_best_return", "batch_mean_return",
           "batch_mean_distance", "quantile_return", "entropy", "loss", "seconds", "env_steps", "cache_hits",
           "phase_pattern"]
LEARNABLE = list(PATTERNS)


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("FSP")
    g.add_argument("--iterations", type=int, default=40)
    g.add_argument("--batch-size", type=int, default=128)
    g.add_argument("--episodes", type=int, default=2, help="episodes per policy (N_E)")
    g.add_argument("--episode-steps", type=int, default=500, help="training episode length (eval uses 1000)")
    g.add_argument("--stall-steps", type=int, default=100, help="end a training episode after this many steps "
                   "without 0.1 m of progress (0: never)")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--epsilon", type=float, default=0.1, help="risk-seeking quantile")
    g.add_argument("--entropy-weight", type=float, default=0.01, help="beta")
    g.add_argument("--entropy-gamma", type=float, default=0.7, help="per-position entropy discount")
    g.add_argument("--lr", type=float, default=1e-3)
    g.add_argument("--hidden", type=int, default=32)
    g.add_argument("--cell", choices=("lstm", "gru"), default="lstm")
    g.add_argument("--min-len", type=int, default=4)
    g.add_argument("--max-len", type=int, default=30)
    g.add_argument("--soft-len", type=float, default=10.0)
    g.add_argument("--constants", default="0.1,1.0,5.0", help="comma-separated constant tokens")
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
    if not 0 < args.epsilon <= 1:
        raise FspgenError(f"--epsilon must be in (0, 1], got {args.epsilon}")
    if args.min_len > args.max_len:
        raise FspgenError(f"--min-len {args.min_len} exceeds --max-len {args.max_len}")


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
            hidden=args.hidden, cell=args.cell, min_len=args.min_len, max_len=args.max_len, soft_len=args.soft_len))
        self.phase_logits = torch.zeros(len(LEARNABLE), requires_grad=True)
        params = list(self.generator.parameters()) + ([self.phase_logits] if self.phases_mode == "learn" else [])
        self.optim = torch.optim.Adam(params, lr=args.lr)
        seeds = tuple(int(s) for s in np.random.SeedSequence(args.seed).generate_state(args.episodes) % (2 ** 31))
        self.evaluator = JointEvaluator(EnvSpec(args.legs, args.period, args.torque_cost), seeds,
                                        max_steps=args.episode_steps, stall_steps=args.stall_steps)
        self.iteration = 0
        self.best: dict | None = None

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
        steps0, hits0 = self.evaluator.env_steps, self.evaluator.cache_hits
        samples = self.generator.sample(a.batch_size, a.entropy_gamma, self.torch_gen)
        phases, ph_logp, ph_ent, ph_names = self._sample_phases(a.batch_size)
        R, D = self.evaluator.evaluate(samples.tokens, phases)
        r_eps = float(np.quantile(R, 1 - a.epsilon))
        keep = torch.from_numpy(R >= r_eps)
        adv = torch.from_numpy(R - r_eps).float()
        logp = samples.log_prob + ph_logp
        ent = samples.entropy + ph_ent
        loss = -(adv * logp)[keep].mean() - a.entropy_weight * ent[keep].mean()
        self.optim.zero_grad()
        loss.backward()
        self.optim.step()
        self.iteration += 1
        b = int(np.argmax(R))
        if self.best is None or R[b] > self.best["return"]:
            self.best = {"return": float(R[b]), "distance": float(D[b]), "expressions": samples.tokens[b],
                         "phases": phases[b], "iteration": self.iteration, "pattern": ph_names[b]}
            self.save_policy()
        return {"iteration": self.iteration, "best_return": self.best["return"], "best_distance": self.best["distance"],
                "batch_best_return": float(R[b]), "batch_mean_return": float(R.mean()),
                "batch_mean_distance": float(D.mean()), "quantile_return": r_eps,
                "entropy": float(samples.entropy.detach().mean()), "loss": float(loss.detach()),
                "seconds": time.perf_counter() - t0, "env_steps": self.evaluator.env_steps - steps0,
                "cache_hits": self.evaluator.cache_hits - hits0,
                "phase_pattern": max(set(ph_names), key=ph_names.count)}

    # -- persistence ------------------------------------------------------------------------------
    def best_policy(self) -> Policy:
        a, best = self.args, self.best
        meta = {"method": a.method, "seed": a.seed, "iterations": self.iteration, "best_iteration": best["iteration"],
                "train_return": best["return"], "train_distance": best["distance"],
                "train_episode_steps": a.episode_steps, "phase_pattern": best["pattern"],
                "fspgen_version": __version__,
                "args": {k: v for k, v in vars(a).items() if k != "func" and isinstance(v, (int, float, str, bool))}}
        return Policy(legs=a.legs, expressions=best["expressions"], dimx=self.dimx, phases=best["phases"],
                      period=a.period, torque_cost=a.torque_cost, meta=meta)

    def save_policy(self) -> None:
        self.best_policy().save(self.dir / "policy.json")

    def save_checkpoint(self) -> None:
        state = {"iteration": self.iteration, "best": self.best, "generator": self.generator.state_dict(),
                 "phase_logits": self.phase_logits.detach().clone(), "optim": self.optim.state_dict(),
                 "torch_rng": torch.get_rng_state(), "sample_rng": self.torch_gen.get_state(),
                 "cache": pickle.dumps(self.evaluator.cache), "args": vars(self.args) | {"func": None}}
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
                      "constants", "max_len", "min_len", "hidden", "cell", "episode_steps"):
                setattr(args, k, old[k])
    elif (out / "checkpoint.pt").exists():
        raise FspgenError(f"{out} already holds a run; use --resume to continue it or pick another -o")
    out.mkdir(parents=True, exist_ok=True)
    trainer = FSPTrainer(args)
    if args.resume:
        trainer.load_checkpoint()
    trainer.evaluator.backend = make_backend(args.workers)
    (out / "config.json").write_text(json.dumps({k: v for k, v in vars(args).items() if k != "func"}, indent=2))
    bar = tqdm(total=args.iterations, initial=trainer.iteration, desc=f"{args.method} {args.legs} legs",
               unit="it", dynamic_ncols=True)
    try:
        while trainer.iteration < args.iterations:
            row = trainer.step()
            _write_metrics_row(out / "metrics.csv", row)
            bar.update(1)
            bar.set_postfix(best=f"{row['best_return']:.1f}", dist=f"{row['best_distance']:.1f}m",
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
    print(f"best: return {best['return']:.1f}, distance {best['distance']:.2f} m "
          f"(training episodes of {args.episode_steps} steps) -> {out / 'policy.json'}")
    return 0
