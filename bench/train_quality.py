"""Does `fspgen train` walk? The issue-12 grid: train with the defaults, evaluate 100 held-out episodes.

Every cell is run by ``fspgen experiment --methods fsp-dimx --legs N --seeds S --budget default``
(which runs ``fspgen train --method fsp-dimx --legs N --seed S`` with fspgen train's budget, 30 minutes at
2 legs and 20 otherwise: exactly what a user runs) in ``OUT/fsp-dimx/legs<N>/seed<S>/``, then evaluates 100
episodes on seeds 1000…1099 (never used in training or selection). A finished cell has ``result.json`` and is not run
again; an interrupted one is resumed. The table compares with the paper's Table I and applies
the bar (≥ the paper's distance, ≤ 5 falls in 100); ``OUT/tables.md`` has the runner's tables.

Usage:
    python bench/train_quality.py                 # 3 seeds at 2, 4, 8, 16 legs; 1 seed at 32, 64, 128
    python bench/train_quality.py --quick         # 2 and 16 legs, seed 0, 5-minute budgets (< 15 min)
    python bench/train_quality.py --legs 2 --seeds 0 1 --time-budget 15 --out runs/exp-default
    python bench/train_quality.py --collect runs/grid-a runs/grid-b --out runs/quality   # assemble, then table

``--collect`` copies the finished cells of other runner folders (grids run side by side, or in earlier
revisions) into ``--out`` before the table is made; a cell in several of them is taken from the last one
named, and a cell already in ``--out`` is kept. Checkpoints are not copied (a finished cell needs none).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

from fspgen.errors import FspgenError
from fspgen.experiment.grid import timing_of
from fspgen.paper import TABLE_I_FSP_DIMX
from fspgen.spec import check_legs

METHOD = "fsp-dimx"
SOURCE = "collected_from.txt"
"""In a collected cell: the runner folder it was trained in (the table names it)."""
GRID = {2: (0, 1, 2), 4: (0, 1, 2), 8: (0, 1, 2), 16: (0, 1, 2), 32: (0,), 64: (0,), 128: (0,)}


def fspgen(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fspgen.cli", *args], capture_output=True, text=True)


def run_cell(out: Path, legs: int, seed: int, budget: str, episodes: int) -> dict:
    """One cell through ``fspgen experiment`` (it skips a finished cell and resumes an interrupted one)."""
    args = ["experiment", "--methods", METHOD, "--legs", str(legs), "--seeds", str(seed), "--budget", budget,
            "--episodes", str(episodes), "--no-gifs", "-o", str(out)]
    r = fspgen(*args)
    if r.returncode != 0:
        raise FspgenError(f"fspgen {' '.join(args)} failed: {(r.stderr or r.stdout).strip().splitlines()[-1:]}")
    return cell_result(out / METHOD / f"legs{legs}" / f"seed{seed}")


def cell_result(folder: Path) -> dict:
    """The runner's result.json, with the time-to-walk from the cell's policy.json."""
    result = json.loads((folder / "result.json").read_text())
    meta = json.loads((folder / "policy.json").read_text())["meta"]
    source = (folder / SOURCE).read_text().strip() if (folder / SOURCE).exists() else ""
    return result | {"time_to_walk_s": timing_of(meta).get("time_to_walk_seconds"), "source": source}


def collect(sources: list[Path], out: Path) -> list[str]:
    """Copy every finished cell of ``sources`` (runner folders) that ``out`` lacks; returns what was copied."""
    cells: dict[str, Path] = {}
    for src in sources:
        for result in sorted((src / METHOD).glob("legs*/seed*/result.json")):
            cells[f"{result.parent.parent.name}/{result.parent.name}"] = result.parent
    copied = []
    for name, folder in sorted(cells.items()):
        dest = out / METHOD / name
        if (dest / "result.json").exists():
            continue
        if dest.exists():  # an unfinished cell here: the finished one replaces it
            shutil.rmtree(dest)
        shutil.copytree(folder, dest, ignore=shutil.ignore_patterns("checkpoint.pt*"))
        (dest / SOURCE).write_text(f"{folder.parent.parent.parent}\n")
        log = folder.parent / f"{folder.name}.log"
        if log.exists():
            shutil.copyfile(log, dest.parent / log.name)
        copied.append(f"{name} from {folder.parent.parent.parent}")
    return copied


def table(results: list[dict]) -> str:
    rows = ["| legs | seed | wall | time-to-walk | distance (100 ep.) | falls | paper | ≥ paper, ≤ 5 falls | trained in |",
            "|---:|---:|---:|---:|---:|---:|---:|:---:|---|"]
    for r in sorted(results, key=lambda r: (r["legs"], r["seed"])):
        paper = TABLE_I_FSP_DIMX[r["legs"]]
        ttw = f"{r['time_to_walk_s'] / 60:.1f} min" if r["time_to_walk_s"] is not None else "never"
        ok = r["distance_mean"] >= paper and r["falls"] <= 5 * r["episodes"] / 100
        rows.append(f"| {r['legs']} | {r['seed']} | {r['wall_s'] / 60:.1f} min | {ttw} | "
                    f"{r['distance_mean']:.2f} ± {r['distance_std']:.2f} | {r['falls']}/{r['episodes']} | "
                    f"{paper} | {'yes' if ok else 'no'} | {r['source'] or 'here'} |")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--legs", type=int, nargs="+", help="leg counts (default: the whole grid)")
    ap.add_argument("--seeds", type=int, nargs="+", help="seeds (default: the grid's for each leg count)")
    ap.add_argument("--budget", default="default", help="the runner's work budget per cell (default: fspgen "
                    "train's own defaults)")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--quick", action="store_true", help="2 and 16 legs, seed 0, the smoke budget, 20 episodes")
    ap.add_argument("--out", default="runs/exp-default")
    ap.add_argument("--collect", nargs="+", type=Path, default=[], metavar="DIR",
                    help="first copy the finished cells of these runner folders into --out (the last named wins)")
    args = ap.parse_args()
    for n in args.legs:  # before any output: a bad count is refused, not half a table
        check_legs(n)
    if args.quick:
        args.legs, args.seeds, args.episodes = args.legs or [2, 16], args.seeds or [0], 20
        args.budget = "smoke"
    out = Path(args.out)
    for line in collect(args.collect, out):
        print(f"collected {line}")
    cells = [(legs, seed) for legs in (args.legs or GRID) for seed in (args.seeds or GRID.get(legs, (0,)))]
    for legs, seed in cells:
        print(f"legs {legs}, seed {seed} ...", flush=True)
        run_cell(out, legs, seed, args.budget, args.episodes)
    results = [cell_result(p.parent) for p in sorted((out / METHOD).glob("legs*/seed*/result.json"))]
    print(table(results))


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("train_quality.py", main))
