"""Figures 4–6 of the paper from an experiment's results (ours solid, the paper's dashed), the learning
curves of every cell (held-out distance over environment steps and over wall time: what a budget buys), size
against distance (fig 8), and GIFs."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import paper
from ..spec import EVAL_SEED

FIGURES = (("fig4_distance.png", "distance_mean", paper.TABLE_I, "distance in 1000 steps (m)", False),
           ("fig5_train_time.png", "s_per_iteration", paper.TABLE_II, "seconds per training iteration", True),
           ("fig6_inference.png", "ns_per_step_c", paper.TABLE_III, "ns per control step", True))


CURVES = "fig7_learning_curves.png"
SIZE = "fig8_size_distance.png"


def policy_size(result: dict) -> float | None:
    """A cell's size: tokens of its longest expression (symbolic), or its weights (a network)."""
    tokens = result.get("tokens")
    if isinstance(tokens, str):
        tokens = [int(t) for t in tokens.split("+") if t.strip().isdigit()]
    if tokens:
        return float(max(tokens))
    weights = result.get("weights")
    return float(weights) if weights not in (None, "") else None


def draw_size(points: list[dict], out: Path, name: str = SIZE) -> Path:
    """Size against distance, one point per cell (``label``, ``legs``, ``size``, ``distance``), each labelled
    with its leg count: how much controller each metre costs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = sorted({p["label"] for p in points})
    colors = _colors(plt, labels)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label in labels:
        mine = [p for p in points if p["label"] == label and p["size"] is not None]
        ax.scatter([p["size"] for p in mine], [p["distance"] for p in mine], color=colors[label],
                   label=paper.NAMES.get(label, label))
        for p in mine:
            ax.annotate(str(p["legs"]), (p["size"], p["distance"]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
    ax.set_xscale("log")
    ax.set_xlabel("size: tokens of the longest expression (networks: weights)")
    ax.set_ylabel("distance in 1000 steps (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return out / name


def _colors(plt, methods: list[str]) -> dict:
    return {m: plt.cm.tab10(i % 10) for i, m in enumerate(list(paper.NAMES) + [m for m in methods
                                                                             if m not in paper.NAMES])}


CURVE_AXES = (("steps", "environment steps"), ("minutes", "wall time (min, this machine)"))
"""fig7's two rows: the record against the work spent (the machine-free axis every method shares) and against
the wall time it took here."""


def draw_curves(results: list[dict], root: Path, out: Path) -> Path:
    """One column per leg count, one line per cell (a seed), a row per axis of ``CURVE_AXES``; the paper's
    Table I value as a dotted line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .grid import learning_curve

    methods = sorted({r["method"] for r in results})
    colors = _colors(plt, methods)
    legs = sorted({r["legs"] for r in results})
    fig, axes = plt.subplots(len(CURVE_AXES), len(legs), figsize=(4.2 * len(legs), 3.4 * len(CURVE_AXES)),
                             squeeze=False)
    for col, n in enumerate(legs):
        cells = sorted((r for r in results if r["legs"] == n), key=lambda r: (r["method"], r["seed"]))
        curves = [(r["method"], learning_curve(root / r["method"] / f"legs{n}" / f"seed{r['seed']}")) for r in cells]
        for row, (field, label) in enumerate(CURVE_AXES):
            ax = axes[row][col]
            for method, curve in curves:
                if curve.best:
                    name = paper.NAMES.get(method, method)
                    first = not any(line.get_label() == name for line in ax.lines)
                    ax.step(getattr(curve, field), curve.best, where="post", color=colors[method],
                            label=name if first else "_")
            if n in paper.TABLE_I.get("fsp-dimx", {}):
                ax.axhline(paper.TABLE_I["fsp-dimx"][n], color="k", ls=":", lw=1, label="paper, FSP w/ Dim-X")
            ax.set_title(f"{n} legs")
            ax.set_xlabel(label)
            ax.grid(True, alpha=0.3)
        axes[0][col].set_xscale("log")  # TD3's hundred thousands beside FSP's and ARS's millions
    for row in axes:
        row[0].set_ylabel("best held-out distance (m)")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / CURVES, dpi=110)
    plt.close(fig)
    return out / CURVES


def draw(results: list[dict], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = sorted({r["method"] for r in results})
    colors = _colors(plt, methods)
    paths = []
    for name, key, table, label, log_y in FIGURES:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        plotted: list[float] = []
        for m in methods:
            pts = sorted({r["legs"] for r in results if r["method"] == m})
            ys = [np.mean([r[key] for r in results if r["method"] == m and r["legs"] == n and r.get(key) is not None]
                          or [np.nan]) for n in pts]
            ax.plot(pts, ys, "o-", color=colors[m], label=f"{paper.NAMES.get(m, m)} (fspgen)")
            plotted += ys
        for m, row in table.items():
            if any(r["method"] == m for r in results):
                xs = [n for n, v in row.items() if v is not None]
                ax.plot(xs, [row[n] for n in xs], "--", color=colors[m], alpha=0.7, label=f"{paper.NAMES[m]} (paper)")
                plotted += [row[n] for n in xs]
        ax.set_xscale("log", base=2)
        ax.set_xticks(list(paper.LEGS), [str(n) for n in paper.LEGS])
        if log_y and any(v > 0 for v in plotted):  # no cell timed (no gcc, every cell adopted): a linear axis
            ax.set_yscale("log")
        ax.set_xlabel("number of legs")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        paths.append(out / name)
    sizes = [{"label": r["method"], "legs": r["legs"], "size": policy_size(r), "distance": r["distance_mean"]}
             for r in results]
    return paths + [draw_curves(results, out, out), draw_size(sizes, out)]


def gifs(results: list[dict], root: Path, out: Path, steps: int = 200) -> list[Path]:
    """One GIF per method, of its walker at the largest leg count run (seed with the longest walk)."""
    from ..envs.render import save_gif
    from ..policy import load_policy
    from ..rollout import rollout

    paths = []
    for m in sorted({r["method"] for r in results}):
        mine = [r for r in results if r["method"] == m]
        legs = max(r["legs"] for r in mine)
        best = max((r for r in mine if r["legs"] == legs), key=lambda r: r["distance_mean"])
        policy = load_policy(root / m / f"legs{legs}" / f"seed{best['seed']}" / "policy.json")
        frames: list = []
        rollout(policy.make_env(render_mode="rgb_array"), policy.act, seed=EVAL_SEED, steps=steps, frames=frames,
                frame_every=4)
        path = out / f"{m}_legs{legs}.gif"
        save_gif(frames, str(path))
        paths.append(path)
    return paths
