"""How hard is each leg count? The hand gait's distance and the share of random programs that walk.

For each leg count: the hand-written Dim-X gait (``fspgen.gaits``) over ``--episodes`` seeds, and
``--programs`` Dim-X programs sampled from the *untrained* generator (training defaults:
grouped input prior, lengths 4…30, alternating phases), each run for one 1000-step episode
(ended by a fall or a 100-step stall, as in training). Printed: the hand gait's distance, the
share of random programs past 10 m and past the paper's Table I value, and the best of them.

Usage:
    python bench/difficulty.py [--legs 2 4 8 16 32 64 128] [--programs 1000] [--episodes 10]
"""

from __future__ import annotations

import argparse
import tempfile

import numpy as np
import torch

from fspgen.dimx import phase_pattern
from fspgen.evaluation import evaluate_policy
from fspgen.gaits import hand_gait
from fspgen.paper import TABLE_I_FSP_DIMX
from fspgen.spec import check_legs
from fspgen.train import config_from_argv
from fspgen.train.backends import make_backend
from fspgen.train.evaluator import JointEvaluator
from fspgen.train.fsp.trainer import FSPTrainer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--legs", type=int, nargs="+", default=[2, 4, 8, 16, 32, 64, 128])
    ap.add_argument("--programs", type=int, default=1000)
    ap.add_argument("--episodes", type=int, default=10, help="hand-gait evaluation episodes")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    for n in args.legs:  # before any output: a bad count is refused, not half a table
        check_legs(n)
    backend = make_backend(0)
    print("| legs | hand gait (m) | random programs | > 10 m | > paper | best random (m) | paper |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    try:
        for legs in args.legs:
            hand = evaluate_policy(hand_gait(legs), episodes=args.episodes, progress=False)
            with tempfile.TemporaryDirectory() as tmp:
                trainer = FSPTrainer(config_from_argv(["--legs", str(legs), "-o", tmp,
                                                                "--seed", str(args.seed)]))
            with torch.no_grad():
                samples = trainer.generator.sample(args.programs, generator=torch.Generator().manual_seed(args.seed))
            seeds = tuple(int(s) for s in np.random.SeedSequence([args.seed, 9]).generate_state(1) % (2 ** 31))
            ev = JointEvaluator(trainer.spec, seeds, max_steps=1000, stall_steps=100, backend=backend)
            phases = phase_pattern("alternating", legs).tolist()
            dist = np.array([r.distance for r in ev.results(samples.tokens, [phases] * args.programs)])
            paper = TABLE_I_FSP_DIMX[legs]
            print(f"| {legs} | {hand['distance_mean']:.1f} ± {hand['distance_std']:.1f} "
                  f"({hand['falls']}/{hand['episodes']} falls) | {args.programs} | {np.mean(dist > 10):.1%} | "
                  f"{np.mean(dist > paper):.1%} | {dist.max():.1f} | {paper} |", flush=True)
    finally:
        backend.close()


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("difficulty.py", main))
