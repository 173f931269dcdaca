"""Figures 4–6 of the paper from an experiment's results (ours solid, the paper's dashed), and GIFs."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import paper

FIGURES = (("fig4_distance.png", "distance_mean", paper.TABLE_I, "distance in 1000 steps (m)", False),
           ("fig5_train_time.png", "s_per_iteration", paper.TABLE_II, "seconds per training iteration", True),
           ("fig6_inference.png", "ns_per_step_c", paper.TABLE_III, "ns per control step", True))


def draw(results: list[dict], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = sorted({r["method"] for r in results})
    colors = {m: plt.cm.tab10(i % 10) for i, m in enumerate(list(paper.NAMES) + [m for m in methods
                                                                               if m not in paper.NAMES])}
    paths = []
    for name, key, table, label, log_y in FIGURES:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for m in methods:
            pts = sorted({r["legs"] for r in results if r["method"] == m})
            ys = [np.mean([r[key] for r in results if r["method"] == m and r["legs"] == n and r.get(key) is not None]
                          or [np.nan]) for n in pts]
            ax.plot(pts, ys, "o-", color=colors[m], label=f"{paper.NAMES.get(m, m)} (fspgen)")
        for m, row in table.items():
            if any(r["method"] == m for r in results):
                xs = [n for n, v in row.items() if v is not None]
                ax.plot(xs, [row[n] for n in xs], "--", color=colors[m], alpha=0.7, label=f"{paper.NAMES[m]} (paper)")
        ax.set_xscale("log", base=2)
        ax.set_xticks(list(paper.LEGS), [str(n) for n in paper.LEGS])
        if log_y:
            ax.set_yscale("log")
        ax.set_xlabel("number of legs")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        paths.append(out / name)
    return paths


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
        rollout(policy.make_env(render_mode="rgb_array"), policy.act, seed=1000, steps=steps, frames=frames,
                frame_every=4)
        path = out / f"{m}_legs{legs}.gif"
        save_gif(frames, str(path))
        paths.append(path)
    return paths
