"""Runs trained apart from the grid, taken in as its cells: ``fspgen experiment --adopt RUN``.

A grid trains its cells itself, one budget for all. Some runs cannot be a grid's cell: a TD3 run of a million
environment steps trains for hours, is resumed across days and machines, and its replay buffer (the state a
resume needs) is too big to keep with the results. Adopting such a run copies its policy.json and metrics.csv
into the folder as the cell of its own method, legs and seed, with a record of where they came from; the grid
then evaluates it like a cell it trained, and its tables give the run's own command, work and machines (not the
grid's budget), so a table can hold it beside cells the grid trained and say which is which.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shlex
from pathlib import Path

from ..errors import FspgenError
from ..reading import load_json_file, table_text
from ..train import registry
from ..train.run_folder import STAGE_DONE, metrics_text, stage_folders
from ..writing import replace_atomically
from .cell import Cell

ADOPTED = "adopted.json"
"""The record an adopted cell keeps: where its run came from, the policy's digest, the run's command."""
MAX_RECORD_BYTES = 1 << 16

NOT_THE_RUN = ("output", "workers", "backend", "address", "checkpoint_every", "resume")
"""Settings of how a run was started, not of what it trained: left out of the command an adopted cell shows."""


def _run_files(run: Path) -> tuple[Path, Path | None]:
    """The policy file of ``run`` (a run folder, or a policy.json itself) and its metrics.csv, if it has one."""
    if run.is_dir():
        policy = run / "policy.json"
        metrics = run / "metrics.csv"
    else:
        policy, metrics = run, run.with_name("metrics.csv")
    if not policy.is_file():
        raise FspgenError(f"--adopt {run}: no policy.json there (name a run folder or its policy.json)")
    return policy, metrics if metrics.is_file() else None


def _words(value: object) -> str:
    """One setting's value as a command-line word that cannot break the table it is shown in."""
    return shlex.quote(table_text(value, 200))


def run_command(meta: dict, method: str, legs: int, seed: int) -> str:
    """The ``fspgen train`` command that trained the run, from its meta's settings: the flags whose value
    differs from the method's default at that leg count (a hand-written run's meta may hold anything; it is
    only shown, never run)."""
    from ..train import add_train_arguments, config_from_args

    parser = argparse.ArgumentParser(add_help=False)
    add_train_arguments(parser)
    default = config_from_args(parser.parse_args(["--method", method, "--legs", str(legs)])).resolved().settings()
    args = meta.get("args") if isinstance(meta.get("args"), dict) else {}
    words = [f"fspgen train --method {method} --legs {legs} --seed {seed}"]
    for name, value in list(args.items())[:200]:
        if name in NOT_THE_RUN or name in ("method", "legs", "seed") or name not in default:
            continue
        if value != default[name] and isinstance(value, (int, float, str, bool)):
            words.append(f"--{str(name).replace('_', '-')} {_words(value)}")
    return " ".join(words)


def cell_of(policy_meta: dict, legs: int, where: Path) -> Cell:
    """The grid cell a run belongs in: its own method, legs and seed, as its policy.json names them."""
    method, seed = policy_meta.get("method"), policy_meta.get("seed")
    if method not in registry.methods():
        raise FspgenError(f"--adopt {where}: its meta names no known method ({str(method)[:40]!r}); "
                          f"this version has: {', '.join(registry.methods())}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
        raise FspgenError(f"--adopt {where}: its meta names no seed (an integer from 0 to 2^32 - 1)")
    return Cell(method, legs, seed)


def adopt(run: Path, root: Path) -> Cell:
    """Copy the run at ``run`` into its cell of the experiment folder ``root`` (once: adopting the same policy
    again is a no-op), and return that cell. A cell the grid trained, or one adopted from another policy, is
    never overwritten."""
    from ..policy import parse_policy, read_policy_bytes

    policy_path, metrics_path = _run_files(run)
    data = read_policy_bytes(policy_path)  # read once: parsed here, copied as it is
    policy = parse_policy(data, str(policy_path))
    cell = cell_of(policy.meta, policy.legs, run)
    digest = hashlib.sha256(data).hexdigest()
    folder = cell.folder(root)
    record = folder / ADOPTED
    if record.exists():
        kept = load_json_file(record, MAX_RECORD_BYTES, ADOPTED)
        if isinstance(kept, dict) and kept.get("policy_sha256") == digest:
            return cell
        raise FspgenError(f"--adopt {run}: {folder} already holds another adopted run; adopt into another -o")
    if folder.exists() and any(folder.iterdir()):
        raise FspgenError(f"--adopt {run}: {folder} already holds a run the grid trained; adopt into another -o")
    stages = [] if metrics_path is None else _stages(policy_path.parent)  # refused before anything is written
    folder.mkdir(parents=True, exist_ok=True)
    if metrics_path is not None:
        replace_atomically(folder / "metrics.csv", metrics_text(metrics_path))
    for name, metrics in stages:
        (folder / name).mkdir(exist_ok=True)
        replace_atomically(folder / name / "metrics.csv", metrics)
        replace_atomically(folder / name / STAGE_DONE, "")
    replace_atomically(folder / "policy.json", data)
    args = policy.meta.get("args")  # the run's settings, where an experiment reads a trained cell's config.json
    replace_atomically(folder / "config.json", json.dumps(args if isinstance(args, dict) else {}, indent=2))
    command = run_command(policy.meta, cell.method, cell.legs, cell.seed)
    replace_atomically(record, json.dumps({"from": str(run.resolve()), "policy_sha256": digest,
                                           "command": command}, indent=2) + "\n")
    return cell


def _stages(run: Path) -> list[tuple[str, str]]:
    """The finished stages the run trained first (FSP's ``RUN/base`` law), by folder name, each with its
    metrics.csv's text: they come with the run, so that the cell's work, curve and wall time count them as a cell
    the grid trained does. A stage that is a symbolic link, or has no metrics, is refused: the cell would report
    less work than the run did."""
    stages = []
    for stage in stage_folders(run):
        metrics = stage / "metrics.csv"
        if stage.is_symlink() or metrics.is_symlink() or not metrics.is_file():
            raise FspgenError(f"--adopt: the run's stage {stage} is a symbolic link or has no metrics.csv; "
                              "adopt a run folder that holds its own files")
        stages.append((stage.name, metrics_text(metrics)))
    return stages


def adopted_command(folder: Path) -> str | None:
    """The command of the run adopted as the cell in ``folder``, marked as adopted, or None when the grid trains
    this cell itself."""
    record = folder / ADOPTED
    if not record.exists():
        return None
    kept = load_json_file(record, MAX_RECORD_BYTES, ADOPTED)
    if not isinstance(kept, dict) or not isinstance(kept.get("command"), str):
        raise FspgenError(f"{record}: not an adopted cell's record")
    return f"{kept['command'][:2000]}  # adopted: trained apart from this grid"
