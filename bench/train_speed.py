"""Seconds per FSP w/ Dim-X training iteration, 2…128 legs (the paper's Table II measure).

Each row is a fresh run (untrained generator, so the sampled policies are as varied and as
bad as at the start of training), ``--iterations`` iterations of ``--batch-size`` policies
with the training defaults (N_E episodes of at most ``--episode-steps`` steps, episodes end on
a fall or a 100-step stall, held-out validation of the batch leaders). Printed: seconds per
iteration, environment steps per iteration and per second, evaluator cache hit rate, and the
paper's seconds per iteration at batch 1000 for comparison.
Usage:
    python bench/train_speed.py [--legs 2 4 8 16 32 64 128] [--batch-size 1000] [--iterations 2]
"""

import argparse
import tempfile
import time

from fspgen.spec import check_legs
from fspgen.train import config_from_argv
from fspgen.train.backends import make_backend
from fspgen.train.fsp.trainer import FSPTrainer

# Table II of the paper, FSP w/ Dim-X, seconds per iteration at batch 1000
PAPER_S_PER_IT = {2: 193.9, 4: 304.8, 8: 959.3, 16: 1679.0, 32: 2422.5, 64: 3568.7, 128: 8135.7}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--legs", type=int, nargs="+", default=[2, 4, 8, 16, 32, 64, 128])
    ap.add_argument("--batch-size", type=int, default=1000)
    ap.add_argument("--iterations", type=int, default=2)
    ap.add_argument("--workers", type=int, default=0)
    args = ap.parse_args()
    for n in args.legs:  # before any output: a bad count is refused, not half a table
        check_legs(n)
    backend = make_backend(args.workers)
    print(f"FSP w/ Dim-X, batch {args.batch_size}, {args.iterations} iterations per leg count, "
          f"{getattr(backend, 'workers', 1)} worker(s)")
    print(f"{'legs':>5s} {'s/iter':>8s} {'steps/iter':>11s} {'steps/s':>8s} {'cache hits':>10s} "
          f"{'paper s/iter':>12s} {'speed-up':>9s}")
    try:
        for legs in args.legs:
            with tempfile.TemporaryDirectory() as tmp:
                # the paper's iteration (sample, evaluate, update); the constant fit's ARS steps are timed
                # separately in metrics.csv (phase "polish") and would hide the batch's cost here
                targs = config_from_argv(["--legs", str(legs), "--batch-size", str(args.batch_size),
                                                   "--fit", "none", "-o", tmp])
                trainer = FSPTrainer(targs)
                trainer.evaluator.backend = trainer.held_out.backend = backend
                t0 = time.perf_counter()
                rows = [trainer.step() for _ in range(args.iterations)]
                sec = (time.perf_counter() - t0) / args.iterations
            steps = sum(r["env_steps"] for r in rows) / args.iterations
            hits = sum(r["cache_hits"] for r in rows) / (args.iterations * args.batch_size)
            paper = PAPER_S_PER_IT.get(legs)
            ratio = f"{paper / sec:8.0f}x" if paper and args.batch_size == 1000 else f"{'-':>9s}"
            print(f"{legs:5d} {sec:8.1f} {steps:11.0f} {steps / sec:8.0f} {hits:10.1%} "
                  f"{paper if paper else '-':>12} {ratio}", flush=True)
    finally:
        backend.close()


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("train_speed.py", main))
