"""FSP's settings (paper §III-C) and the constant-fitting polish, as a typed config."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...errors import FspgenError, shown
from ...policy import Policy
from ..budgets import LegBudget, for_legs
from ...symbolic.tokens import OPERATORS, parse_constant, parse_input
from ..config import TrainConfig, at_least, option
from ..linear.config import LinearConfig
from ..options import HeldOutConfig, WalkerConfig, read_start_policy
from ..objectives import AUDIT_EPISODES, AUDIT_FINALISTS, FIT_OBJECTIVES, OBJECTIVES, POLISH_CONFIRM_EPISODES, SELECTION_FALL_COST_M


FSP_BUDGETS: dict[int, LegBudget] = {
    2: LegBudget(91, 160, 64), 4: LegBudget(65, 110, 64), 8: LegBudget(50, 108, 64), 16: LegBudget(22, 60, 60),
    32: LegBudget(7, 35, 36), 64: LegBudget(3, 18, 18), 128: LegBudget(3, 9, 9)}
"""FSP's default work per leg count: search iterations, polish steps, audit episodes per finalist. Counted in
work so that a run finds the same policy on any machine. The numbers are what the former wall-clock defaults
did on a 2-core x86-64 VM, one worker per run and two runs side by side: 10 search minutes (the 2-leg zoo
entry's 91 iterations, the 4-128-leg grid's 58-77, 28-34, 22, 7, 3, 3), a 20-minute 2-leg polish (160 steps)
and 10-minute polishes elsewhere (steps from each leg count's measured steps per second), an audit that is
about a tenth of the run. With one worker per core a default run takes about half as long. 8 legs is the
exception: 30 iterations and 65 steps were 0.7 of the linear baseline's work there (2.7-2.8M environment steps
against 3.6-4.0M), and the search found its better structures after iteration 30; 50 and 108 are the baseline's
work and walk 86.26 / 90.67 / 92.40 m on seeds 0-2 where 30 and 65 walked 85.62 / 49.15 / 8.31
(docs/experiment-fsp-dimx-8-legs-50-iterations-2026-12-24/). FSP without Dim-X reads the same table."""


TWO_LEG_RECIPE: dict[str, Any] = {"side": True, "base_steps": 350, "polish_objective": "course", "fit_objective": "course"}
"""FSP w/ Dim-X's defaults at 2 legs, where the walker is BipedalWalker-v3 and its score is the currency: each leg
its side (one shared law holds the two legs differently), a linear base law first (the linear-dimx baseline's
350 ARS steps: the search then adds expressions to a walking law instead of finding a gait from nothing), and a
polish that fits and picks by the return on the benchmark's course (``objectives.course_return``: the torque per
metre, not the pace of a 1000-step episode). Every field is still a flag (``--no-side``, ``--base-steps 0``, ...);
a run given its own start (``--base``, ``--start-from``), ``--fit-top``, ``--fit none``, learned phases or
``--max-tokens`` trains no base.
Measured: docs/benchmark-recipe-2026-12-18.md."""

FOUR_LEG_RECIPE: dict[str, Any] = {"side": True, "base_steps": 100}
"""FSP w/ Dim-X's defaults at 4 legs: the 2-leg order, at the linear baseline's work. A shared law with each leg's
side (the alternating clock's two groups) first, 100 of linear ARS's steps; a short search on top of it
(``LAW_FIRST_BUDGETS``); the polish goes on with the law's own ARS (``BASE_POLISH``) and FSP's judge (a fall costs
200 m). From nothing the 4-leg search spent 40 % of the work on structures walking 8-21 m and its polish ended at
21-31 m; on its law the search adds 8 m in 10 iterations (seeds 0 and 2; nothing on seed 1) and the polish climbs
from there. Measured (``fspgen eval --episodes 100``, seeds 0-2 against the search from nothing, and ``linear-dimx``'s
180 steps): 27.08 m / 4 falls, 67.91 / 0, 64.99 / 4 (from nothing 24.96 / 0, 20.99 / 0, 31.38 / 3; the law 71.07 / 22,
71.43 / 11, 50.81 / 3) in 2.64-3.89M environment steps against the law's 3.55-4.14M; seed 3 51.85 m with 9 falls (the
law 52.64 / 1): the gaits' falls sit near 5 in 100. docs/fsp-four-leg-recipe-2026-12-25.md."""

LAW_FIRST_BUDGETS: dict[int, LegBudget] = {4: LegBudget(10, 35, 64)}
"""The work after the base law where a run trains its own (``--base-steps``) and a recipe has a budget for it:
search iterations, polish steps (the law's 16 directions each), audit episodes. The search on a walking law runs
its candidates' full episodes, so an iteration costs about twice one from nothing (54k environment steps against
27k at 4 legs). Elsewhere ``FSP_BUDGETS`` holds (at 2 legs too: its recipe spends more than the baseline's work
there, TWO_LEG_RECIPE)."""

DIMX_RECIPE: dict[str, Any] = {"objective": "return30", "polish_objective": "walk"}
"""FSP w/ Dim-X's defaults from 8 to 16 legs: a search by the env's return with a fall costing 30 (as the linear
baseline's ARS has it), which scores progress every step and charges a tilted hull, where ``walk`` counts the
distance at the end; the polish still picks by distance with a fall costing ``--fall-cost``. The search ends on
farther gaits and the polish goes on from them. Measured (the default budget, ``fspgen eval --episodes 100``):
8 legs 69.83 -> 85.62 m (seed 0), 16 legs 52.13 -> 101.97 m (seed 1) and 98.75 -> 93.91 m (seed 0), no fall in any.
At 4 legs it walked farther and fell more (seed 0: 24.96 -> 35.39 m, 0 -> 3 falls; seed 1: 20.99 -> 40.17 m, 0 -> 17
falls), so 4 legs keep ``walk``, as do 32-128 (not measured; their zoo entries were trained with it).
docs/fsp-dimx-recipe-2026-12-22.md."""
DIMX_RECIPE_LEGS = range(8, 17)
LAW_FIRST_RECIPES: dict[int, dict[str, Any]] = {2: TWO_LEG_RECIPE, 4: FOUR_LEG_RECIPE}

FEEDBACK_SCALE = 0.6
"""``--feedback-scale``'s default: the feedback law's weights move in units of 0.6 of a normalised input, so that
FSP_POLISH's alpha = nu = 0.05 is ARS V2's nu = 0.03 (the linear baseline's, which walks) and alpha = 0.03. Any
``--fit-step-size`` / ``--fit-noise`` is scaled by it on the law; BASE_POLISH sets 1, the linear trainer's own
units (docs/fsp-feedback-units-2026-12-24.md)."""

FSP_POLISH: dict[str, Any] = {"fit_directions": 8, "fit_keep": 4, "fit_step_size": 0.05, "fit_noise": 0.05}
"""The polish's ARS by default: coarse steps on the numbers a search sampled (sized by ``--fit-scale``)."""
_LAW = LinearConfig()
BASE_POLISH: dict[str, Any] = {"fit_directions": _LAW.ars_directions, "fit_keep": _LAW.ars_keep,
                               "fit_step_size": _LAW.ars_step_size, "fit_noise": _LAW.ars_noise,
                               "fit_episodes": _LAW.ars_episodes, "feedback_scale": 1.0}
"""A law-first recipe's polish (2 and 4 legs) when the run has a base law: ARS goes on with the law's own settings
(linear's defaults: 16 directions, the best 8, alpha 0.02, nu 0.03, one episode a candidate) instead of FSP's coarser ones
(8, 4, 0.05, 0.05, two), at the same environment steps a step, and in the law's own units (``--feedback-scale 1``),
so the law moves as the linear trainer moved it. With the coarse ones no iterate of a 160-step polish validated
above the law + search's best on either seed measured; with these it climbs from the first steps. At 0.6 of the
law's steps (the recipe before 2026-12-25) seeds 0-2 returned 156.2 / 309.8 / 309.7 on BipedalWalker-v3 with 34 / 1 /
2 falls in 100; in the law's units 236.6 / 311.4 / 310.2 with 17 / 0 / 0 (docs/fsp-feedback-units-2026-12-24.md)."""

BASE_SCALE_MAX = 10.0
"""``--base-scale`` at most: beyond it a sampled term only saturates the joints it drives."""

COMPACT_ROOM = 4
"""``--max-tokens N``: the search samples at most N - 4 tokens, so an output gain and a feedback bias fit."""


@dataclass
class FSPConfig(WalkerConfig, HeldOutConfig, TrainConfig):
    """FSP: an RNN samples all expressions jointly; risk-seeking policy gradient with entropy bonus."""

    dimx: bool = option(True, "leg-level expressions shared by every leg (set by --method)", cli=False, fixed=True)
    iterations: int | None = option(None, "search iterations (default: per leg count, FSP_BUDGETS in "
                                    "train/fsp/config.py: 91 at 2 legs ... 3 at 128; 10 on the 4-leg recipe's "
                                    "law, LAW_FIRST_BUDGETS)")
    target_distance: float | None = option(None, "stop once the best policy's held-out distance reaches this",
                                           metavar="METRES")
    batch_size: int = option(128, "policies sampled per iteration", fixed=True)
    episodes: int = option(2, "episodes per policy (N_E)", fixed=True)
    episode_steps: int = option(500, "training episode length (evaluation uses the full episode)", fixed=True)
    objective: str | None = option(None, "what the gradient and the selection maximise: walk (distance, halved for "
                                   "an episode that falls; in the held-out selection a fall counts as -50 m; the "
                                   "default, but return30 from 8 to 16 legs with Dim-X: DIMX_RECIPE), the env's "
                                   "return (the paper), return30 (the return with a fall costing 30), progress (the "
                                   "return without the fall penalty; a fall still ends the episode), or distance",
                                   choices=OBJECTIVES, fixed=True)
    polish_confirm_episodes: int = option(POLISH_CONFIRM_EPISODES, "--confirm-episodes of the polish, whose "
                                          "iterates differ by a few falls in 100 (see train/objectives.py)",
                                          fixed=True)
    fall_cost: float = option(SELECTION_FALL_COST_M, "the polish's held-out selection under --objective walk: a "
                              "falling episode counts as minus this many metres (the search's: 50), so the policy a "
                              "user gets does not fall", fixed=True,
                              metavar="METRES")
    audit_finalists: int = option(AUDIT_FINALISTS, "the polish ends with an audit: its this many best confirmed "
                                  "candidates run --audit-episodes fresh episodes each, and the best over all their "
                                  "held-out episodes is kept (0: none; see train/selection.py)", fixed=True)
    audit_episodes: int | None = option(None, f"fresh episodes per finalist in the audit (default: {AUDIT_EPISODES}, "
                                        "fewer from 16 legs on, where an episode costs more: FSP_BUDGETS)",
                                        fixed=True)
    polish_objective: str | None = option(None, "what picks the policy in the polish and the audit, on held-out episodes: '' "
                                   "(--objective; walk: distance, a fall counting --fall-cost), return (the env's "
                                   "return, torque charged), course (that return projected onto BipedalWalker-v3's 84 m "
                                   "course in 1600 steps: its score; the default at 2 legs with Dim-X, TWO_LEG_RECIPE) "
                                   "or any --objective", choices=("",) + OBJECTIVES, fixed=True)
    start_from: str = option("", "no search: polish the expressions of this policy.json (an FSP w/ Dim-X or FSP "
                             "policy for the same legs; its phases kept), e.g. to retune a zoo policy for "
                             "another objective; a Dim-X policy in an fsp run is un-shared first (each leg its own "
                             "copy, which the polish tunes apart; fspgen/unshare.py)", fixed=True, metavar="POLICY")
    base: str = option("", "search on top of this policy.json's linear law (a linear-dimx run's, or linear's "
                       "without Dim-X; its phases must be the run's): every sampled expression is added to it, the "
                       "law itself is the first best, and the polish goes on with it as its feedback law "
                       "(train/fsp/base_law.py)", fixed=True, metavar="POLICY")
    base_steps: int | None = option(None, "train the base first, in one command: a linear law (linear-dimx with "
                                    "Dim-X, else linear) of this many ARS steps, with the run's seed, walker, side and "
                                    "clock and the method's other defaults, trained into RUN/base (resumable) and used "
                                    "as --base (0: none; the default, but 350 at 2 legs and 100 at 4 with Dim-X: "
                                    "TWO_LEG_RECIPE, FOUR_LEG_RECIPE)",
                                    fixed=True)
    base_scale: float = option(1.0, "with a base law: each sampled expression enters the law as base-scale times "
                               "itself, so a search on a walking law tries small nonlinear corrections to it "
                               "instead of gaits that knock it over (1: added as sampled; the polish tunes the "
                               "factor as one of the structure's numbers)", fixed=True)
    max_tokens: int | None = option(None, "a compact policy: every expression, as policy.json stores it, has at "
                                    "most this many tokens. The search samples no longer ones; the polish fits "
                                    "the structure's own numbers (its gains where they fit) and, at --prune-at, keeps "
                                    "only the feedback law's largest terms that fit (train/fsp/compact.py)",
                                    fixed=True)
    prune_at: float = option(0.5, "with --max-tokens: the fraction of the polish steps after which the feedback "
                             "law is pruned to the terms that fit; the rest retunes them, and only those iterates "
                             "can be the policy", fixed=True, metavar="FRACTION")
    validate_top: int = option(2, "batch leaders validated per iteration", fixed=True)
    epsilon: float = option(0.1, "risk-seeking quantile")
    entropy_weight: float = option(0.01, "beta")
    entropy_gamma: float = option(0.7, "per-position entropy discount")
    lr: float = option(5e-3, "Adam learning rate of the generator")
    pq_size: int = option(10, "priority queue: the best this many distinct structures found so far (by training "
                          "score) are trained on beside every batch, as in DSO's PQT (0: none)")
    pq_weight: float = option(1.0, "weight of the priority queue's log-likelihood term in the generator's loss")
    hidden: int = option(32, "RNN cell size", fixed=True)
    cell: str = option("lstm", "RNN cell", choices=("lstm", "gru"), fixed=True)
    min_len: int = option(4, "shortest expression in tokens", fixed=True)
    max_len: int = option(30, "longest expression in tokens", fixed=True)
    soft_len: float = option(10.0, "soft length prior's centre")
    constants: str = option("0.1,1.0,5.0", "comma-separated constant tokens", fixed=True)
    operators: str = option(",".join(OPERATORS), "comma-separated operators the search may sample, a subset of the "
                            "language's (e.g. add,sub,mul,sin,cos: no division, no exp or log)", fixed=True)
    input_prior: str = option("grouped", "grouped: each sensor (clock, hull, leg joints, lidar) gets the same share "
                              "of input samples; uniform: each input does (the 10 lidar rays then take half)",
                              choices=("grouped", "uniform"), fixed=True)
    fit: str = option("ars", "ars: fit constants and input gains of the best structure after the search "
                      "(the polish); none: the paper's FSP, constants as sampled", choices=("ars", "none"), fixed=True)
    fit_top: int = option(0, "new structures of each batch to fit during the search (0: none; fitting inside "
                          "the search costs iterations: docs/notebook.md)", fixed=True)
    fit_steps: int = option(8, "ARS steps per fitted structure during the search", fixed=True)
    fit_directions: int | None = option(None, "ARS antithetic directions per step (default: 8; BASE_POLISH's on a "
                                        "base law at 2 legs)", fixed=True)
    fit_keep: int | None = option(None, "ARS directions kept per step (top b; default: 4, or BASE_POLISH's)", fixed=True)
    fit_step_size: float | None = option(None, "ARS alpha, relative to each parameter's scale (default: 0.05, or "
                                         "BASE_POLISH's)", fixed=True)
    fit_noise: float | None = option(None, "ARS nu, relative to each parameter's scale (default: 0.05, or BASE_POLISH's)",
                                     fixed=True)
    feedback_scale: float | None = option(None, "how far the polish's feedback law moves per unit of --fit-step-size "
                                          "and --fit-noise, in normalised inputs (ARS V2's units; the structure's own "
                                          "numbers move in units of max(1, |value|)). 0.6 (the default): FSP's 0.05 is "
                                          "the linear baseline's nu 0.03; 1 (BASE_POLISH's, on a base law at 2 legs): the "
                                          "linear trainer's units, so --fit-step-size 0.02 --fit-noise 0.03 move the law "
                                          "as linear-dimx's ARS does", fixed=True)
    fit_scale: str = option("magnitude", "how ARS sizes each number's noise and step: magnitude (max(1, |value|)) "
                            "or effect (that, cut for every number of the structure whose unit of noise moves the "
                            "action by more than a feedback weight's does, --feedback-scale RMS over a rollout of the "
                            "policy the polish starts from; train/fitting.py cap_effects)",
                            choices=("magnitude", "effect"), fixed=True)
    fit_objective: str | None = option(None, "what the ARS fits (and the polish) maximise: steady (the default: walk "
                                       "times 1 - 0.5 x the hull's mean squared pitch in rad²: a dense signal of the "
                                       "falls one rollout rarely shows), '' (--objective), upright (distance, an "
                                       "episode that falls counting -50 m) or any --objective (course at 2 legs with "
                                       "Dim-X: TWO_LEG_RECIPE)", choices=("",) + FIT_OBJECTIVES, fixed=True)
    fit_episodes: int | None = option(None, "full episodes per ARS candidate (default: 2 at 2 legs, else 1; "
                                      "BASE_POLISH's on a base law at 2 legs)", fixed=True)
    polish_steps: int | None = option(None, "ARS steps of the polish, after the search (0: no polish; default: "
                                      "per leg count, FSP_BUDGETS; with --iterations N alone, in proportion to N)")
    polish_structures: int = option(1, "the polish first tries this many of the best distinct validated "
                                    "structures, --validate-every ARS steps (one validation) each, and goes on with the one "
                                    "that validated best (1: the best policy's structure alone)", fixed=True)
    validate_every: int = option(5, "polish: validate the fit every this many steps", fixed=True)
    polish_feedback: str = option("auto", "polish: inputs (comma-separated, e.g. s1,s2 = the hull's angle and "
                                  "angular velocity; all: every input; auto: all with Dim-X, none without) of a "
                                  "zero-started linear law added to every expression, its weights searched on inputs "
                                  "normalised by their running mean and spread (ARS V2), so that ARS can give an "
                                  "open-loop gait feedback ('': none; with --base auto is all: the law goes on in it)", fixed=True)

    def leg_defaults(self) -> dict[str, Any]:
        """The work budget of ``FSP_BUDGETS`` for the leg count, and 2 episodes per ARS candidate at 2 legs
        (1 elsewhere): at 2 legs the polish is the slow part (its gaits fell in 1-16 % of episodes after half
        the polish; a second episode per candidate shows the rare fall one rollout misses; docs/training-history.md).
        ``--iterations N`` alone scales the polish with it, so a short search is not followed by a long polish.
        At 2 and 4 legs with Dim-X, ``TWO_LEG_RECIPE`` and ``FOUR_LEG_RECIPE`` (and ``BASE_POLISH`` once the run has
        a base law; at 4 legs, on a law it trains itself, ``LAW_FIRST_BUDGETS``)."""
        recipe = self.recipe()
        own_start = self.base or self.start_from or self.fit_top or self.fit == "none" or self.phases == "learn" \
            or self.max_tokens is not None
        # the run has its own start (or the search fits): no base law of the recipe's; a flag given wins. A compact
        # run trains none either: the law's 21 terms a joint are its gait, and pruned to the few that fit it stops
        # walking (4 legs, --max-tokens 32 on the recipe's law: 14.5 m on seed 0; seed 1's pruned iterates 10-27 m
        # held out where law + search walked 65 m; docs/training-defaults-2026-12-25.md)
        base_steps = self.base_steps if self.base_steps is not None else 0 if own_start else recipe.get("base_steps", 0)
        b = self.leg_budget(base_steps)
        polish = b.polish_steps if self.iterations is None else \
            max(1, round(b.polish_steps * self.iterations / b.iterations))
        out = super().leg_defaults() | {
            "objective": "walk", "polish_objective": "", "fit_objective": "steady",
            "fit_episodes": 2 if self.legs == 2 else 1, "feedback_scale": FEEDBACK_SCALE} | FSP_POLISH | recipe | {
            "iterations": b.iterations, "polish_steps": polish, "audit_episodes": b.audit_episodes,
            "base_steps": base_steps}
        on_base = "base_steps" in recipe and (self.base or base_steps)  # a law-first recipe's polish on its law
        return out | (BASE_POLISH if on_base else {})

    def leg_budget(self, base_steps: int) -> LegBudget:
        """The run's work: ``LAW_FIRST_BUDGETS`` where it trains its own base law with Dim-X and one is tabulated
        for the leg count, else ``FSP_BUDGETS``."""
        if base_steps and self.dimx and self.legs in LAW_FIRST_BUDGETS:
            return LAW_FIRST_BUDGETS[self.legs]
        return for_legs(FSP_BUDGETS, self.legs)

    def recipe(self) -> dict[str, Any]:
        """The defaults that differ for this run's walker: with Dim-X, ``TWO_LEG_RECIPE`` at 2 legs,
        ``FOUR_LEG_RECIPE`` at 4 and ``DIMX_RECIPE`` from 8 to 16."""
        if not self.dimx:
            return {}
        if self.legs in LAW_FIRST_RECIPES:
            return LAW_FIRST_RECIPES[self.legs]
        return DIMX_RECIPE if self.legs in DIMX_RECIPE_LEGS else {}

    def operator_set(self) -> tuple[str, ...]:
        """``--operators`` parsed: the language's operators in its own order (so a run's token ids do not depend
        on how the flag was spelled), each one known, at least one."""
        given = [t.strip() for t in self.operators.split(",") if t.strip()]
        unknown = [t for t in given if t not in OPERATORS]
        if unknown:
            raise FspgenError(f"--operators: {shown(unknown[0])} is not an operator (the language has "
                              f"{', '.join(OPERATORS)})")
        if not given:
            raise FspgenError(f"--operators: at least one of {', '.join(OPERATORS)}")
        return tuple(op for op in OPERATORS if op in given)

    def constant_set(self) -> tuple[str, ...]:
        """``--constants`` parsed: the constant tokens, each a finite decimal number."""
        tokens = tuple(t.strip() for t in self.constants.split(","))
        for tok in tokens:  # an empty one is refused too
            value = parse_constant(tok)
            if value is None or not math.isfinite(value):
                raise FspgenError(f"--constants: {tok!r} is not a finite decimal number")
        return tokens

    def check(self) -> None:
        super().check()
        at_least(self, 1, "iterations", "batch_size", "episodes", "episode_steps", "hidden", "min_len", "max_len",
                 "validate_top", "fit_steps", "fit_directions", "fit_keep", "fit_episodes",
                 "validate_every", "polish_structures")
        at_least(self, 0, "validate_episodes", "confirm_episodes", "polish_confirm_episodes", "fit_top", "polish_steps", "stall_steps", "pq_size",
                 "audit_finalists", "audit_episodes")
        if self.fit_keep > self.fit_directions:
            raise FspgenError(f"--fit-keep {self.fit_keep} exceeds --fit-directions {self.fit_directions}")
        if not (self.fall_cost >= 0 and math.isfinite(self.fall_cost)):
            raise FspgenError(f"--fall-cost must be a non-negative number, got {self.fall_cost}")
        for name in ("lr", "soft_len"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise FspgenError(f"--{name.replace('_', '-')} must be a positive number, got {getattr(self, name)}")
        if not (self.entropy_weight >= 0 and math.isfinite(self.entropy_weight)):
            raise FspgenError(f"--entropy-weight must be a non-negative number, got {self.entropy_weight}")
        if not 0 < self.entropy_gamma <= 1:
            raise FspgenError(f"--entropy-gamma must be in (0, 1], got {self.entropy_gamma}")
        if not (self.pq_weight >= 0 and math.isfinite(self.pq_weight)):
            raise FspgenError(f"--pq-weight must be a non-negative number, got {self.pq_weight}")
        for name in ("fit_step_size", "fit_noise", "feedback_scale"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise FspgenError(f"--{name.replace('_', '-')} must be a positive number, got {getattr(self, name)}")
        if self.target_distance is not None and not math.isfinite(self.target_distance):
            raise FspgenError(f"--target-distance must be a finite number, got {self.target_distance}")
        if not 0 < self.epsilon <= 1:
            raise FspgenError(f"--epsilon must be in (0, 1], got {self.epsilon}")
        for tok in () if self.polish_feedback.strip() in ("all", "auto") else self.feedback_inputs_of(0):
            if parse_input(tok) is None:
                raise FspgenError(f"--polish-feedback: {tok!r} is not an input (s0, s1, ...)")
        self.operator_set()
        self.constant_set()
        if self.start_from:
            self.start_policy()
        self._check_base()
        if self.max_tokens is not None and self.max_tokens < self.min_len + COMPACT_ROOM:
            raise FspgenError(f"--max-tokens {self.max_tokens}: leaves no room for the search's shortest expression "
                              f"(--min-len {self.min_len}) with an output gain and a feedback bias "
                              f"({COMPACT_ROOM} tokens)")
        if not 0 < self.prune_at < 1:
            raise FspgenError(f"--prune-at must be between 0 and 1 (a fraction of the polish), got {self.prune_at}")
        if self.prune_at != 0.5 and self.max_tokens is None:
            raise FspgenError("--prune-at prunes a compact polish's feedback law: it needs --max-tokens")
        if self.min_len > self.max_len:
            raise FspgenError(f"--min-len {self.min_len} exceeds --max-len {self.max_len}")

    def within_limit(self, expressions: list) -> bool:
        """Whether every expression fits ``--max-tokens`` (always, without it). A search on a base law judges
        sample + law, which a compact run's policy.json may never hold: the polish prunes the law first."""
        return self.max_tokens is None or all(len(e) <= self.max_tokens for e in expressions)

    def search_max_len(self) -> int:
        """The longest expression the search samples: ``--max-len``, or less under ``--max-tokens``."""
        return self.max_len if self.max_tokens is None else min(self.max_len, self.max_tokens - COMPACT_ROOM)

    def start_policy(self) -> Policy:
        """The policy of ``--start-from``, read and checked against the run (its legs, Dim-X and clock)."""
        return read_start_policy(self.start_from, self.legs, self.dimx, self.period, side=self.side)

    def _check_base(self) -> None:
        """``--base``, ``--base-steps`` and ``--base-scale``: one law, a run that searches on it, a sane factor."""
        at_least(self, 0, "base_steps")
        if self.base_steps and (self.base or self.start_from):
            raise FspgenError("--base-steps trains the run's base law itself: drop --base / --start-from, or it")
        if not (0 < self.base_scale <= BASE_SCALE_MAX and math.isfinite(self.base_scale)):
            raise FspgenError(f"--base-scale must be above 0 and at most {BASE_SCALE_MAX:g}, got {self.base_scale}")
        if self.base_scale != 1.0 and not (self.base or self.base_steps):
            raise FspgenError("--base-scale scales what the search adds to a base law: it needs --base or --base-steps")
        if not (self.base or self.base_steps):
            return
        if self.start_from:
            raise FspgenError("--base searches on top of a law, --start-from skips the search: give one")
        if self.fit_top:
            raise FspgenError("--fit-top fits sampled structures in the search; with --base the law is fitted "
                              "in the polish: leave --fit-top 0")
        if self.phases == "learn":
            raise FspgenError("--base: the law was trained with fixed phases; --phases learn would change them")
        if self.base and not self.resume:  # a resumed run's law is in its checkpoint (the file may have moved)
            self.base_policy()
        if self.base_steps:  # the law's own trainer would refuse it only after the run's folder is made
            from .base_law import base_law_config
            base_law_config(self, Path(self.output) / "base").resolved().check()

    def base_policy(self, path: str = "") -> Policy:
        """The policy of ``--base`` (or the base stage's ``path``), read and checked against the run (its legs,
        Dim-X, side and clock)."""
        return read_start_policy(path or self.base, self.legs, self.dimx, self.period, flag="--base", side=self.side)

    def feedback_inputs_of(self, n_inputs: int) -> tuple[str, ...]:
        """``--polish-feedback`` as input tokens of a policy that reads ``n_inputs`` inputs."""
        text = self.polish_feedback.strip()
        if text == "all" or (text == "auto" and (self.dimx or self.base or self.base_steps)):  # a base reads them all
            return tuple(f"s{k}" for k in range(n_inputs))
        if text == "auto":  # a global policy reads hundreds of inputs from 16 legs: not measured, not on
            return ()
        return tuple(t.strip() for t in self.polish_feedback.split(",") if t.strip())
