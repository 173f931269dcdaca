"""ARS on a linear law per joint: ``a_j = clip(b_j + sum_k w_jk * s_k)``.

The law is a token list from the start (``law.linear_law``), and ``fitting.ARSFitter`` tunes its numbers
on fresh terrain seeds, as the FSP polish does. It starts at zero, or with ``--start-from`` at a law trained
before (a Dim-X law un-shared into the global class: the legs can then differ).

``--ars-variant v2-t`` (the default) is Mania et al.'s V2-t: ARS searches the weights of
``W (s - mu) / sigma``, with ``mu``, ``sigma`` the running mean and spread of every input over all
training rollouts so far (``fitting.RunningMoments``); each candidate it scores, and every law it
writes to policy.json, has the normalisation folded into its numbers (``w / sigma``,
``b - w mu / sigma``), so the exporters see an ordinary linear law. ``v1-t`` searches the raw
weights. The best law by held-out score is policy.json; the checkpoint is JSON (no pickles).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ... import __version__
from ...dimx import PATTERNS, phase_pattern
from ...errors import FspgenError
from ...reading import load_json_file
from ...policy import Policy
from ...writing import replace_atomically
from ...spec import LEG_ACT_DIM, MAX_EPISODE_STEPS, act_dim, obs_dim
from ..base import Trainer
from ..backends import make_backend
from ..evaluator import EnvSpec, JointEvaluator, measure_moments
from ..fitting import ARSConfig, ARSFitter, RunningMoments, instantiate
from ..objectives import objective
from ..options import read_start_policy
from ..selection import HeldOut, held_out_seeds
from ..streams import Stream
from .config import LinearConfig
from .law import coefficients, law_template, strongest_terms

METRICS = ["iteration", "ars_mean", "ars_best", "best_validation_return", "best_validation_distance",
           "best_validation_score", "validated", "seconds", "env_steps", "wall_seconds"]
SELECTION = "walk"
"""The held-out selection is that of ``--objective walk``: distance, a fall costing 50 m."""


def _phases(text: str, legs: int) -> list[float]:
    if text in PATTERNS:
        return phase_pattern(text, legs).tolist()
    try:
        return phase_pattern([float(v) for v in text.split(",")], legs).tolist()
    except ValueError:
        raise FspgenError(f"--phases: {text!r} is neither a pattern ({', '.join(PATTERNS)}) nor a list of "
                          "numbers") from None


MAX_CHECKPOINT_BYTES = 16 << 20
"""A linear run's checkpoint.json: a few laws of a few thousand weights (a 128-leg global law: ~1 MB)."""


class LinearTrainer(Trainer):
    """One linear-ARS run in one run directory."""

    metrics = METRICS
    checkpoint_name = "checkpoint.json"

    def __init__(self, config: LinearConfig) -> None:
        super().__init__(config)
        c = self.config
        self.phases = _phases(c.phases, c.legs) if c.dimx else None
        n_in = EnvSpec(c.legs, side=c.side).leg_inputs if c.dimx else obs_dim(c.legs)
        n_out = LEG_ACT_DIM if c.dimx else act_dim(c.legs)
        self.terms: list[list[int]] = [list(range(n_in))] * n_out  # the inputs each joint's law reads
        template, theta, self.laws = law_template(self.terms)
        self.fitter = self._fitter(template, theta)
        self.shape = (n_out, 1 + n_in)  # the whole law's numbers: per joint the bias, then a weight per input
        self.moments = RunningMoments(n_in)
        self._use_moments()
        self.start_law: np.ndarray | None = None  # --start-from's numbers, until the first step takes them
        if c.start_from and not c.resume:  # a resumed run's fitter holds the law (and it may have moved)
            policy = read_start_policy(c.start_from, c.legs, c.dimx, c.period, side=c.side)
            law = coefficients(policy.expressions, n_in, f"--start-from {c.start_from}")
            if law.shape != self.shape:
                raise FspgenError(f"--start-from {c.start_from}: {law.shape[0]} expressions, this run's law has "
                                  f"{n_out}")
            self.start_law = law.ravel()  # the bias, then the weights, per joint: linear_law's slot order
            if c.dimx:
                self.phases = [float(p) for p in policy.phases]
        self.spec = EnvSpec(c.legs, c.period, c.torque_cost, c.side)
        self.held_out = HeldOut(self.spec, c.seed, c.validate_episodes, c.confirm_episodes, c.stall_steps, SELECTION)
        self.backend = None
        self.best: dict | None = None
        self.env_steps = 0

    def _fitter(self, template, theta: np.ndarray) -> ARSFitter:
        c = self.config
        return ARSFitter(template, theta, ARSConfig(c.ars_directions, c.ars_keep, c.ars_step_size, c.ars_noise),
                         seed=c.seed)

    def _use_moments(self) -> None:
        if self.config.ars_variant == "v2-t":
            self.fitter.decode = self._fold

    def _fold(self, theta: np.ndarray) -> np.ndarray:
        """Normalised-input parameters -> the raw law's: ``w / sigma`` and ``b - sum(w mu / sigma)``."""
        mean, std = self.moments.mean_std()
        for law in self.laws:
            theta = law.fold(theta, mean, std)
        return theta

    # -- the run loop's hooks ---------------------------------------------------------------------
    def start(self) -> None:
        self.backend = self.held_out.backend = make_backend(self.config.workers, self.config.backend, self.config.address or None)

    def close(self) -> None:
        if self.backend is not None:
            self.backend.close()

    def _take_start_law(self) -> None:
        """Put ``--start-from``'s law into the fitter. Under V2-t ARS searches normalised weights, so the law is
        first driven on one step's worth of episodes to measure its inputs, and unfolded with those moments: the
        first candidates are the given law plus noise, not a law that reads its inputs in other units. Every
        number then moves in the units a zero-started run's do (1: one normalised input)."""
        c, numbers = self.config, self.start_law
        self.start_law = None
        if c.ars_variant == "v2-t":
            n = 2 * c.ars_directions * c.ars_episodes
            law = instantiate(self.fitter.template, numbers)
            self.env_steps += measure_moments(self.spec, held_out_seeds(c.seed, Stream.START, n), law, self.phases,
                                              self.moments, self.backend, c.stall_steps)
            mean, std = self.moments.mean_std()
            for law in self.laws:
                numbers = law.unfold(numbers, mean, std)
        if c.max_terms is not None:
            self._prune(np.asarray(numbers).reshape(self.shape))
        else:
            self.fitter.theta = np.asarray(numbers, dtype=np.float64)
        self.fitter.scale = np.ones_like(self.fitter.theta)

    def _prune(self, rows: np.ndarray) -> None:
        """``--max-terms K``: each joint's law keeps the K inputs with the largest weights on normalised inputs, and
        ARS goes on with those alone. A dropped term's normalised input has mean 0, so the bias stays as it is."""
        self.terms = strongest_terms(rows[:, 1:], self.config.max_terms)
        template, _, self.laws = law_template(self.terms)
        numbers = np.concatenate([np.r_[row[0], row[1:][ks]] for row, ks in zip(rows, self.terms)])
        self.fitter = self._fitter(template, numbers)
        self._use_moments()

    def _score(self, policies: list, step: int) -> np.ndarray:
        c = self.config
        seeds = tuple(int(x) for x in np.random.SeedSequence([c.seed, int(Stream.ARS_TERRAIN), step]).generate_state(c.ars_episodes)
                      % (2 ** 31))
        ev = JointEvaluator(self.spec, seeds, max_steps=MAX_EPISODE_STEPS, stall_steps=c.stall_steps,
                            backend=self.backend, moments=c.ars_variant == "v2-t")
        results = ev.results(policies, [self.phases] * len(policies))
        for r in results:  # the step's candidates were all built with the moments from before it
            self.moments.add(r.moments)
        self.env_steps += ev.env_steps
        return objective(results, c.ars_objective)

    def iterate(self) -> dict:
        c = self.config
        t0 = time.perf_counter()
        steps0 = self.env_steps + self.held_out.env_steps
        if self.start_law is not None:
            self._take_start_law()
        stats = self.fitter.step(self._score)
        self.iteration += 1
        validated = 0
        if self.iteration % c.validate_every == 0 or self.best is None:
            policy = self.fitter.policy()
            bar = self.best["validation_score"] if self.best else -np.inf
            score, held, _ = self.held_out.judge_one(policy, self.phases, bar)
            validated = 1
            if self.best is None or score > self.best["validation_score"]:
                self.best = {"expressions": policy, "validation_score": score, "validation_return": held.ret,
                             "validation_distance": held.distance, "validation_falls": float(held.falls),
                             "validation_episodes": self.held_out.episodes + self.held_out.confirm,
                             "iteration": self.iteration}
                self.save_policy()
        best = self.best
        return {"iteration": self.iteration, "ars_mean": stats["mean"], "ars_best": stats["best"],
                "best_validation_return": best["validation_return"],
                "best_validation_distance": best["validation_distance"],
                "best_validation_score": best["validation_score"], "validated": validated,
                "seconds": time.perf_counter() - t0, "env_steps": self.env_steps + self.held_out.env_steps - steps0}

    def done(self) -> str | None:
        return "ARS steps done" if self.iteration >= self.config.ars_steps else None

    def progress(self) -> str:
        return f"{self.iteration} of {self.config.ars_steps} ARS steps"

    def summary(self) -> list[str]:
        b = self.best
        if b is None:
            raise FspgenError("no policy was evaluated; raise --ars-steps or --time-budget")
        return [f"{self.iteration} ARS steps",
                f"best: held-out {b.get('validation_episodes', self.config.validate_episodes)}×{MAX_EPISODE_STEPS} "
                f"steps: distance "
                f"{b['validation_distance']:.2f} m, return {b['validation_return']:.1f} -> {self.dir / 'policy.json'}"]

    # -- persistence ------------------------------------------------------------------------------
    def best_policy(self) -> Policy:
        c, b = self.config, self.best
        meta = {"method": c.method, "seed": c.seed, "iterations": self.iteration, "best_iteration": b["iteration"],
                "validation_return": b["validation_return"], "validation_distance": b["validation_distance"],
                "validation_falls": b.get("validation_falls"),
                "validation_episodes": b.get("validation_episodes", c.validate_episodes), "objective": c.ars_objective,
                "tokens": [len(e) for e in b["expressions"]], **self.work_meta(), "timing": self.timing_meta(),
                "fspgen_version": __version__,
                "args": c.settings()}
        return Policy(legs=c.legs, expressions=b["expressions"], dimx=c.dimx, phases=self.phases, period=c.period,
                      torque_cost=c.torque_cost, meta=meta)

    def save_policy(self) -> None:
        self.best_policy().save(self.dir / "policy.json")

    def save_checkpoint(self) -> None:
        if self.best is not None:
            self.save_policy()
        state = {"format": "fspgen-linear-checkpoint", "config": asdict(self.config), "iteration": self.iteration,
                 "best": self.best, "fitter": self.fitter.state(), "moments": self.moments.state(),
                 "phases": self.phases, "terms": self.terms if self.config.max_terms else None, "run": self.run_state(),
                 "env_steps": self.env_steps}
        replace_atomically(self.dir / self.checkpoint_name, json.dumps(state))

    @classmethod
    def read_checkpoint(cls, path: Path) -> dict:
        if not path.exists():
            raise FspgenError(f"--resume: no {cls.checkpoint_name} in {path.parent}")
        try:
            state = load_json_file(path, MAX_CHECKPOINT_BYTES, cls.checkpoint_name)
        except FspgenError as err:
            raise FspgenError(f"not a readable fspgen checkpoint: {err}") from None
        if not isinstance(state, dict) or state.get("format") != "fspgen-linear-checkpoint":
            raise FspgenError(f"{path}: not an fspgen linear checkpoint")
        return state

    def load_checkpoint(self) -> None:
        path = self.dir / self.checkpoint_name
        state = self.read_checkpoint(path)
        try:
            self.iteration, self.best, self.env_steps = int(state["iteration"]), state["best"], int(state["env_steps"])
            self.start_law = None  # the checkpoint's fitter holds it, moved on
            self.restore_run_state(state["run"])
            self.fitter = ARSFitter.from_state(state["fitter"])
            if "moments" in state:  # a V1 checkpoint of an earlier version has none
                self.moments = RunningMoments.from_state(state["moments"])
            if state.get("terms") is not None:  # --max-terms: the inputs each joint's law kept (else: all)
                self.terms = [[int(k) for k in ks] for ks in state["terms"]]
                self.laws = law_template(self.terms)[2]
            if "phases" in state:  # --start-from's phases, when they were its policy's (earlier checkpoints: none)
                self.phases = None if state["phases"] is None else [float(p) for p in state["phases"]]
            self._use_moments()
        except (KeyError, TypeError, ValueError) as err:
            raise FspgenError(f"{path}: damaged checkpoint ({type(err).__name__})") from None
