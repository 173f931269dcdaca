"""What every training method shares: the ``Trainer`` interface and the run loop around it.

A method implements ``Trainer`` (one iteration at a time, its own checkpoint, its best policy
so far); ``run`` owns everything a user relies on being the same for every method: the run
directory rules, ``--resume``, the time budget, metrics.csv, a checkpoint after every
iteration, Ctrl-C and SIGTERM (checkpoint, then a resume command), the time-to-walk against
the paper's Table I, and the closing summary (SB3's ``BaseAlgorithm.learn`` shape).

A run ends when its work is done (``Trainer.done``); the time budget is only a cap, checked between
iterations, so it is honoured within one iteration's duration. Everything a run decides depends on its
work counts, none on the clock: the wall-clock facts of a run (``timing_meta``) are kept apart, in one
object of policy.json's meta, so two runs of one command differ there and nowhere else.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import signal
from abc import ABC, abstractmethod
from pathlib import Path
from collections.abc import Callable
from typing import Any

from tqdm import tqdm

from ..errors import FspgenError
from ..host import MACHINE_CHARS, MAX_MACHINES, machine_label
from ..paper import walk_distance
from ..writing import replace_atomically
from .config import TrainConfig
from .run_folder import STAGE_DONE, RunLock, metrics_rows, metrics_text, refuse_links
from .work import count_rows, recount_work

CHECKPOINT = "checkpoint.pt"


class Trainer(ABC):
    """One training run in one run directory."""

    metrics: list[str]         # metrics.csv columns, in order
    checkpoint_name: str = CHECKPOINT
    config: TrainConfig
    wall: float                # seconds of training so far, over every resume
    walked_at: float | None    # wall seconds when the held-out distance first reached Table I
    walked_at_steps: int | None  # the same moment in environment steps (the machine-free measure)
    work_steps: int            # environment steps of the whole run so far, over every resume
    stages: dict[str, dict[str, Any]]  # the work of the stages the run trained first (count_stage), by folder
    cut: str | None            # why the time budget cut the run short, if it did
    machines: list[str]        # the machines the run trained on, in the order it ran on them (host.machine_label)
    iteration: int

    def __init__(self, config: TrainConfig) -> None:
        config = config.resolved()
        config.check()
        self.config = config
        self.dir = Path(config.output)
        self.wall = 0.0
        self.last_seconds = 0.0    # the last iteration's duration: the cap's forecast of the next
        self.walked_at = None
        self.walked_at_steps = None
        self.work_steps = 0
        self.stages = {}
        self.cut = None
        self.machines = []
        self.iteration = 0
        self.rows_written = 0  # metrics.csv rows the checkpoint accounts for (saved with it)

    @abstractmethod
    def iterate(self) -> dict[str, Any] | None:
        """Do one unit of work; its metrics row (with ``seconds``), or None when only the state changed."""

    @abstractmethod
    def done(self) -> str | None:
        """Why the run should stop now (besides the time budget), or None."""

    @abstractmethod
    def save_checkpoint(self) -> None:
        """Everything needed to resume exactly (and refresh policy.json)."""

    @abstractmethod
    def load_checkpoint(self) -> None: ...

    @abstractmethod
    def summary(self) -> list[str]:
        """Closing lines: what was trained, where the policy is."""

    def write_checkpoint(self, state: dict[str, Any]) -> None:
        """Save a torch checkpoint whole or not at all (``writing.replace_atomically``)."""
        import io

        import torch

        buffer = io.BytesIO()
        torch.save(state, buffer)
        replace_atomically(self.dir / self.checkpoint_name, buffer.getvalue())

    def start(self) -> None:
        """Acquire workers and the like, after a resume has restored the state."""

    def close(self) -> None:
        """Release what ``start`` acquired."""

    def checkpoint_due(self) -> bool:
        """Whether the row just written is followed by a checkpoint (``--checkpoint-every`` iterations)."""
        return self.iteration % self.config.checkpoint_every == 0

    def progress(self) -> str:
        """Where the run stands against its work budget, for the line that says the time budget cut it."""
        return f"{self.iteration} iterations"

    def out_of_time(self) -> bool:
        """Whether the time budget (a cap; none by default) is spent, or would be by the next iteration if it
        takes as long as the last one did: a run never starts an iteration it expects to end past the cap."""
        cap = self.config.time_budget
        return cap is not None and self.wall + self.last_seconds > cap * 60

    def timing_meta(self) -> dict[str, Any]:
        """policy.json's ``meta.timing``: what the clock says of this run, and nothing else does."""
        return {"wall_seconds": round(self.wall, 1), "time_to_walk_seconds": self.walked_at, "cut": self.cut,
                "machines": list(self.machines)}

    def work_meta(self) -> dict[str, Any]:
        """The run's work, for policy.json's meta (machine-free: two runs of one command agree on it)."""
        return {"env_steps": self.work_steps, "walked_at_env_steps": self.walked_at_steps}

    def count_stage(self, folder: Path, first_best: bool) -> None:
        """Count the work of a stage this run trained first (``run_stage``: FSP's ``--base-steps`` law, DSP's
        anchor) as the run's own, once: its environment steps and wall time come before the run's first row. With
        ``first_best`` (the stage's policy is the run's first best: FSP's law) the run walked when the stage's
        held-out record reached Table I; DSP's anchor network is not a policy DSP returns, so its walk is not
        DSP's. One command's budget, its policy.json and an experiment's head-to-head then count all the work the
        command did (a 2-leg FSP run spends a fifth of its steps on its base law), and ``--time-budget`` caps the
        whole command."""
        if folder.name in self.stages:  # restored from the checkpoint: already counted
            return
        work = count_rows(metrics_rows(folder), walk_distance(self.config.legs))
        if not first_best:
            work["walked_at"] = work["walked_at_steps"] = None
        self.stages[folder.name] = work
        if self.walked_at is None and work["walked_at_steps"] is not None:  # after the work counted before it
            self.walked_at = round(self.wall + work["walked_at"], 1)
            self.walked_at_steps = self.work_steps + work["walked_at_steps"]
        self.wall += work["wall"]
        self.work_steps += work["steps"]

    def run_state(self) -> dict[str, Any]:
        """What the run loop keeps across a resume, for a trainer's checkpoint."""
        return {"wall": self.wall, "walked_at": self.walked_at, "walked_at_steps": self.walked_at_steps,
                "work_steps": self.work_steps, "rows_written": self.rows_written, "stages": self.stages,
                "machines": self.machines}

    def restore_run_state(self, state: dict[str, Any]) -> None:
        self.wall, self.walked_at = float(state["wall"]), state["walked_at"]
        self.walked_at_steps, self.work_steps = state.get("walked_at_steps"), int(state.get("work_steps", 0))
        self.rows_written = int(state["rows_written"])
        machines = state.get("machines", [])
        self.machines = [str(m)[:MACHINE_CHARS] for m in machines[:MAX_MACHINES]] if isinstance(machines, list) else []
        self.stages = {str(k): {"steps": int(v["steps"]), "wall": float(v["wall"]), "walked_at": v["walked_at"],
                                "walked_at_steps": v["walked_at_steps"]} for k, v in state.get("stages", {}).items()}

    @classmethod
    @abstractmethod
    def read_checkpoint(cls, path: Path) -> dict[str, Any]:
        """A checkpoint's state (with its ``config``), or a FspgenError if the file is not a readable one."""

    @classmethod
    def saved_config(cls, run_dir: Path) -> dict[str, Any]:
        """The configuration stored in a run's checkpoint (for ``--resume``)."""
        return cls.read_checkpoint(run_dir / cls.checkpoint_name)["config"]


RUN_FILES = ("policy.json", "metrics.csv", "config.json")


def _truncate_metrics(path: Path, rows: int) -> None:
    """Drop metrics rows the checkpoint does not account for (written after it, before a kill)."""
    if not path.exists():
        return
    lines = metrics_text(path).splitlines(keepends=True)
    if len(lines) > rows + 1:
        replace_atomically(path, "".join(lines[: rows + 1]))


def _write_metrics_row(path: Path, fields: list[str], row: dict) -> None:
    new = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        if new:
            w.writeheader()
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


class _Stop(BaseException):
    """SIGTERM, raised in the main loop so that it ends like Ctrl-C (a BaseException, like
    KeyboardInterrupt, so that no library's ``except Exception`` takes it for an error of its own)."""


class _StopRequest:
    """Ctrl-C and SIGTERM: raise at once, and remember the request.

    A signal handler runs in whatever Python frame is current, a finaliser (``__del__``, a weakref
    callback) included, and an exception raised there is printed and dropped. The flag makes the run
    loop stop at the next iteration boundary even when that happened (a CI run once trained on for
    minutes after its SIGTERM)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._settled = False
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> "_StopRequest":
        for signum in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(signum) is not signal.SIG_IGN:  # `cmd &` in a script ignores Ctrl-C: keep that
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)

    def _handle(self, signum: int, frame: object) -> None:  # noqa: ARG002 (signal handler signature)
        if self.signum is None:
            self.signum = signum
        if not self._settled:
            self.check()

    def settle(self) -> None:
        """From now on signals are only remembered: the run is ending and saving its state."""
        self._settled = True

    def check(self) -> None:
        """Raise the pending stop, if any."""
        if self.signum == signal.SIGTERM:
            raise _Stop
        if self.signum is not None:
            raise KeyboardInterrupt


def _settle_config(trainer_cls: type[Trainer], config: TrainConfig, given: set[str] | None) -> TrainConfig:
    """The run's config (merged with its checkpoint's on ``--resume``), after the folder's checks."""
    out = Path(config.output)
    checkpoint = out / trainer_cls.checkpoint_name
    if out.exists() and not out.is_dir():
        raise FspgenError(f"-o {out}: exists and is not a directory")
    if out.is_dir():
        refuse_links(out, RUN_FILES + (trainer_cls.checkpoint_name,))
    if config.resume:
        if not checkpoint.exists():
            raise FspgenError(f"--resume: no {checkpoint.name} in {out}")
        return config.merged_with_saved(trainer_cls.saved_config(out), given)
    if checkpoint.exists() or any((out / name).exists() for name in RUN_FILES):
        raise FspgenError(f"{out} already holds a run; use --resume to continue it or pick another -o")
    return config


def _open(trainer: Trainer, out: Path) -> None:
    """Restore (``--resume``) or first-save the run, start its workers, write config.json."""
    if trainer.config.resume:
        trainer.load_checkpoint()
        _truncate_metrics(out / "metrics.csv", trainer.rows_written)
        recount_work(trainer, metrics_rows(out), walk_distance(trainer.config.legs))
    else:
        trainer.save_checkpoint()  # from the first moment a run has files, it has a checkpoint to resume
    here = machine_label()
    if here not in trainer.machines[-1:]:  # a run resumed elsewhere ran on both: its minutes are a mix
        trainer.machines = (trainer.machines + [here])[-MAX_MACHINES:]
    trainer.start()
    replace_atomically(out / "config.json", json.dumps(dataclasses.asdict(trainer.config), indent=2))


def _record(trainer: Trainer, row: dict[str, Any], out: Path, walk: float, bar: tqdm) -> None:
    """Count a finished iteration's row into the run and write it to metrics.csv."""
    trainer.wall += row["seconds"]
    trainer.last_seconds = float(row["seconds"])
    trainer.work_steps += int(row.get("env_steps", 0) or 0)
    row["wall_seconds"] = trainer.wall
    held_out = row.get("best_validation_distance", "")
    if trainer.walked_at is None and held_out != "" and held_out >= walk:
        trainer.walked_at, trainer.walked_at_steps = round(trainer.wall, 1), trainer.work_steps
    _write_metrics_row(out / "metrics.csv", trainer.metrics, row)
    trainer.rows_written += 1
    bar.n = trainer.iteration
    bar.set_postfix(phase=row.get("phase", ""), held_out=f"{held_out:.1f}m" if held_out != "" else "-",
                    wall=f"{trainer.wall / 60:.1f}min", s_it=f"{row['seconds']:.1f}", refresh=False)
    bar.refresh()


def _train(trainer: Trainer, out: Path, stop_request: "_StopRequest") -> str | None:
    """Iterate until the run is done or cut: why it stopped, or None when a signal stopped it."""
    config = trainer.config
    walk = walk_distance(config.legs)
    bar = tqdm(initial=trainer.iteration, desc=f"{config.method} {config.legs} legs", unit="it", dynamic_ncols=True)
    in_step = False
    try:
        while True:
            stop_request.check()
            reason = trainer.done()
            if reason is None and trainer.out_of_time():
                reason = trainer.cut = f"cut by the time budget of {config.time_budget:g} min after {trainer.progress()}"
            if reason is not None:
                break
            # an interrupt from here to the row on disk leaves the last checkpoint as it was: resuming
            # redoes this iteration exactly (and drops a row written without its checkpoint)
            in_step = True
            row = trainer.iterate()
            if row is not None:
                _record(trainer, row, out, walk, bar)
                if trainer.checkpoint_due():
                    trainer.save_checkpoint()
            in_step = False
    except (KeyboardInterrupt, _Stop) as stop:
        stop_request.settle()  # a second Ctrl-C while the checkpoint is written must not cut it
        bar.close()
        if not in_step:  # a half-done iteration is not saved: resuming redoes it exactly
            trainer.save_checkpoint()
        trainer.close()
        what = "terminated" if isinstance(stop, _Stop) else "interrupted"
        print(f"{what} at iteration {trainer.iteration}; best policy in {out / 'policy.json'}, "
              f"resume with: fspgen train --method {config.method} --resume -o {out}")
        return None
    stop_request.settle()
    bar.close()
    trainer.save_checkpoint()
    trainer.close()
    return reason


def run(trainer_cls: type[Trainer], config: TrainConfig, given: set[str] | None = None) -> int:
    """Train (or resume) one run to its budget; the process exit status. ``given``: the fields whose flags
    were on the command line (a resumed run takes those, and keeps its own settings for the rest)."""
    config = _settle_config(trainer_cls, config, given)
    out = Path(config.output)
    trainer = trainer_cls(config)  # checks every setting before any file is written
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise FspgenError(f"-o {out}: cannot create the run directory ({err.strerror or err})") from None
    with RunLock(out) as lock:
        _open(trainer, out)
        with _StopRequest() as stop_request:
            lock.running()
            reason = _train(trainer, out, stop_request)
    if reason is None:
        return 130
    walk = walk_distance(trainer.config.legs)
    print(f"stopped: {reason}; {trainer.wall / 60:.1f} min, {trainer.iteration} iterations, "
          f"{trainer.work_steps} environment steps")
    for line in trainer.summary():
        print(line)
    print(f"time-to-walk {trainer.walked_at / 60:.1f} min, {trainer.walked_at_steps} environment steps (held-out "
          f"distance ≥ {walk} m, paper Table I)" if trainer.walked_at is not None
          else f"held-out distance never reached {walk} m (paper Table I)")
    return 0


def run_stage(trainer_cls: type[Trainer], config_for: Callable[[bool], TrainConfig], folder: Path, what: str,
              announce: str) -> None:
    """Train the run another run needs first (DSP's anchor, FSP's ``--base-steps`` law) into ``folder``, once:
    resumed where an interrupt left it (``config_for(resume)`` builds its config), skipped once its ``done`` marker
    is there. An interrupt of the stage stops the outer run too (it checkpointed: ``--resume`` goes on with it)."""
    done = folder / STAGE_DONE
    if done.exists():
        return
    print(announce)
    if run(trainer_cls, config_for((folder / trainer_cls.checkpoint_name).exists())) != 0:
        raise KeyboardInterrupt
    done.write_text(f"{what} trained\n")
