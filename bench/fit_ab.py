"""Constant fitting alone, on fixed structures: how far do ARS and CMA-ES get, and from where?

The experiments behind the A/B table of docs/notebook.md: a structure is parametrised as in
``fspgen/train/fitting.py`` (its constants, a gain on every input leaf, an output gain) and its
parameters tuned on real 1000-step rollouts (one fresh terrain seed per step, shared by the
step's candidates); every 10 steps (ARS) or 5 generations (CMA-ES) the current parameters run on
4 held-out seeds. Prints the held-out distance, fall rate and return over wall time.

Structures: ``hand`` (the hand-written gait, 7 constants), ``linear20`` / ``linear10`` (a sum
of all 20 / the first 10 leg-centric inputs, weights from 0), ``hand+linear`` (the hand gait plus
a zero-initialised linear law over all 20 inputs, noise scaled by each input's spread).

Usage:
    python bench/fit_ab.py --legs 2 --minutes 4 --structure linear20 --objective progress30
    python bench/fit_ab.py --structure hand --optimizer cma --objective walk   # needs `pip install cma`
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fspgen.dimx import DimX, phase_pattern
from fspgen.gaits import HIP, KNEE, hand_gait
from fspgen.rollout import rollout
from fspgen.train.evaluator import EnvSpec, JointEvaluator, ProcessBackend, Result
from fspgen.train.fitting import ARSConfig, ARSFitter, instantiate, parametrize

OBJECTIVES = {
    "walk": lambda r: r.distance * (1 - 0.5 * r.falls),    # fspgen train --objective walk
    "progress30": lambda r: r.ret + 70 * r.falls,          # the env's return with a fall costing 30, not 100
    "return": lambda r: r.ret,
}


def linear(base: list[str], inputs: range) -> list[str]:
    expr = list(base)
    for i in inputs:
        expr = ["add", *expr, f"s{i}"]
    return expr


def input_spread(legs: int) -> np.ndarray:
    """Std of each leg-centric input along hand-gait rollouts (floor 0.02)."""
    policy = hand_gait(legs)
    env = policy.make_env()
    obs = [o for seed in (1, 2) for o in rollout(env, policy.act, seed=seed, steps=300, record=True).observations]
    dimx = DimX(legs, env.period, policy.phases)
    return np.maximum(np.concatenate([dimx.leg_obs(o, 0) for o in obs]).std(0), 0.02)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--legs", type=int, default=2)
    ap.add_argument("--minutes", type=float, default=4.0)
    ap.add_argument("--structure", choices=("hand", "linear20", "linear10", "hand+linear"), default="hand")
    ap.add_argument("--optimizer", choices=("ars", "cma"), default="ars")
    ap.add_argument("--objective", choices=tuple(OBJECTIVES), default="walk")
    ap.add_argument("--directions", type=int, default=8)
    ap.add_argument("--keep", type=int, default=4)
    ap.add_argument("--step-size", type=float, default=0.05)
    ap.add_argument("--noise", type=float, default=0.05)
    ap.add_argument("--popsize", type=int, default=12, help="CMA-ES population")
    ap.add_argument("--episodes", type=int, default=1, help="episodes per candidate")
    args = ap.parse_args()

    zero_init: list[int] = []
    if args.structure == "hand":
        template, theta = parametrize([HIP, KNEE])
    elif args.structure.startswith("linear"):
        n = int(args.structure[6:])
        template, theta = parametrize([linear(["s0"], range(1, n))] * 2, output_gain=False)
        zero_init = list(range(theta.size))
    else:
        template, theta = parametrize([linear(HIP, range(20)), linear(KNEE, range(20))], output_gain=False)
        for expr in template:
            zero_init += [t for t in expr if isinstance(t, int)][-20:]
    scale = np.maximum(1.0, np.abs(theta))
    if args.structure == "hand+linear":
        spread = input_spread(args.legs)
        for k, slot in enumerate(zero_init):
            scale[slot] = 1.0 / spread[k % 20]
    theta[zero_init] = 0.0

    spec = EnvSpec(args.legs, 60, "per_pair")
    phases = phase_pattern("alternating", args.legs).tolist()
    backend = ProcessBackend(2)
    rng = np.random.default_rng(0)
    score_of = OBJECTIVES[args.objective]

    def score(policies: list, step: int) -> np.ndarray:
        seeds = tuple(int(s) for s in rng.integers(2 ** 31, size=args.episodes))
        ev = JointEvaluator(spec, seeds, max_steps=1000, stall_steps=100, backend=backend)
        return np.array([score_of(r) for r in ev.results(policies, [phases] * len(policies))])

    held_out = JointEvaluator(spec, (11, 12, 13, 14), max_steps=1000, stall_steps=100, backend=backend)

    def report(t0: float, step: int, policy: list) -> None:
        r: Result = held_out.results([policy], [phases])[0]
        print(f"{time.time() - t0:6.0f} s  step {step:4d}  held-out distance {r.distance:6.2f} m  "
              f"falls {r.falls:.2f}  return {r.ret:7.1f}", flush=True)

    t0 = time.time()
    try:
        if args.optimizer == "ars":
            fitter = ARSFitter(template, theta, ARSConfig(args.directions, args.keep, args.step_size, args.noise), 0)
            fitter.scale = scale
            while time.time() - t0 < args.minutes * 60:
                fitter.step(score)
                if fitter.steps % 10 == 0:
                    report(t0, fitter.steps, fitter.policy())
        else:
            import cma

            es = cma.CMAEvolutionStrategy(np.zeros_like(theta), 0.3,
                                          {"popsize": args.popsize, "seed": 1, "verbose": -9})
            gen = 0
            while time.time() - t0 < args.minutes * 60:
                xs = es.ask()
                pols = [instantiate(template, theta + scale * np.asarray(x)) for x in xs]
                es.tell(xs, (-score(pols, gen)).tolist())
                gen += 1
                if gen % 5 == 0:
                    report(t0, gen, instantiate(template, theta + scale * es.mean))
    finally:
        backend.close()


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("fit_ab.py", main))
