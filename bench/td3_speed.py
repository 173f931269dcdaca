"""Environment steps per second of TD3 after learning starts: Stable-Baselines3 (torch) against SBX (JAX).

Both run rl-zoo's BipedalWalker-v3 settings (``fspgen.train.nn.config.NNConfig``'s defaults: 400-300 MLPs,
batch 256, one gradient step per environment step) on fspgen's 2-leg walker, in this process, one thread.
Each engine first fills ``--warmup`` random steps (not timed), then learns ``--steps`` steps (timed): the
rate a long run holds, since past learning_starts every step is one gradient step.
Usage:
    OMP_NUM_THREADS=1 python bench/td3_speed.py [--steps 3000] [--warmup 1000] [--legs 2]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
os.environ.setdefault("JAX_PLATFORMS", "cpu")


def make_env(legs: int):
    from fspgen.envs import MultiLegWalker
    from fspgen.train.nn.config import NNConfig
    from fspgen.train.nn.trainer import _Walker

    c = NNConfig(legs=legs)
    return _Walker(MultiLegWalker(legs=legs, period=c.period, torque_cost=c.torque_cost), c.period, with_cos=False), c


def time_engine(name: str, legs: int, warmup: int, steps: int) -> float:
    env, c = make_env(legs)
    n_act = env.action_space.shape[0]
    if name == "sb3":
        import torch
        from stable_baselines3 import TD3
        from stable_baselines3.common.noise import NormalActionNoise

        torch.set_num_threads(1)
        extra = {"device": "cpu"}
    else:
        from sbx import TD3
        from stable_baselines3.common.noise import NormalActionNoise

        extra = {}
    model = TD3("MlpPolicy", env, learning_rate=c.learning_rate, buffer_size=c.buffer_size, learning_starts=warmup,
                batch_size=c.nn_batch_size, gamma=c.gamma, train_freq=c.train_freq, gradient_steps=c.gradient_steps,
                action_noise=NormalActionNoise(np.zeros(n_act), c.action_noise * np.ones(n_act)),
                policy_kwargs={"net_arch": c.widths()}, seed=0, verbose=0, **extra)
    model.learn(total_timesteps=warmup + 200, progress_bar=False)  # random steps, then the first (jit) updates
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps, reset_num_timesteps=False, progress_bar=False)
    return steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--warmup", type=int, default=1000)
    ap.add_argument("--legs", type=int, default=2)
    ap.add_argument("--engines", default="sb3,sbx")
    args = ap.parse_args()
    rates = {}
    for name in args.engines.split(","):
        rates[name] = time_engine(name, args.legs, args.warmup, args.steps)
        print(f"{name:4s} TD3, {args.legs} legs: {rates[name]:7.1f} env steps/s after learning starts "
              f"({1e6 / rates[name] / 3600:.2f} h per 1M steps)", flush=True)
    if {"sb3", "sbx"} <= set(rates):
        print(f"sbx / sb3: {rates['sbx'] / rates['sb3']:.2f}x")


if __name__ == "__main__":
    main()
