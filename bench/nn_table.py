"""Table III on equal footing: ns per control step of the TD3 actor (torch, batch 1), its C and
Python exports, and the symbolic controller's C export, at 2…128 legs, in one run on one machine.

The networks are rl-zoo's [400, 300] actors (random weights: the timing does not depend on the
values), on the global observation (`nn`) and shared by every leg (`nn-dimx`); the symbolic row is
the hand-written Dim-X gait, and the last columns the trained zoo policy of ``exports/`` (C at gcc -O2 with
libm, and ``--math simd`` at -O3 -march=native) against the global actor in torch. Flash is the network's float32 weights. The stdlib Python export of a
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
from fspgen.harness.recording import record
from fspgen.host import describe as machine
from fspgen.nn_policy import NNPolicy
from fspgen.shipped import zoo_policies
from fspgen.spec import check_legs

ROOT = Path(__file__).resolve().parents[1]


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
    for n in args.legs:  # before any output: a bad count is refused, not half a table
        check_legs(n)
    c, py = targets.get("c"), targets.get("python")
    print(f"machine: {machine()}")
    zoo = {p.legs: p for p in zoo_policies(ROOT).values()}
    print("| legs | symbolic C (ns) | nn: torch | nn: C | nn: Python | nn flash | nn-dimx: torch | nn-dimx: C "
          "| nn-dimx: Python | nn-dimx flash | torch nn / symbolic C | torch nn-dimx / symbolic C "
          "| zoo C -O2 | zoo C simd | torch nn / zoo C -O2 | torch nn / zoo C simd |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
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
                if not dimx:
                    nn_torch = torch_ns  # the global actor: what the zoo columns are compared with
                c_ns = c.time_per_step(net, obs, max(1, args.repeats // 2), Path(tmp) / f"n{dimx}", None)
                py_ns = py.time_per_step(net, obs[:args.python_steps], 1, Path(tmp) / f"p{dimx}", None)
                row += [f"{torch_ns:,.0f}", f"{c_ns:,.0f}", f"{py_ns:,.0f}", f"{4 * net.parameters / 1024:,.0f} KB"]
                ratios.append(f"{torch_ns / sym:,.0f}×")
            if legs in zoo:  # the trained controller of exports/, on its own recorded steps
                zoo_obs, _ = record(zoo[legs], seeds=1, steps=300)
                low = lower(zoo[legs])
                libm = c.time_per_step(zoo[legs], zoo_obs, args.repeats, Path(tmp) / "z", low)
                simd = c.time_per_step(zoo[legs], zoo_obs, args.repeats, Path(tmp) / "zs", low, math="simd")
                ratios += [f"{libm:,.1f}", f"{simd:,.1f}", f"{nn_torch / libm:,.0f}×", f"{nn_torch / simd:,.0f}×"]
            else:
                ratios += ["-"] * 4
        print(f"| {legs} | " + " | ".join(row + ratios) + " |", flush=True)


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("nn_table.py", main))
