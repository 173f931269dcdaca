"""The README's controller tables for the hand-written Dim-X gait, 2…128 legs.

1. ns per control step (the paper's Table III measure) for the exported C (host gcc -O2),
   the exported Python module and the in-package evaluator, via ``fspgen bench``'s code.
2. On target (``fspgen mcu``'s code): controller flash/RAM on Cortex-M4F, Cortex-M3 and the
   ATmega328P, AVR cycles per step and the control rate at 16 MHz, and the PASS verdict.
Usage:
    python bench/controller_table.py [--legs 2 4 8 16 32 64 128] [--skip-mcu]
"""

import argparse
import json
import tempfile
from pathlib import Path

from fspgen.errors import FspgenError
from fspgen.gaits import hand_gait
from fspgen.harness.bench import bench
from fspgen.harness.recording import machine
from fspgen.harness.mcu.project import project, run_project
from fspgen.harness.mcu.targets import TARGETS


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--legs", type=int, nargs="+", default=[2, 4, 8, 16, 32, 64, 128])
    ap.add_argument("--skip-mcu", action="store_true")
    args = ap.parse_args()
    print(f"machine: {machine()}")
    print(f"{'legs':>5s} {'C -O2 ns':>10s} {'Python ns':>11s} {'in-pkg ns':>11s} {'Py/C':>7s}")
    for legs in args.legs:
        r = json.loads(bench(hand_gait(legs), repeats=5, as_json=True))["ns_per_step"]
        print(f"{legs:5d} {r['c_host_O2']:10.1f} {r['python_export']:11.0f} {r['in_package']:11.0f} "
              f"{r['python_export'] / r['c_host_O2']:7.0f}")
    if args.skip_mcu:
        return
    print()
    print(f"{'legs':>5s} {'target':11s} {'result':6s} {'ctrl flash B':>12s} {'ctrl RAM B':>10s} "
          f"{'fw flash B':>10s} {'fw RAM B':>8s} {'cycles/step':>11s} {'rate Hz':>8s}")
    for legs in args.legs:
        for name in TARGETS:
            with tempfile.TemporaryDirectory() as tmp:
                try:
                    project(hand_gait(legs), name, Path(tmp), count=16)
                except FspgenError as err:
                    print(f"{legs:5d} {name:11s} {'-':6s} does not fit: {err}")
                    continue
                r = run_project(Path(tmp), name)
            cyc = f"{r['cycles_per_step']:11d}" if "cycles_per_step" in r else f"{'n/a':>11s}"
            rate = f"{r['control_rate_hz']:8.0f}" if r.get("control_rate_hz") else f"{'n/a':>8s}"
            print(f"{legs:5d} {name:11s} {'PASS' if r['pass'] else 'FAIL':6s} {r['controller_flash']:12d} "
                  f"{r['controller_ram']:10d} {r['firmware_flash']:10d} {r['firmware_ram']:8d} {cyc} {rate}")


if __name__ == "__main__":
    main()
