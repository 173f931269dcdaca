"""Environment steps per second of TD3 after learning starts: SBX (JAX) against Stable-Baselines3 (torch).

Both run as ``fspgen train --method nn`` runs them (``fspgen.train.nn.engines``: rl-zoo's BipedalWalker-v3
settings, 400-300 MLPs, batch 256, one gradient step per environment step) on fspgen's walker, in this process.
Each engine first fills ``--warmup`` random steps (not timed), then learns ``--steps`` steps (timed): the rate a
long run holds, since past learning_starts every step is one gradient step. Two rates per engine: per second of
wall time, and per CPU second of this process with all its threads counted; the second is the one that holds
on a machine whose cores are all busy (XLA may use a second core when one is idle).
Usage:
    OMP_NUM_THREADS=1 python bench/td3_speed.py [--steps 3000] [--warmup 1000] [--legs 2] [--dimx]
"""

from __future__ import annotations

import argparse
import dataclasses
import time


def time_engine(name: str, legs: int, dimx: bool, warmup: int, steps: int) -> tuple[float, float]:
    """(environment steps per wall second, per CPU second of this process)."""
    from fspgen.envs import MultiLegWalker
    from fspgen.train.nn.config import NNConfig
    from fspgen.train.nn.engines import engine_class
    from fspgen.train.nn.trainer import _phases, TD3Walker

    c = dataclasses.replace(NNConfig(legs=legs, dimx=dimx, engine=name), learning_starts=warmup)
    walker = TD3Walker(MultiLegWalker(legs=legs, period=c.period, torque_cost=c.torque_cost), c.period, with_cos=dimx)
    engine = engine_class(name)(c, walker, _phases(c.phases, legs) if dimx else None)
    engine.learn(warmup + 200)  # random steps, then the first (jit-compiled) updates
    t0, c0 = time.perf_counter(), time.process_time()
    engine.learn(steps)
    return steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--warmup", type=int, default=1000)
    ap.add_argument("--legs", type=int, default=2)
    ap.add_argument("--dimx", action="store_true", help="the shared leg actor (nn-dimx)")
    ap.add_argument("--engines", default="sb3,sbx")
    args = ap.parse_args()
    rates = {}
    for name in args.engines.split(","):
        wall, cpu = rates[name] = time_engine(name, args.legs, args.dimx, args.warmup, args.steps)
        print(f"{name:4s} TD3, {args.legs} legs{' dimx' if args.dimx else ''}: {wall:7.1f} env steps/s of wall "
              f"time ({1e6 / wall / 3600:.2f} h per 1M steps), {cpu:7.1f} per CPU second", flush=True)
    if {"sb3", "sbx"} <= set(rates):
        print(f"sbx / sb3: {rates['sbx'][0] / rates['sb3'][0]:.2f}x of wall time, "
              f"{rates['sbx'][1] / rates['sb3'][1]:.2f}x per CPU second")


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("td3_speed.py", main))
