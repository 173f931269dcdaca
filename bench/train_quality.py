"""Does `fspgen train` walk? The issue-12 grid: train with the defaults, evaluate 100 held-out episodes.

Every cell is run by ``fspgen experiment --methods fsp-dimx --legs N --seeds S --budget default``
(which runs ``fspgen train --method fsp-dimx --legs N --seed S`` with fspgen train's 20-minute budget,
exactly what a user runs) in ``OUT/fsp-dimx/legs<N>/seed<S>/``, then evaluates 100 episodes on seeds
1000…1099 (never used in training or selection). A finished cell has ``result.json`` and is not run
again; an interrupted one is resumed. The table compares with the paper's Table I and applies
issue 12's bar (≥ the paper's distance, ≤ 5 falls in 100); ``OUT/tables.md`` has the runner's tables.

Usage:
    python bench/train_quality.py                 # 3 seeds at 2, 4, 8, 16 legs; 1 seed at 32, 64, 128
    python bench/train_quality.py --quick         # 2 and 16 legs, seed 0, 5-minute budgets (< 15 min)
    python bench/train_quality.py --legs 2 --seeds 0 1 --time-budget 15 --out runs/exp-default
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from fspgen.paper import TABLE_I_FSP_DIMX

METHOD = "fsp-dimx"
GRID = {2: (0, 1, 2), 4: (0, 1, 2), 8: (0, 1, 2), 16: (0, 1, 2), 32: (0,), 64: (0,), 128: (0,)}


def fspgen(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fspgen.cli", *args], capture_output=True, text=True)


def run_cell(out: Path, legs: int, seed: int, budget: float | None, episodes: int) -> dict:
    """One cell through ``fspgen experiment`` (it skips a finished cell and resumes an interrupted one)."""
    args = ["experiment", "--methods", METHOD, "--legs", str(legs), "--seeds", str(seed), "--budget", "default",
            "--episodes", str(episodes), "--no-gifs", "-o", str(out)]
    if budget is not None:
        args += ["--set", f"time_budget={budget:g}"]
    r = fspgen(*args)
    if r.returncode != 0:
        raise SystemExit(f"fspgen {' '.join(args)} failed: {(r.stderr or r.stdout).strip().splitlines()[-1:]}")
    return cell_result(out / METHOD / f"legs{legs}" / f"seed{seed}")


def cell_result(folder: Path) -> dict:
    """The runner's result.json, with the time-to-walk from the cell's policy.json."""
    result = json.loads((folder / "result.json").read_text())
    meta = json.loads((folder / "policy.json").read_text())["meta"]
    return result | {"time_to_walk_s": meta.get("time_to_walk_seconds")}


def table(results: list[dict]) -> str:
    rows = ["| legs | seed | wall | time-to-walk | distance (100 ep.) | falls | paper | ≥ paper, ≤ 5 falls |",
            "|---:|---:|---:|---:|---:|---:|---:|:---:|"]
    for r in sorted(results, key=lambda r: (r["legs"], r["seed"])):
        paper = TABLE_I_FSP_DIMX[r["legs"]]
        ttw = f"{r['time_to_walk_s'] / 60:.1f} min" if r["time_to_walk_s"] is not None else "never"
        ok = r["distance_mean"] >= paper and r["falls"] <= 5 * r["episodes"] / 100
        rows.append(f"| {r['legs']} | {r['seed']} | {r['wall_s'] / 60:.1f} min | {ttw} | "
                    f"{r['distance_mean']:.2f} ± {r['distance_std']:.2f} | {r['falls']}/{r['episodes']} | "
                    f"{paper} | {'yes' if ok else 'no'} |")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--legs", type=int, nargs="+", help="leg counts (default: the whole grid)")
    ap.add_argument("--seeds", type=int, nargs="+", help="seeds (default: the grid's for each leg count)")
    ap.add_argument("--time-budget", type=float, help="minutes per run (default: the runner's default budget, "
                    "fspgen train's 20 minutes)")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--quick", action="store_true", help="2 and 16 legs, seed 0, 5 minutes each, 20 episodes")
    ap.add_argument("--out", default="runs/exp-default")
    args = ap.parse_args()
    if args.quick:
        args.legs, args.seeds, args.episodes = args.legs or [2, 16], args.seeds or [0], 20
        args.time_budget = args.time_budget or 5.0
    out = Path(args.out)
    cells = [(legs, seed) for legs in (args.legs or GRID) for seed in (args.seeds or GRID.get(legs, (0,)))]
    for legs, seed in cells:
        print(f"legs {legs}, seed {seed} ...", flush=True)
        run_cell(out, legs, seed, args.time_budget, args.episodes)
    results = [cell_result(p.parent) for p in sorted((out / METHOD).glob("legs*/seed*/result.json"))]
    print(table(results))


if __name__ == "__main__":
    main()
