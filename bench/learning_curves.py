"""Learning curves in work, not time: best held-out distance against environment steps, one line per run folder.

The top row of ``fspgen experiment``'s fig7 (``fspgen.experiment.grid.learning_curve``), for run folders outside
a grid: the environment steps a run had consumed when its held-out record was set (every method's metrics.csv
has ``env_steps`` per row and ``best_validation_distance``), so TD3, FSP and ARS runs of any length and any
machine compare on one axis.

Usage:
    python bench/learning_curves.py RUN_DIR [RUN_DIR ...] -o docs/nn-curves.png [--bar 21.4]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from fspgen.errors import FspgenError
from fspgen.experiment.grid import learning_curve


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("-o", "--output", type=Path, required=True)
    ap.add_argument("--bar", type=float, help="a horizontal line, e.g. the paper's Table I distance")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for run in args.runs:
        if not (run / "metrics.csv").is_file():
            raise FspgenError(f"{run}: no metrics.csv; name a run folder (fspgen train -o)")
    curves = {run: learning_curve(run) for run in args.runs}
    if not any(c.steps for c in curves.values()):
        raise FspgenError("no run has a held-out record yet: nothing to plot")
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for run, c in curves.items():
        xs, ys = c.steps, c.best
        ax.step(xs, ys, where="post", label=str(run))  # a folder name alone (seed0) would not tell the runs apart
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
    from fspgen.errors import guarded

    raise SystemExit(guarded("learning_curves.py", main))
