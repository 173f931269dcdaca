"""Seconds per FSP search iteration on the process pool vs Ray (1 and 2 actors, and a 2-node cluster).

The same first iterations of the same run (seed 0) are timed on each backend, so every backend
evaluates exactly the same policies; the difference is the backend's overhead. The "2 nodes" row
starts two Ray nodes on this machine (`ray start --head --num-cpus 1` and a worker joining it with
`--num-cpus 1`), then trains with `--address auto`: the cluster path, honestly simulated.

Usage:
    python bench/ray_scaling.py [--legs 4] [--batch-size 128] [--iterations 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fspgen.train import config_from_argv
from fspgen.train.backends import make_backend
from fspgen.train.fsp.trainer import FSPTrainer

RAY = str(Path(sys.executable).with_name("ray"))


def time_backend(args, kind: str, workers: int, address: str | None = None) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        trainer = FSPTrainer(config_from_argv(["--legs", str(args.legs), "--batch-size", str(args.batch_size),
                                               "--fit", "none", "--validate-episodes", "2", "-o", tmp]))
        backend = make_backend(workers, kind, address)
        trainer.evaluator.backend = trainer.held_out.backend = backend
        try:
            t0 = time.perf_counter()
            for _ in range(args.iterations):
                trainer.step()
            return (time.perf_counter() - t0) / args.iterations
        finally:
            backend.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--legs", type=int, default=4)
    ap.add_argument("--batch-size", type=int, default=128)
    ap.add_argument("--iterations", type=int, default=3)
    args = ap.parse_args()
    rows = [("process pool, 2 workers", time_backend(args, "pool", 2)),
            ("Ray local, 1 actor", time_backend(args, "ray", 1)),
            ("Ray local, 2 actors", time_backend(args, "ray", 2))]
    subprocess.run([RAY, "stop", "--force"], capture_output=True)
    head = subprocess.run([RAY, "start", "--head", "--num-cpus", "1", "--include-dashboard", "false"],
                          capture_output=True, text=True)
    try:
        if head.returncode == 0:
            subprocess.run([RAY, "start", "--address", "127.0.0.1:6379", "--num-cpus", "1"], capture_output=True)
            rows.append(("Ray cluster, 2 nodes x 1 CPU", time_backend(args, "ray", 2, "auto")))
        else:
            print(f"could not start a Ray head: {head.stderr.strip().splitlines()[-1:]}")
    finally:
        subprocess.run([RAY, "stop", "--force"], capture_output=True)
    pool = rows[0][1]
    print(f"{args.legs} legs, batch {args.batch_size}, mean of {args.iterations} search iterations (seed 0)")
    print("| backend | s / iteration | vs pool |\n|---|---:|---:|")
    for name, sec in rows:
        print(f"| {name} | {sec:.2f} | {sec - pool:+.2f} s ({sec / pool:.2f}x) |")


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("ray_scaling.py", main))
