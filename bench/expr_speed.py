"""µs per policy-step of the expression evaluators for expression lengths 5…30.

One "policy-step" evaluates a 2-expression Dim-X policy on one walker's leg
observations (legs rows of 20 inputs). Compared: the naive recursive
interpreter (row by row), the vectorised tree walker, and the compiled
callables (numpy over all rows; math, row by row). Usage:
    python bench/expr_speed.py [--legs 4]
"""

import argparse
import time

import numpy as np
import torch

from fspgen.symbolic import Library, Program, compile_program, evaluate, interpret
from fspgen.train.generator import GeneratorConfig, PolicyGenerator


def programs_of_length(n: int, count: int = 20) -> list[Program]:
    torch.manual_seed(n)
    gen = PolicyGenerator(Library(n_inputs=20), 2, GeneratorConfig(min_len=n, max_len=n, soft_scale=0))
    return [Program.from_lists(p, 20) for p in gen.sample(count).tokens]


def per_call_us(fn, reps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(reps):
        fn()
    return (time.perf_counter() - t0) / reps * 1e6


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--legs", type=int, default=4)
    args = ap.parse_args()
    X = np.random.default_rng(0).normal(size=(args.legs, 20))
    rows = [list(r) for r in X]
    print(f"{args.legs} legs (rows) per policy-step; median over 20 sampled policies per length")
    print(f"{'length':>6s} {'naive':>9s} {'tree/np':>9s} {'compiled np':>12s} {'compiled math':>14s} {'best speed-up':>14s}")
    for n in (5, 10, 15, 20, 25, 30):
        res = {k: [] for k in ("naive", "tree", "np", "math")}
        for p in programs_of_length(n):
            f_np, f_math = compile_program(p, "numpy"), compile_program(p, "math")
            res["naive"].append(per_call_us(lambda: [[interpret(t, r) for t in p.trees] for r in rows], 200))
            res["tree"].append(per_call_us(lambda: evaluate(p, X), 200))
            res["np"].append(per_call_us(lambda: f_np(X), 500))
            res["math"].append(per_call_us(lambda: [f_math(r) for r in rows], 500))
        med = {k: float(np.median(v)) for k, v in res.items()}
        best = min(med["np"], med["math"])
        print(f"{n:6d} {med['naive']:9.1f} {med['tree']:9.1f} {med['np']:12.1f} {med['math']:14.1f} "
              f"{med['naive'] / best:13.1f}x")


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("expr_speed.py", main))
