"""What the phases of an FSP run share: its settings, the held-out judge, the best so far, and ARS fits.

Search, polish and audit are separate objects (``search.py``, ``polish.py``, ``audit.py``), each with its
own state; this ``RunContext`` is the part they all read and write. ``keep_best`` is the one door to the
best policy: a phase proposes, the context records it and writes policy.json through ``on_best``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ...dimx import PATTERNS, phase_pattern
from ...errors import FspgenError
from ...policy import Policy
from ...spec import LEG_ACT_DIM, MAX_EPISODE_STEPS, act_dim, obs_dim
from ...symbolic import Library
from ...symbolic.tokens import parse_input
from ..evaluator import EnvSpec, InlineBackend, JointEvaluator, Result, cache_from_json, cache_to_json
from ..fitting import ARSConfig, ARSFitter, RunningMoments
from ..objectives import objective
from ..selection import HeldOut
from ..streams import Stream
from .base_law import BaseLaw
from .config import FSPConfig
from .records import Best, HeldOutRecord


def phases_arg(text: str, legs: int) -> str | list[float]:
    """``--phases``: a pattern name, ``learn``, or the radians given (checked)."""
    if text in PATTERNS or text == "learn":
        return text
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise FspgenError(f"--phases: {text!r} is neither a pattern ({', '.join(PATTERNS)}), 'learn', "
                          "nor a list of numbers") from None
    return phase_pattern(values, legs).tolist()


class ContextIteration:
    """For a trainer over a ``RunContext``: the run loop's iteration count is the context's (the search's)."""

    @property
    def iteration(self) -> int:
        return self.ctx.iteration if hasattr(self, "ctx") else 0

    @iteration.setter
    def iteration(self, value: int) -> None:
        if hasattr(self, "ctx"):  # the base class sets 0 before the context exists
            self.ctx.iteration = value


class RunContext:
    """One FSP (or DSP) run's shared state."""

    def __init__(self, config: FSPConfig, on_best: Callable[[], None]) -> None:
        cfg = self.config = config
        self.dimx = config.dimx
        self.phases_mode = phases_arg(cfg.phases, cfg.legs) if self.dimx else None
        self.spec = EnvSpec(cfg.legs, cfg.period, cfg.torque_cost, cfg.side)
        self.n_inputs = self.spec.leg_inputs if self.dimx else obs_dim(cfg.legs)
        self.n_outputs = LEG_ACT_DIM if self.dimx else act_dim(cfg.legs)
        self.library = Library(n_inputs=self.n_inputs, operators=cfg.operator_set(),
                               constants=cfg.constant_set())
        self.feedback_inputs = cfg.feedback_inputs_of(self.n_inputs)
        for tok in self.feedback_inputs:
            if parse_input(tok) >= self.n_inputs:
                raise FspgenError(f"--polish-feedback: {tok} is no input here (the policy reads "
                                  f"s0…s{self.n_inputs - 1})")
        self.held_out = HeldOut(self.spec, cfg.seed, cfg.validate_episodes, cfg.confirm_episodes, cfg.stall_steps,
                                cfg.objective)  # the search's fall cost; the polish's from its start on
        self.ars = ARSConfig(cfg.fit_directions, cfg.fit_keep, cfg.fit_step_size, cfg.fit_noise)
        self.best: Best | None = None
        self.iteration = 0       # search iterations so far (what a best's ``iteration`` names)
        self.fits = 0            # ARS fits started: each names its own seed streams
        self.fit_env_steps = 0
        self.backend = InlineBackend()  # the run's evaluator backend, from its start on
        self._on_best = on_best
        self.base = self._read_base() if cfg.base and not cfg.resume else None  # resumed: from the checkpoint

    def adopt_base_stage(self, path: str) -> None:
        """The law ``--base-steps`` trained (``base_law.train_base_law``) as the run's base."""
        self.base = self._read_base(path)

    def _read_base(self, path: str = "") -> BaseLaw:
        """``--base``'s law (or the base stage's at ``path``), checked: the run's phases and the polish's feedback
        inputs are the law's."""
        cfg, where = self.config, f"--base {path or self.config.base}"
        policy = cfg.base_policy(path)
        if self.dimx:  # the phases are fixed: never "learn" with --base (config.check)
            mine = self.run_phases()
            if policy.phases is None or not np.allclose(policy.phases, mine):
                raise FspgenError(f"{where}: its phases ({policy.phases}) are not the run's ({mine}; --phases)")
        base = BaseLaw.read(policy.expressions, self.n_inputs, where, cfg.base_scale)
        base.check_inputs(self.feedback_inputs, where)
        return base

    def run_phases(self) -> list[float] | None:
        """The phases every policy of the run has, when they are fixed (None without Dim-X or with learn)."""
        mode = self.phases_mode
        if not self.dimx or mode == "learn":
            return None
        return mode if isinstance(mode, list) else phase_pattern(mode, self.config.legs).tolist()

    def policy(self, expressions, phases, meta: dict | None = None) -> Policy:
        """A candidate of this run (its expressions, its phases) as a policy of the run's walker."""
        c = self.config
        return Policy(legs=c.legs, expressions=expressions, dimx=self.dimx, phases=phases, period=c.period,
                      torque_cost=c.torque_cost, meta=meta or {})

    def policies(self, samples: list) -> list:
        """The policies a batch of sampled expressions stands for: each sample on top of ``--base``'s law."""
        return samples if self.base is None else [self.base.wrap(s) for s in samples]

    # -- the best ---------------------------------------------------------------------------------
    def bar(self) -> float:
        return self.best.bar() if self.best is not None else -np.inf

    def keep_best(self, expressions, phases, pattern: str, score: float, ret: float, distance: float,
                  held_out: HeldOutRecord | None = None, iteration: int | None = None, fit: dict | None = None) -> None:
        """Make this the best policy (and write policy.json)."""
        self.best = Best(expressions, phases, pattern, float(score), float(ret), float(distance),
                         self.iteration if iteration is None else iteration, held_out, fit)
        self._on_best()

    def record(self, val_score: float, result: Result, episodes: int | None = None) -> HeldOutRecord:
        """A held-out record; by default over every episode a best is judged on (screen and confirmation)."""
        return HeldOutRecord.of(val_score, result, episodes or self.held_out.episodes + self.held_out.confirm)

    def offer(self, policy, phases, pattern: str, fitter: ARSFitter, val_score: float, held_out: Result) -> None:
        """Make a fitted policy the best if its held-out score beats the best so far."""
        if self.best is None or val_score > self.bar():
            self.keep_best(policy, phases, pattern, val_score, held_out.ret, held_out.distance,
                           self.record(val_score, held_out),
                           fit={"template": fitter.template, "theta": fitter.numbers().tolist()})

    # -- ARS fits ---------------------------------------------------------------------------------
    def new_fitter(self, template, theta: np.ndarray) -> ARSFitter:
        """An ARS fitter with the next fit number and its own seed stream."""
        self.fits += 1
        seed = int(np.random.SeedSequence([self.config.seed, int(Stream.ARS_NOISE), self.fits]).generate_state(1)[0])
        return ARSFitter(template, theta, self.ars, seed=seed)

    def fit_score(self, fit_id: int, phases: list[float] | None, moments: RunningMoments | None = None) -> Callable:
        """The ARS scorer of one fit: every step runs all candidates on the same fresh terrain seeds;
        ``moments`` (if given) takes in the inputs of every rollout."""
        a = self.config

        def score(policies: list[list[list[str]]], step: int) -> np.ndarray:
            seq = np.random.SeedSequence([a.seed, int(Stream.ARS_TERRAIN), fit_id, step])
            seeds = tuple(int(x) for x in seq.generate_state(a.fit_episodes) % (2 ** 31))
            kind = a.fit_objective or a.objective
            ev = JointEvaluator(self.spec, seeds, max_steps=MAX_EPISODE_STEPS, stall_steps=a.stall_steps,
                                backend=self.backend, moments=moments is not None or kind == "steady")
            results = ev.results(policies, [phases] * len(policies))
            if moments is not None:  # the step's candidates were all built with the moments from before it
                for r in results:
                    moments.add(r.moments)
            self.fit_env_steps += ev.env_steps
            return objective(results, kind)

        return score

    def env_steps(self) -> int:
        """Held-out and fit steps so far (the search adds its training rollouts)."""
        return self.held_out.env_steps + self.fit_env_steps

    def state(self) -> dict:
        return {"best": None if self.best is None else self.best.state(), "iteration": self.iteration,
                "base": None if self.base is None else self.base.state(),
                "fits": self.fits, "fit_env_steps": self.fit_env_steps, "confirmed": self.held_out.confirmed,
                "validation_cache": cache_to_json(self.held_out.screen.cache),
                "confirm_cache": cache_to_json(self.held_out.confirmer.cache)}

    def restore(self, state: dict, polishing: bool) -> None:
        self.best = Best.from_state(state["best"])
        if state.get("base") is not None:  # the law the run began on, whatever the file holds now
            self.base = BaseLaw.from_state(state["base"])
        self.iteration, self.fits, self.fit_env_steps = state["iteration"], state["fits"], state["fit_env_steps"]
        if polishing:  # the polish's judgement (the best was re-scored when the polish began)
            self.held_out.reconfigure(self.config.polish_confirm_episodes, self.config.fall_cost,
                                      self.config.polish_objective)
        self.held_out.screen.cache = cache_from_json(state["validation_cache"])
        self.held_out.confirmer.cache = cache_from_json(state["confirm_cache"])
        self.held_out.confirmed = int(state["confirmed"])
