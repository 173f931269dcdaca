"""Table III on equal footing: ns per control step of the TD3 actor (torch, batch 1), its C and
Python exports, and the symbolic controller's C export, at 2…128 legs, in one run on one machine.

The networks are rl-zoo's [400, 300] actors (random weights: the timing does not depend on the
values), on the global observation (`nn`) and shared by every leg (`nn-dimx`); the symbolic row is
the hand-written Dim-X gait. Flash is the network's float32 weights. The stdlib Python export of a
network is pure-Python loops (~0.1 µs a multiply-add), so it is timed on the first ``--python-steps``
recorded steps only.

Usage:
    python bench/nn_table.py [--legs 2 4 8 16 32 64 128] [--repeats 5]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from fspgen import spec
from fspgen.export import targets
from fspgen.export.lowering import lower
from fspgen.gaits import hand_gait
from fspgen.harness.bench import torch_actor_ns
from fspgen.harness.recording import machine, record
from fspgen.nn_policy import NNPolicy


def actor(legs: int, dimx: bool, widths=(400, 300)) -> NNPolicy:
    rng = np.random.default_rng(legs)
    sizes = [spec.LEG_OBS_DIM if dimx else spec.obs_dim(legs), *widths,
             spec.LEG_ACT_DIM if dimx else spec.act_dim(legs)]
    w = [rng.normal(0, 1 / np.sqrt(a), (b, a)).astype(np.float32).astype(np.float64) for a, b in zip(sizes, sizes[1:])]
    b = [np.zeros(n) for n in sizes[1:]]
    return NNPolicy(legs=legs, weights=w, biases=b, dimx=dimx, phases=[0.0, np.pi] * (legs // 2) if dimx else None)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--legs", type=int, nargs="+", default=[2, 4, 8, 16, 32, 64, 128])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--python-steps", type=int, default=3, help="recorded steps the Python exports are timed on")
    args = ap.parse_args()
    c, py = targets.get("c"), targets.get("python")
    print(f"machine: {machine()}")
    print("| legs | symbolic C (ns) | nn: torch | nn: C | nn: Python | nn flash | nn-dimx: torch | nn-dimx: C "
          "| nn-dimx: Python | nn-dimx flash | torch nn / symbolic C | torch nn-dimx / symbolic C |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for legs in args.legs:
        gait = hand_gait(legs)
        obs, _ = record(gait, seeds=1, steps=300)
        with tempfile.TemporaryDirectory() as tmp:
            sym = c.time_per_step(gait, obs, args.repeats, Path(tmp) / "s", lower(gait))
            row = [f"{sym:.1f}"]
            ratios = []
            for dimx in (False, True):
                net = actor(legs, dimx)
                torch_ns = torch_actor_ns(net, obs, args.repeats)
                c_ns = c.time_per_step(net, obs, max(1, args.repeats // 2), Path(tmp) / f"n{dimx}", None)
                py_ns = py.time_per_step(net, obs[:args.python_steps], 1, Path(tmp) / f"p{dimx}", None)
                row += [f"{torch_ns:,.0f}", f"{c_ns:,.0f}", f"{py_ns:,.0f}", f"{4 * net.parameters / 1024:,.0f} KB"]
                ratios.append(f"{torch_ns / sym:,.0f}×")
        print(f"| {legs} | " + " | ".join(row + ratios) + " |", flush=True)


if __name__ == "__main__":
    main()
