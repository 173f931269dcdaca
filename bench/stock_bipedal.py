"""An exported 2-leg controller on gymnasium's own BipedalWalker-v3: the benchmark's return, falls, finish.

BipedalWalker-v3 counts as solved at a mean return of 300 over 100 episodes (its ``reward_threshold``),
with its torque charge and its 1600-step limit. This drives the stdlib Python export in EXPORT_DIR
(``fsp_policy.py``, as ``fspgen export --lang python`` writes it) on the stock env, unchanged: the
controller gets ``[0.0] + obs`` (fspgen's clock slot, which a Dim-X controller ignores: it keeps its own
clock from ``t``) and ``t`` = steps since reset. A fall is an episode the env ends with its -100 reward;
a finish is one that ends past the course's end.
Usage:
    python bench/stock_bipedal.py exports/fsp-dimx-legs2 [--episodes 100] [--seed 1000]
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from fspgen.spec import EVAL_SEED

SOLVED = 300.0


def load_controller(folder: Path):
    path = folder / "fsp_policy.py"
    if not path.is_file():
        raise SystemExit(f"{path}: not found; write it with fspgen export --lang python POLICY -o {folder}")
    spec = importlib.util.spec_from_file_location("exported_policy", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if module.ACT_DIM != 4:
        raise SystemExit(f"{path}: a {module.ACT_DIM // 2}-leg controller; BipedalWalker-v3 has 2 legs")
    return module


def episode(env, controller, seed: int) -> tuple[float, bool, bool, int]:
    """(return, fell, finished, steps) of one episode."""
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        action = np.asarray(controller.step(steps, [0.0, *map(float, obs)]), dtype=np.float32)
        obs, reward, terminated, truncated, _ = env.step(action)
        total += float(reward)
        steps += 1
        if terminated or truncated:
            fell = terminated and reward == -100.0
            return total, fell, terminated and not fell, steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("export_dir", type=Path)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=EVAL_SEED, help="first episode seed")
    args = ap.parse_args()
    if args.episodes < 1:
        raise SystemExit("--episodes must be at least 1")
    controller = load_controller(args.export_dir)
    env = gym.make("BipedalWalker-v3")
    rows = [episode(env, controller, args.seed + k) for k in range(args.episodes)]
    returns = np.array([r[0] for r in rows])
    falls = sum(r[1] for r in rows)
    finished = [r[3] for r in rows if r[2]]
    print(f"{args.export_dir} on BipedalWalker-v3, {args.episodes} episodes from seed {args.seed}:")
    print(f"  return {returns.mean():.1f} ± {returns.std():.1f} (solved: mean >= {SOLVED:g}; "
          f"{'solved' if returns.mean() >= SOLVED else 'not solved'})")
    print(f"  falls {falls}/{args.episodes}; finished {len(finished)}/{args.episodes}"
          + (f" in {np.mean(finished):.0f} steps on average" if finished else "")
          + f"; mean episode {np.mean([r[3] for r in rows]):.0f} steps")
    if not math.isfinite(returns.mean()):
        sys.exit(1)


if __name__ == "__main__":
    main()
