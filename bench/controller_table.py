"""The README's controller tables for the hand-written Dim-X gait, 2…128 legs.

1. ns per control step (the paper's Table III measure) for the exported C (host gcc -O2),
   the exported Python module and the in-package evaluator, via ``fspgen bench``'s code.
   The C row is beside its ``--math fast`` twin, its ``--math simd`` twin (gcc -O3 -march=native), the floor (the same loop with loads and stores
   only) and the paper's Table III (FSP w/ Dim-X).
2. On target (``fspgen mcu``'s code), with libm and with ``--math fast``: controller flash/RAM on every
   target, Cortex-M instructions per step (QEMU -icount), AVR cycles per step and the control rate at
   16 MHz, and the PASS verdict; plus the 128-leg sin/cos policy.
Usage:
    python bench/controller_table.py [--legs 2 4 8 16 32 64 128] [--skip-mcu]
"""

import argparse
import json
import math
import tempfile
from pathlib import Path

from fspgen.errors import FspgenError
from fspgen.gaits import hand_gait
from fspgen.harness.bench import bench
from fspgen.harness.mcu.project import project, run_project
from fspgen.harness.mcu.targets import TARGETS
from fspgen.host import describe as machine
from fspgen.paper import TABLE_III
from fspgen.policy import Policy
from fspgen.shipped import zoo_policies
from fspgen.spec import check_legs

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--legs", type=int, nargs="+", default=[2, 4, 8, 16, 32, 64, 128])
    ap.add_argument("--skip-mcu", action="store_true")
    ap.add_argument("--rounds", type=int, default=3, help="host timings: best of this many runs")
    args = ap.parse_args()
    for n in args.legs:  # before any output: a bad count is refused, not half a table
        check_legs(n)
    print(f"machine: {machine()}")
    print(f"{'policy':>8s} {'C -O2 ns':>10s} {'C fast ns':>10s} {'C simd ns':>10s} {'floor ns':>9s} {'paper ns':>9s} "
          f"{'C/paper':>8s} {'simd/paper':>10s} {'Python ns':>11s} {'in-pkg ns':>11s} {'Py/C':>7s}")
    zoo = {p.legs: p for p in zoo_policies(ROOT).values()}
    rows = [(f"gait {legs}", hand_gait(legs)) for legs in args.legs] + \
        [(f"zoo {legs}", zoo[legs]) for legs in args.legs if legs in zoo]
    for label, policy in rows:
        legs = policy.legs
        # this machine drifts by +-25 % over seconds: each figure is the best of --rounds runs of fspgen bench
        runs = [json.loads(bench(policy, repeats=5, as_json=True))["ns_per_step"] for _ in range(args.rounds)]
        r = {key: min(run[key] for run in runs) for key in runs[0]}
        paper = TABLE_III["fsp-dimx"][legs]
        print(f"{label:>8s} {r['c_host_O2']:10.1f} {r['c_host_O2_fast']:10.1f} {r['c_host_O2_simd']:10.1f} "
              f"{r['c_floor']:9.1f} {paper:9.1f} {r['c_host_O2'] / paper:8.2f} {r['c_host_O2_simd'] / paper:10.2f} "
              f"{r['python_export']:11.0f} {r['in_package']:11.0f} "
              f"{r['python_export'] / r['c_host_O2']:7.0f}")
    if args.skip_mcu:
        return
    print()
    print("On target (hand gaits; the last rows: the issue-10 policy, a sin and a cos of per-leg inputs in each leg).")
    print("Cortex-M: instructions per step (QEMU -icount, no cycle model); AVR: cycles per step (simavr), rate at 16 MHz.")
    print(f"{'policy':>12s} {'target':11s} {'math':5s} {'result':6s} {'ctrl flash B':>12s} {'ctrl RAM B':>10s} "
          f"{'per step':>12s} {'rate Hz':>8s}")
    policies = [(f"gait {legs}", hand_gait(legs)) for legs in args.legs]
    if 128 in args.legs:
        policies.append(("sincos 128", sincos_gait(128)))
    for label, policy in policies:
        for name in TARGETS:
            for lib in ("libm", "fast"):
                with tempfile.TemporaryDirectory() as tmp:
                    try:
                        project(policy, name, Path(tmp), count=8, math=lib)
                    except FspgenError as err:
                        print(f"{label:>12s} {name:11s} {lib:5s} {'-':6s} does not fit: {err}")
                        break
                    r = run_project(Path(tmp), name)
                if "cycles_per_step" in r:
                    per = f"{r['cycles_per_step']:>9d} cyc"
                elif "instructions_per_step" in r:
                    per = f"{r['instructions_per_step']:>8d} inst"
                else:
                    per = f"{'n/a':>12s}"
                rate = f"{r['control_rate_hz']:8.0f}" if r.get("control_rate_hz") else f"{'':>8s}"
                print(f"{label:>12s} {name:11s} {lib:5s} {'PASS' if r['pass'] else 'FAIL':6s} "
                      f"{r['controller_flash']:12d} {r['controller_ram']:10d} {per} {rate}", flush=True)


def sincos_gait(legs: int) -> Policy:
    """The hand gait with a sin and a cos of per-leg joint angles in each leg: the 50 Hz goal on the
    ATmega2560 (``fspgen mcu POLICY --target atmega2560 --math fast --run``)."""
    return Policy(legs=legs, dimx=True, phases=[0.0, math.pi] * (legs // 2),
                  expressions=[["mul", "3.0", "sub", "mul", "0.5", "s0", "sin", "s5"],
                               ["mul", "3.0", "sub", "sub", "0.5", "mul", "0.5", "s0", "cos", "s7"]],
                  meta={"method": "hand-written", "pattern": "alternating"})


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("controller_table.py", main))
