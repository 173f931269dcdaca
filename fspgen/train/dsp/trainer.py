"""DSP: for each action dimension in turn, search one expression while the anchor drives the rest.

Dimension d's candidates are evaluated as ``[fixed_0 … fixed_{d-1}, candidate]`` for dimensions
0…d with the anchor network's actions for the others (``evaluator.Task.anchor``): FSP's search phase
(``fsp/search.py``: the same risk-seeking search, validation and selection) with a generator of one
expression, fresh for every dimension. A dimension's search ends after ``--iterations`` iterations (per
dimension); its best held-out expression is then fixed. After the last dimension the policy has no anchor
left and is an ordinary policy.json. The anchor is ``--anchor RUN_DIR`` or, without it, a TD3 run of
``--anchor-timesteps`` trained first into ``RUN_DIR/anchor`` (resumable like any run). There is no polish:
DSP as published.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path


from ...errors import FspgenError
from ...nn_policy import NNPolicy
from ...policy import Policy, load_policy
from ...spec import LEG_ACT_DIM, act_dim
from ...symbolic.program import canonical_tokens
from ...reading import read_torch_checkpoint
from ..base import CHECKPOINT, Trainer
from ..backends import make_backend
from ..fsp.checkpoint import CHECKPOINT_VERSION, upgrade
from ..fsp.records import METRICS
from ..fsp.search import SearchPhase
from ..fsp.shared import ContextIteration, RunContext
from ..fsp.trainer import best_policy
from ..run_folder import STAGE_DONE
from .config import DSPConfig, anchor_config


class DSPTrainer(ContextIteration, Trainer):
    """One DSP run: a search per action dimension, then the fixed expressions are the policy."""

    metrics = METRICS

    def __init__(self, config: DSPConfig) -> None:
        super().__init__(config)
        self.ctx = RunContext(self.config, self.save_policy)
        self.search = SearchPhase(self.ctx, 1)
        self.n_dims = LEG_ACT_DIM if config.dimx else act_dim(config.legs)
        self.dim = 0
        self.fixed: list[list[str]] = []
        self.dim_iterations = 0
        self.anchor: NNPolicy | None = None
        self.finished: str | None = None

    # -- the anchor -------------------------------------------------------------------------------
    def _anchor(self) -> NNPolicy:
        c = self.config
        if c.anchor:
            path = Path(c.anchor)
            path = path / "policy.json" if path.is_dir() else path
        else:
            path = self.dir / "anchor" / "policy.json"
            if not path.exists() or not (self.dir / "anchor" / STAGE_DONE).exists():
                self._train_anchor()
            self.count_stage(self.dir / "anchor", first_best=False)
        policy = load_policy(path)
        if not isinstance(policy, NNPolicy):
            raise FspgenError(f"--anchor {path}: not a neural-network policy (train one with --method nn"
                              f"{'-dimx' if c.dimx else ''})")
        if policy.legs != c.legs or policy.dimx != c.dimx:
            raise FspgenError(f"--anchor {path}: a {policy.legs}-leg {'nn-dimx' if policy.dimx else 'nn'} policy; "
                              f"this run needs a {c.legs}-leg {'nn-dimx' if c.dimx else 'nn'} one")
        return policy

    def _train_anchor(self) -> None:
        from ..base import run_stage
        from ..nn.trainer import NNTrainer

        c = self.config
        folder = self.dir / "anchor"
        anchor = anchor_config(c, folder)
        run_stage(NNTrainer, lambda resume: anchor_config(c, folder, resume), folder, "anchor",
                  f"training the anchor: {anchor.method}, {anchor.timesteps} steps -> {folder}")

    # -- the run loop's hooks ---------------------------------------------------------------------
    def start(self) -> None:
        self.anchor = self._anchor()
        key = f"{self.dir.resolve()}#{self.anchor.digest()[:16]}"
        for ev in self._evaluators():
            ev.anchor = key
        self._set_prefix()
        c = self.config
        backend = make_backend(c.workers, c.backend, c.address or None)
        backend.share(key, json.dumps(self.anchor.to_dict()))  # the anchor travels to every worker, local or not
        self.ctx.backend = self.search.evaluator.backend = self.ctx.held_out.backend = backend

    def close(self) -> None:
        self.search.evaluator.backend.close()

    def _evaluators(self):
        return (self.search.evaluator, *self.ctx.held_out.evaluators)

    def _set_prefix(self) -> None:
        prefix = tuple(tuple(canonical_tokens(e)) for e in self.fixed)
        for ev in self._evaluators():
            ev.prefix = prefix

    def iterate(self) -> dict | None:
        if self.dim_iterations >= self.config.iterations:
            self._fix_dimension()
            return None
        row = self.search.step()
        self.dim_iterations += 1
        row.phase = f"dim{self.dim}"
        return row.as_dict()

    def _fix_dimension(self) -> None:
        ctx = self.ctx
        if ctx.best is None:
            raise FspgenError(f"dimension {self.dim}: no candidate was evaluated; raise --iterations")
        self.fixed.append(list(ctx.best.expressions[-1]))
        self.dim += 1
        self.dim_iterations = 0
        if self.dim < self.n_dims:
            ctx.best = None
            self.search.forget()
            self.search.new_generator(1)
            self._set_prefix()
        else:
            self.finished = "every dimension fixed"
            self.save_policy()

    def done(self) -> str | None:
        if self.dim >= self.n_dims:  # also after a resume, where ``finished`` is not restored
            return self.finished or "every dimension fixed"
        return self.finished

    def progress(self) -> str:
        return f"{self.dim} of {self.n_dims} dimensions and {self.dim_iterations} of {self.config.iterations} " \
               "iterations of the next"

    def summary(self) -> list[str]:
        if self.dim < self.n_dims:
            return [f"stopped with {self.dim} of {self.n_dims} dimensions fixed; resume to finish"]
        return [f"{self.n_dims} dimensions fixed, {self.iteration} search iterations -> {self.dir / 'policy.json'}"]

    # -- the policy: the fixed expressions, the anchor until every dimension is --------------------
    def best_policy(self) -> Policy:
        return best_policy(self, self.fixed, phase="search", dimensions_fixed=self.dim,
                           anchor=self.config.anchor or "anchor/")

    def save_policy(self) -> None:
        if self.dim >= self.n_dims:  # complete: the ordinary policy.json
            self.best_policy().save(self.dir / "policy.json")
        # until then the best candidate is only in the checkpoint: a partial DSP policy needs its anchor

    def save_checkpoint(self) -> None:
        state = {"format": "fspgen-dsp-checkpoint", "version": CHECKPOINT_VERSION, "config": asdict(self.config),
                 "phase": "search", "run": self.run_state(), "context": self.ctx.state(),
                 "search": self.search.state(),
                 "extra": {"dim": self.dim, "fixed": self.fixed, "dim_iterations": self.dim_iterations}}
        if self.dim >= self.n_dims:
            self.save_policy()
        self.write_checkpoint(state)

    @classmethod
    def read_checkpoint(cls, path: Path) -> dict:
        return read_torch_checkpoint(path, "DSP")

    def load_checkpoint(self) -> None:
        path = self.dir / CHECKPOINT
        try:
            state = upgrade(self.read_checkpoint(path))
            extra = state["extra"]
            self.dim, self.fixed = int(extra["dim"]), [list(e) for e in extra["fixed"]]
            self.dim_iterations = int(extra["dim_iterations"])
            self.ctx.restore(state["context"], polishing=False)
            self.search.restore(state["search"])
            self.restore_run_state(state["run"])
        except (KeyError, TypeError, ValueError, IndexError, RuntimeError) as err:
            raise FspgenError(f"{path}: damaged or incompatible checkpoint ({type(err).__name__})") from None
