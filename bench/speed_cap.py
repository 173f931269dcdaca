"""What limits a walker's speed? Joint speeds and action saturation along one episode of a policy.

The motors of every joint are speed-limited (BipedalWalker-v3: hip 4 rad/s, knee 6 rad/s; the
observation reports joint speed divided by that limit). If a fast gait's joints sit at |speed|
≈ 1 while its actions are saturated, the motor speed limit, not the controller, caps the distance.

Usage:
    python bench/speed_cap.py POLICY.json [--seed 1000]
"""

from __future__ import annotations

import argparse

import numpy as np

from fspgen import spec
from fspgen.policy import Policy
from fspgen.rollout import rollout


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("policy")
    ap.add_argument("--seed", type=int, default=1000)
    args = ap.parse_args()
    policy = Policy.load(args.policy)
    env = policy.make_env()
    ep = rollout(env, policy.act, seed=args.seed, record=True)
    obs, act = np.array(ep.observations), np.array(ep.actions)
    n = policy.legs
    legs = obs[:, spec.LEGS_START:spec.lidar_start(n)].reshape(len(obs), n, spec.LEG_DIM)
    hip_speed, knee_speed = np.abs(legs[:, :, 1]), np.abs(legs[:, :, 3])
    vx = obs[:, 3] / (0.3 * (600 / 30) / 50)  # obs[3] = 0.3 * vx * (VIEWPORT_W / SCALE) / FPS
    print(f"{n} legs, seed {args.seed}: {ep.distance:.1f} m in {ep.steps} steps, mean hull speed "
          f"{ep.distance / (ep.steps / 50):.2f} m/s (peak {vx.max():.2f} m/s)")
    print(f"actions saturated (|a| >= 1): hip {np.mean(np.abs(act[:, 0::2]) >= 1):.0%}, "
          f"knee {np.mean(np.abs(act[:, 1::2]) >= 1):.0%}")
    for name, s in (("hip", hip_speed), ("knee", knee_speed)):
        print(f"{name} |speed| / motor limit: median {np.median(s):.2f}, 90th percentile {np.percentile(s, 90):.2f}, "
              f"share of steps >= 0.95: {np.mean(s >= 0.95):.0%}")


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("speed_cap.py", main))
