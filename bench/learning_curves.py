"""Learning curves in work, not time: best held-out distance against environment steps, one line per run folder.

fig7 of ``fspgen experiment`` plots wall time, which is the machine's; this plots the environment steps a run
had consumed when its held-out record was set (every method's metrics.csv has ``env_steps`` per row and
``best_validation_distance``), so TD3, FSP and ARS runs of any length and any machine compare on one axis.

Usage:
    python bench/learning_curves.py RUN_DIR [RUN_DIR ...] -o docs/nn-curves.png [--bar 21.4]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path


def curve(run: Path) -> tuple[list[float], list[float]]:
    """(cumulative environment steps, best held-out distance) per metrics row that has a record."""
    xs, ys, steps = [], [], 0.0
    with (run / "metrics.csv").open(newline="") as f:
        for row in csv.DictReader(f):
            steps += float(row.get("env_steps") or 0)
            best = row.get("best_validation_distance", "")
            if best not in ("", None):
                xs.append(steps)
                ys.append(float(best))
    return xs, ys


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("-o", "--output", type=Path, required=True)
    ap.add_argument("--bar", type=float, help="a horizontal line, e.g. the paper's Table I distance")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for run in args.runs:
        xs, ys = curve(run)
        ax.step(xs, ys, where="post", label=run.name)
        print(f"{run}: {xs[-1]:,.0f} environment steps, best held-out {ys[-1]:.2f} m" if xs else f"{run}: no record")
    if args.bar is not None:
        ax.axhline(args.bar, color="k", ls=":", lw=1, label=f"{args.bar:g} m")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("best held-out distance (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    args.output.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.output, dpi=110)
    print(args.output)


if __name__ == "__main__":
    main()
