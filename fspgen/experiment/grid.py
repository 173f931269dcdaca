"""Running the cells of an experiment grid, resumably."""

from __future__ import annotations

import argparse
import os

import json
import math
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import FspgenError
from ..host import MACHINE_CHARS, MAX_MACHINES
from ..reading import load_json_file, table_text
from ..writing import replace_atomically
from ..spec import check_legs
from ..train import registry
from ..train.run_folder import metrics_rows, stage_folders
from .result import check_result, number_or_none
from .adopt import adopted_command
from .cell import Cell

BUDGETS = registry.BUDGETS
EVAL_EPISODES = {"demo": 100, "smoke": 10, "default": 100, "paper": 100}
RESULT = "result.json"
TIMING = ("wall_s", "s_per_iteration", "s_per_iteration_note", "ns_per_step_c", "train_and_eval_s", "time_to_walk_s",
          "cut", "machine")
"""The fields of a result that the clock decides (the machine, not the run): two runs of one grid agree on
every other field."""


def timing_of(meta: dict) -> dict:
    """A policy's ``meta.timing`` (older files kept its fields at the top of meta)."""
    timing = meta.get("timing")
    if isinstance(timing, dict):
        return timing
    return {"wall_seconds": meta.get("wall_seconds"), "time_to_walk_seconds": meta.get("time_to_walk_seconds")}


def trained_on(meta: dict) -> str | None:
    """The machines a policy's run trained on (``meta.timing.machines``), as a table cell names them; None for a
    policy from before runs recorded it."""
    machines = timing_of(meta).get("machines")
    if not isinstance(machines, list) or not machines:
        return None
    return " then ".join(table_text(m, MACHINE_CHARS) for m in machines[:MAX_MACHINES])


def parse_list(text: str, what: str, kind: type = str) -> list:
    """A comma-separated flag's values, in the order given, each once (a repeated one would name the same cell)."""
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise FspgenError(f"--{what}: give at least one value (comma-separated)")
    try:
        return list(dict.fromkeys(kind(t) for t in items))
    except ValueError:
        raise FspgenError(f"--{what}: {text!r} is not a comma-separated list of {kind.__name__}s") from None


def grid(methods: str, legs: str, seeds: str) -> list[Cell]:
    """The cells, after checking every name and number (unknown methods are refused, naming them)."""
    names = parse_list(methods, "methods")
    known = registry.methods()
    unknown = [m for m in names if m not in known]
    if unknown:
        raise FspgenError(f"--methods: {', '.join(unknown)} not available in this version "
                          f"(available: {', '.join(known)})")
    leg_counts = [check_legs(n) for n in parse_list(legs, "legs", int)]
    # a method's anchor (DSP's network) trains before it when the grid holds both
    chosen = set(names)  # (a list being sorted reads as empty inside its key)
    names.sort(key=lambda m: known[m].anchor_method in chosen)
    return [Cell(m, n, s) for m in names for n in leg_counts for s in parse_list(seeds, "seeds", int)]


CELL_FIELDS = ("method", "legs", "seed", "output", "resume")
"""What a cell is (its folder name, its results.csv row): ``--methods/--legs/--seeds`` choose them, never ``--set``."""


def parse_overrides(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise FspgenError(f"--set {item!r}: expected FIELD=VALUE, e.g. --set iterations=10")
        key = key.strip().replace("-", "_")
        if key in CELL_FIELDS:
            raise FspgenError(f"--set {item!r}: {key} names the cell; choose it with --methods, --legs or --seeds")
        out[key] = value.strip()
    return out


class _Refusing(argparse.ArgumentParser):
    """A parser whose complaints are FspgenErrors (a grid is checked before any cell runs)."""

    def error(self, message: str):  # type: ignore[override]
        raise FspgenError(message)


def check_cells(cells: list[Cell], budget: str, overrides: dict[str, str]) -> None:
    """Refuse, before any cell trains, a grid whose ``--set`` or budget no cell's ``fspgen train`` would take:
    an unknown field, a value out of range, a flag of another method."""
    from ..train import add_train_arguments, config_from_args

    for cell in {(c.method, c.legs): c for c in cells}.values():
        parser = _Refusing(prog="fspgen train", add_help=False)
        add_train_arguments(parser)
        argv = train_command(cell, Path(os.devnull), budget, overrides, resume=False)[4:]
        try:
            config_from_args(parser.parse_args(argv)).resolved().check()
        except FspgenError as err:
            raise FspgenError(f"{cell.method} at {cell.legs} legs: {err}") from None


def anchor_cell(cell: Cell, root: Path) -> Path | None:
    """The finished cell of the same legs and seed that this cell can take as its anchor, if the folder has one."""
    method = registry.get(cell.method).anchor_method
    if method is None:
        return None
    folder = Cell(method, cell.legs, cell.seed).folder(root)
    return folder if (folder / RESULT).exists() and (folder / "policy.json").exists() else None


def train_command(cell: Cell, folder: Path, budget: str, overrides: dict[str, str], resume: bool,
                  anchor: Path | None = None) -> list[str]:
    info = registry.get(cell.method)
    fields = {k: str(v) for k, v in info.budgets.get(budget, {}).items()} | overrides
    if anchor is not None and "anchor" not in overrides:
        fields = {k: v for k, v in fields.items() if k != "anchor_timesteps"} | {"anchor": str(anchor)}
    cmd = [sys.executable, "-m", "fspgen", "train", "--method", cell.method, "--legs", str(cell.legs),
           "--seed", str(cell.seed), "-o", str(folder)]
    for key, value in fields.items():
        cmd += [f"--{key.replace('_', '-')}", value]
    return cmd + (["--resume"] if resume else [])


def _run_child(cmd: list[str], log: Path) -> int:
    """Run a child to its end; Ctrl-C/SIGTERM here stop it cleanly (it checkpoints) and stop us."""
    with log.open("a") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)

        def forward(signum, frame):  # noqa: ARG001
            proc.send_signal(signal.SIGTERM)

        try:
            previous = signal.signal(signal.SIGTERM, forward)
        except ValueError:  # not the main thread (a Ray task): the worker's own handling applies
            previous = None
        try:
            return proc.wait()
        except KeyboardInterrupt:
            proc.send_signal(signal.SIGTERM)
            proc.wait()
            raise
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)


def _number(row: dict[str, str], key: str) -> float | None:
    try:
        value = float(row.get(key) or "nan")
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def seconds_per_iteration(folder: Path, batch_field: str | None, config: dict[str, Any]) -> tuple[float | None, str]:
    """Mean seconds of the search rows (scaled to a batch of 1000 where the method has a batch)."""
    rows = [r for r in metrics_rows(folder) if r.get("phase", "search") in ("search", "")]
    secs = [v for v in (_number(r, "seconds") for r in rows) if v is not None]
    if not secs:
        return None, ""
    mean = sum(secs) / len(secs)
    batch = number_or_none(config.get(batch_field)) if batch_field and isinstance(config, dict) else None
    if batch is not None and batch > 0:
        return mean * 1000 / batch, f"measured at batch {batch:g}, scaled to 1000"
    return mean, "per iteration as run"


def work_rows(folder: Path) -> list[dict[str, str]]:
    """The metrics rows of all the work a cell's command did: those of the stages it trained first (FSP's base
    law), then its own. The run's own rows' wall seconds already count the stages' (``Trainer.count_stage``)."""
    return [row for stage in stage_folders(folder) for row in metrics_rows(stage)] + metrics_rows(folder)


def env_steps(folder: Path) -> int | None:
    """Environment steps the run took, its stages' included (every trainer's metrics.csv has an ``env_steps``
    column per row): the one budget all methods share, whatever they call an iteration."""
    rows = work_rows(folder)
    return int(sum(_number(r, "env_steps") or 0 for r in rows)) if rows else None


@dataclass(frozen=True)
class Curve:
    """A run's held-out record as it was set: per metrics row that has one, the wall minutes and the
    environment steps spent so far, and the best held-out distance then. Steps are the machine-free axis
    (every trainer's metrics.csv counts them per row); minutes are what the budget cost on this machine."""

    minutes: tuple[float, ...]
    steps: tuple[float, ...]
    best: tuple[float, ...]


def learning_curve(folder: Path) -> Curve:
    """The Curve of a cell's (or any run folder's) metrics.csv, after its stages' (``work_rows``); rows before
    the first validation (an empty best) count their steps but are not points."""
    minutes, steps, best, spent = [], [], [], 0.0
    for row in work_rows(folder):
        spent += _number(row, "env_steps") or 0.0
        record = _number(row, "best_validation_distance")
        if record is None:
            continue
        wall = _number(row, "wall_seconds")
        minutes.append(math.nan if wall is None else wall / 60)
        steps.append(spent)
        best.append(record)
    return Curve(tuple(minutes), tuple(steps), tuple(best))


MAX_RESULT_BYTES = 1 << 20


def load_result(path: Path) -> dict:
    """A finished cell's result.json (size-bounded), with its env steps filled in from metrics.csv where the
    cell finished before results recorded them."""
    try:
        result = check_result(load_json_file(path, MAX_RESULT_BYTES, RESULT))
    except FspgenError as err:
        raise FspgenError(f"{path}: {err}") from None
    if result.get("env_steps") is None:
        result["env_steps"] = env_steps(path.parent)
    return result


def _train_cell(cell: Cell, root: Path, budget: str, overrides: dict[str, str]) -> str:
    """Train (or resume) the cell's run in its folder; the command, as the tables show it."""
    folder = cell.folder(root)
    checkpoint = folder / registry.get(cell.method).trainer_class().checkpoint_name
    folder.parent.mkdir(parents=True, exist_ok=True)
    cmd = train_command(cell, folder, budget, overrides, resume=checkpoint.exists(), anchor=anchor_cell(cell, root))
    code = _run_child(cmd, folder.parent / f"seed{cell.seed}.log")
    if code == 130:
        raise KeyboardInterrupt
    if code != 0:
        raise FspgenError(f"training {cell.method} at {cell.legs} legs, seed {cell.seed} failed (exit {code}); "
                          f"see {folder.parent / f'seed{cell.seed}.log'}")
    return " ".join(["fspgen", *cmd[3:]]).replace(" --resume", "")


def run_cell(cell: Cell, root: Path, budget: str, overrides: dict[str, str], episodes: int) -> dict:
    """Train (or resume) one cell, or take the run adopted into it (``adopt.py``), then evaluate it; its result
    (also written to result.json)."""
    from ..evaluation import evaluate_policy
    from ..policy import load_policy

    folder = cell.folder(root)
    done = folder / RESULT
    if done.exists():
        return load_result(done)
    info = registry.get(cell.method)
    t0 = time.perf_counter()
    command = adopted_command(folder)
    if command is None:
        command = _train_cell(cell, root, budget, overrides)
    else:  # its budget is its own run's, named in its command
        budget, overrides = "adopted", {}
    if not (folder / "policy.json").exists():
        raise FspgenError(f"{cell.method} at {cell.legs} legs, seed {cell.seed} ended without a policy; see "
                          f"{folder.parent / f'seed{cell.seed}.log'}")
    policy = load_policy(folder / "policy.json")
    config = load_json_file(folder / "config.json", MAX_RESULT_BYTES, "config.json")
    ev = evaluate_policy(policy, episodes=episodes, progress=False)
    s_it, s_it_note = seconds_per_iteration(folder, info.batch_field, config)
    meta = policy.meta  # free-form (an adopted run's may hold anything): its numbers are kept only as numbers
    timing = timing_of(meta)
    cut = timing.get("cut")
    result = {"method": cell.method, "legs": cell.legs, "seed": cell.seed, "budget": budget,
              "overrides": overrides, "command": command,
              "wall_s": number_or_none(timing.get("wall_seconds")), "iterations": number_or_none(meta.get("iterations")),
              "time_to_walk_s": number_or_none(timing.get("time_to_walk_seconds")),
              "cut": cut if isinstance(cut, str) else None, "machine": trained_on(meta),
              "walked_at_env_steps": number_or_none(meta.get("walked_at_env_steps")),
              "s_per_iteration": s_it, "s_per_iteration_note": s_it_note,
              "env_steps": env_steps(folder) or number_or_none(meta.get("env_steps")),
              "ns_per_step_c": c_ns_per_step(policy),
              "train_and_eval_s": round(time.perf_counter() - t0, 1), **ev}
    replace_atomically(done, json.dumps(result, indent=2) + "\n")
    return result


def c_ns_per_step(policy) -> float | None:
    """ns per control step of the policy's C export (host gcc -O2), or None without gcc."""
    import shutil
    import tempfile

    from ..export import targets
    from ..export.lowering import lower
    from ..harness.recording import record

    if shutil.which("gcc") is None:
        return None
    obs, _ = record(policy, seeds=1)
    with tempfile.TemporaryDirectory(prefix="fspgen-exp-") as tmp:
        try:
            low = lower(policy) if hasattr(policy, "program") else None  # a network has nothing to lower
            return targets.get("c").time_per_step(policy, obs, 5, Path(tmp), low)
        except FspgenError:  # e.g. refused for float32: the table says "—"
            return None
