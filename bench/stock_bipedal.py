"""An exported 2-leg controller on gymnasium's own BipedalWalker-v3: the benchmark's return, falls, finish.

BipedalWalker-v3 counts as solved at a mean return of 300 over 100 episodes (its ``reward_threshold``),
with its torque charge and its 1600-step limit. This drives the stdlib Python export in EXPORT_DIR
(``fsp_policy.py``, as ``fspgen export --lang python`` writes it) on the stock env, unchanged: the
controller gets ``[clock] + obs`` with the clock fspgen's walker puts in that slot (sin(omega * t), the
export's ``PERIOD``; a Dim-X controller ignores it and keeps its own per-leg clocks from ``t``, a global
policy or network reads it) and ``t`` = steps since reset. The export may be a symbolic policy's or a
network's. A fall is an episode the env ends with its -100 reward;
a finish is one that ends past the course's end.
``--torque-scale 1,0.8,0.6`` measures how much torque the gait needs: each action times the factor (the
env's motors take |action| as the torque fraction), one row per factor.
Usage:
    python bench/stock_bipedal.py exports/fsp-dimx-legs2 [--episodes 100] [--seed 1000] [--torque-scale 1,0.8]
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from fspgen.errors import FspgenError
from fspgen.spec import EVAL_SEED, clock

SOLVED = 300.0
STOCK_HELP = ("gymnasium's `BipedalWalker-v3` (its return with the torque charge, 1600 steps; "
              "`python bench/stock_bipedal.py EXPORT_DIR`, 100 episodes from seed 1000)")


def load_controller(folder: Path):
    path = folder / "fsp_policy.py"
    if not path.is_file():
        raise FspgenError(f"{path}: not found; write it with fspgen export --lang python POLICY -o {folder}")
    spec = importlib.util.spec_from_file_location("exported_policy", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if module.ACT_DIM != 4:
        raise FspgenError(f"{path}: a {module.ACT_DIM // 2}-leg controller; BipedalWalker-v3 has 2 legs")
    return module


TORQUE_CHARGE = 0.00035 * 80.0
"""BipedalWalker-v3's charge per unit of |action| per motor per step (0.00035 * MOTORS_TORQUE)."""


def episode(env, controller, seed: int) -> tuple[float, bool, bool, int, float, float]:
    """(return, fell, finished, steps, mean |action|, fraction of saturated actions) of one episode."""
    obs, _ = env.reset(seed=seed)
    total, steps, effort, saturated = 0.0, 0, 0.0, 0
    while True:
        action = np.asarray(controller.step(steps, [clock(steps, controller.PERIOD), *map(float, obs)]),
                            dtype=np.float32)
        effort += float(np.abs(action).mean())
        saturated += int(np.sum(np.abs(action) >= 0.99))
        obs, reward, terminated, truncated, _ = env.step(action)
        total += float(reward)
        steps += 1
        if terminated or truncated:
            fell = terminated and reward == -100.0
            return total, fell, terminated and not fell, steps, effort / steps, saturated / (4 * steps)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("export_dir", type=Path)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=EVAL_SEED, help="first episode seed")
    ap.add_argument("--torque-scale", default="1", help="comma-separated factors on every action (default 1)")
    args = ap.parse_args()
    if args.episodes < 1:
        raise FspgenError("--episodes must be at least 1")
    try:
        scales = [float(v) for v in args.torque_scale.split(",")]
    except ValueError:
        raise FspgenError(f"--torque-scale: {args.torque_scale!r} is not a list of numbers") from None
    print(f"{args.export_dir} on BipedalWalker-v3, {args.episodes} episodes from seed {args.seed}:")
    for scale in scales:
        m = measure(args.export_dir, args.episodes, args.seed, scale)
        print(f"  {'' if scales == [1.0] else f'actions x {scale:g}: '}{summary(m)}", flush=True)
        if not math.isfinite(m["return_mean"]):
            sys.exit(1)


class Reference:
    """A policy.json through fspgen's own evaluator (numpy), with the export's ``step`` interface.

    For a network: the stdlib Python export multiplies ~130k weights a step in pure Python (~15 ms), so 100
    stock episodes would take half an hour; ``fspgen verify`` shows the exports act as this reference does."""

    def __init__(self, path: Path) -> None:
        from fspgen.policy import load_policy

        self.policy = load_policy(path)
        self.PERIOD = self.policy.period

    def step(self, t: int, obs: list[float]) -> list[float]:
        return self.policy.act(np.asarray(obs, dtype=np.float64), t).tolist()


class Scaled:
    """A controller whose every action is multiplied by ``scale``."""

    def __init__(self, controller, scale: float) -> None:
        self.controller, self.scale = controller, scale
        self.PERIOD = controller.PERIOD

    def step(self, t: int, obs: list[float]) -> list[float]:
        return [self.scale * a for a in self.controller.step(t, obs)]


def measure(export_dir: Path, episodes: int = 100, seed: int = EVAL_SEED, scale: float = 1.0,
            reference: bool = False) -> dict:
    """The benchmark's figures of the Python export in ``export_dir`` (``reference``: of its policy.json through
    fspgen's evaluator): return, falls, finishes, steps."""
    controller = Reference(export_dir / "policy.json") if reference else load_controller(export_dir)
    if scale != 1.0:
        controller = Scaled(controller, scale)
    env = gym.make("BipedalWalker-v3")
    rows = [episode(env, controller, seed + k) for k in range(episodes)]
    returns = np.array([r[0] for r in rows])
    finished = [r[3] for r in rows if r[2]]
    return {"episodes": episodes, "return_mean": float(returns.mean()), "return_std": float(returns.std()),
            "falls": int(sum(r[1] for r in rows)), "finished": len(finished),
            "finish_steps": float(np.mean(finished)) if finished else None,
            "mean_steps": float(np.mean([r[3] for r in rows])), "effort": float(np.mean([r[4] for r in rows])),
            "saturated": float(np.mean([r[5] for r in rows])),
            "torque_charge": float(np.mean([TORQUE_CHARGE * 4 * r[4] * r[3] for r in rows]))}


def summary(m: dict) -> str:
    """One line: return (and whether that solves it), falls, finishes."""
    verdict = "solved" if m["return_mean"] >= SOLVED else "not solved"
    return (f"return {m['return_mean']:.1f} ± {m['return_std']:.1f} (solved: mean >= {SOLVED:g}; {verdict}); "
            f"falls {m['falls']}/{m['episodes']}; finished {m['finished']}/{m['episodes']}"
            + (f" in {m['finish_steps']:.0f} steps on average" if m["finish_steps"] else "")
            + f"; mean episode {m['mean_steps']:.0f} steps; mean |action| {m['effort']:.2f}, "
            f"{m['saturated']:.0%} of actions saturated, torque charge {m['torque_charge']:.0f} an episode")


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("stock_bipedal.py", main))
