"""What each leg of a policy does, in fspgen's walker: posture, swing, cadence, stride and what each motor spends.

A return on BipedalWalker-v3 is pace minus torque; a distance says nothing about how a gait gets it. This drives
a policy.json (symbolic or network) on held-out seeds and prints, per leg, the hip's mean angle (its posture:
a leg held forward as a prop reads far from 0) and its swing (the standard deviation), the knee's mean, the
share of steps in ground contact, and per joint the mean torque fraction (|action| clipped to 1) and the share
of saturated steps. For the gait: the period of the most swinging hip's angle (the cadence, in steps; a leg held
as a prop barely swings), the stride (distance per period) and the lag at which leg 1's hip best follows leg 0's
(half the cadence for an alternating gait).

Usage:
    python bench/gait_profile.py exports/fsp-dimx-legs2/policy.json [--episodes 3] [--seed 1000]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fspgen import spec
from fspgen.envs import MAX_EPISODE_STEPS
from fspgen.errors import FspgenError
from fspgen.policy import load_policy
from fspgen.rollout import SATURATED, rollout

HIP, KNEE, CONTACT = (spec.LEG_NAMES.index(name) for name in ("hip_angle", "knee_angle", "contact"))
WARM_UP = 100
"""Steps left out of the gait's statistics: the walker starts standing, and the first strides are not the gait."""


def dominant_period(signal: np.ndarray) -> float:
    """The period, in steps, of ``signal``: the first positive peak of its autocorrelation past its first zero
    crossing (a spectrum's largest bin can be a harmonic of the stride, and a gait's posture drifts slowly
    over an episode, which a global peak would pick)."""
    x = signal - signal.mean()
    if not np.any(x):
        return float("nan")
    ac = np.correlate(x, x, mode="full")[len(x) - 1:]
    below = np.flatnonzero(ac < 0)
    if below.size == 0:
        return float("nan")
    peaks = [i for i in range(int(below[0]) + 1, len(x) // 2 - 1)
             if ac[i] > 0 and ac[i] >= ac[i - 1] and ac[i] >= ac[i + 1]]
    return float(peaks[0]) if peaks else float("nan")


def best_lag(lead: np.ndarray, follow: np.ndarray, longest: int) -> tuple[int, float]:
    """(lag, correlation): the delay at which ``follow`` best repeats ``lead``."""
    scores = [(float(np.corrcoef(lead[:-lag], follow[lag:])[0, 1]), lag) for lag in range(1, longest)
              if np.std(lead[:-lag]) > 0 and np.std(follow[lag:]) > 0]
    corr, lag = max(scores, default=(float("nan"), 0))
    return lag, corr


def profile(path: Path, episodes: int, seed: int) -> dict:
    """Per-leg and per-joint figures over ``episodes`` recorded rollouts (from step ``WARM_UP`` on)."""
    policy = load_policy(path)
    env = policy.make_env(fresh_world=True)
    obs, act, distance, steps, periods, lags = [], [], [], [], [], []
    for k in range(episodes):
        ep = rollout(env, policy.act, seed=seed + k, steps=MAX_EPISODE_STEPS, record=True)
        distance.append(ep.distance)
        steps.append(ep.steps)
        if ep.steps <= 2 * WARM_UP:
            continue
        o, a = np.asarray(ep.observations)[WARM_UP:], np.asarray(ep.actions)[WARM_UP:]
        obs.append(o)
        act.append(a)
        hip = [o[:, spec.leg_start(leg) + HIP] for leg in range(policy.legs)]
        periods.append(dominant_period(max(hip, key=np.std)))
        lags.append(best_lag(hip[0], hip[1], int(2 * periods[-1]) + 2 if np.isfinite(periods[-1]) else WARM_UP))
    if not obs:
        raise FspgenError(f"{path}: every episode ended within {2 * WARM_UP} steps; no gait to profile")
    o, a = np.vstack(obs), np.clip(np.abs(np.vstack(act)), 0.0, 1.0)
    legs = []
    for leg in range(policy.legs):
        base, joints = spec.leg_start(leg), slice(spec.JOINTS_PER_LEG * leg, spec.JOINTS_PER_LEG * (leg + 1))
        legs.append({"hip_mean": float(o[:, base + HIP].mean()), "hip_swing": float(o[:, base + HIP].std()),
                     "knee_mean": float(o[:, base + KNEE].mean()), "contact": float(o[:, base + CONTACT].mean()),
                     "torque": a[:, joints].mean(axis=0).tolist(),
                     "saturated": (a[:, joints] >= SATURATED).mean(axis=0).tolist()})
    period = float(np.nanmedian(periods)) if np.isfinite(periods).any() else float("nan")
    metres_per_step = float(np.sum(distance) / np.sum(steps))
    return {"episodes": episodes, "distance_mean": float(np.mean(distance)), "legs": legs, "cadence": period,
            "stride": metres_per_step * period, "effort": float(a.mean()),
            "lag": (int(np.median([lag for lag, _ in lags])), float(np.mean([c for _, c in lags]))) if lags else None}


def report(path: Path, p: dict) -> str:
    lines = [f"{path}: {p['episodes']} episodes, {p['distance_mean']:.2f} m in {MAX_EPISODE_STEPS} steps, "
             f"mean torque fraction {p['effort']:.2f}",
             f"  cadence {p['cadence']:.0f} steps, stride {p['stride']:.2f} m"
             + (f", leg 1 follows leg 0 after {p['lag'][0]} steps (correlation {p['lag'][1]:.2f})" if p["lag"] else ""),
             "  leg  hip mean  hip swing  knee mean  contact  torque hip/knee  saturated hip/knee"]
    for i, leg in enumerate(p["legs"]):
        lines.append(f"  {i:3d}  {leg['hip_mean']:+8.2f}  {leg['hip_swing']:9.2f}  {leg['knee_mean']:+9.2f}  "
                     f"{leg['contact']:7.0%}  {leg['torque'][0]:7.2f} / {leg['torque'][1]:.2f}  "
                     f"{leg['saturated'][0]:9.0%} / {leg['saturated'][1]:.0%}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policy", type=Path)
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--seed", type=int, default=spec.EVAL_SEED, help="first episode seed")
    args = ap.parse_args()
    if args.episodes < 1:
        raise FspgenError("--episodes must be at least 1")
    print(report(args.policy, profile(args.policy, args.episodes, args.seed)))


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("gait_profile.py", main))
