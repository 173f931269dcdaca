"""Ship trained policies as the zoo in ``exports/fsp-dimx-legs<N>/``.

For each leg count, the best finished cell of a ``bench/train_quality.py`` output folder (fewest
falls over the 5-in-100 limit first, then the longest mean distance) that passes ``fspgen verify`` is copied in as
``policy.json``; its C and Python exports are written by ``fspgen.shipped`` (a test fails if they
drift); ``fspgen verify`` (host C, Python export, and the ATmega328P where the walker fits its
2 KB RAM) gives the verdict and the AVR cycles; ``README.md`` records the training command,
the wall time, the evaluation and the verdict.

Usage:
    python bench/zoo.py [--runs runs/quality] [--legs 2 4 8]
"""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from fspgen.errors import FspgenError
from fspgen.experiment.grid import timing_of
from fspgen.host import cpu_name
from fspgen.paper import TABLE_I_FSP_DIMX
from fspgen.policy import Policy
from fspgen.shipped import export_files
from fspgen.spec import check_legs
from fspgen.train import config_from_argv, train_argv

ROOT = Path(__file__).resolve().parents[1]

AVR_MAX_LEGS = 32  # the ATmega328P's 2 KB RAM holds the buffers up to 32 legs; beyond, the ATmega2560's 8 KB


CHIP_NAMES = {"atmega328p": "ATmega328P", "atmega2560": "ATmega2560"}


def avr_target(legs: int) -> str:
    return "atmega328p" if legs <= AVR_MAX_LEGS else "atmega2560"


def verify(policy_path: Path, legs: int) -> dict:
    args = [sys.executable, "-m", "fspgen.cli", "verify", str(policy_path), "--json", "--target", avr_target(legs)]
    r = subprocess.run(args, capture_output=True, text=True)
    if r.returncode not in (0, 1):
        raise FspgenError(f"verify failed to run for {legs} legs: {r.stderr.strip()}")
    return json.loads(r.stdout)


STOCK_EPISODES = 100


def ship_main(doc: str, ship, what: str) -> None:
    """The command line of a shipper (``nn_zoo.py``, ``linear_zoo.py``): RUN_DIR ... and --machine, each run
    shipped by ``ship(run, machine)``, which returns its exports/ folder."""
    import argparse

    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help=f"run folders of {what}")
    ap.add_argument("--machine", default=cpu_name(), help="the CPU the runs were trained on (default: this one's)")
    args = ap.parse_args()
    for run in args.runs:
        print(f"{run} -> {ship(run, args.machine).relative_to(ROOT)}")


def table_cell(text: str) -> str:
    """``text`` inside a Markdown table cell (its ``|``, as in "mean |action|", escaped)."""
    return text.replace("|", "\\|")


def stock_line(folder: Path) -> str:
    """The 2-leg entry's row for gymnasium's own BipedalWalker-v3 (``bench/stock_bipedal.py``)."""
    from stock_bipedal import STOCK_HELP, measure, summary

    return f"| {STOCK_HELP} | {table_cell(summary(measure(folder, STOCK_EPISODES)))} |\n"


def avr_text(report: dict, legs: int) -> str:
    """The README's AVR row: cycles per step on the chip the walker fits, from ``fspgen verify``'s report."""
    chip = avr_target(legs)
    avr = report["checks"].get(f"mcu:{chip}", {}).get("on_target")
    if not avr or "cycles_per_step" not in avr:
        return f"did not run on the {chip}"
    return (f"{avr['cycles_per_step']:,} cycles per step on the {CHIP_NAMES[chip]} at 16 MHz "
            f"({avr['control_rate_hz']:.0f} Hz, libm), controller {avr['controller_flash']} B flash")


def reproducing_command(command: str, policy: Policy, legs: int) -> str:
    """The cell's training command as a reader can run it: its output folder, where the cell named one on the
    machine that trained it, becomes ``runs/fsp-dimx-legs<N>``, and ``--objective`` is named only where today's
    default for the command differs from what the run used (cells run before the default changed)."""
    argv = train_argv(command)  # an adopted cell's command ends in a comment saying so
    for i, word in enumerate(argv[:-1]):
        if word in ("-o", "--output") and Path(argv[i + 1]).is_absolute():
            argv[i + 1] = f"runs/fsp-dimx-legs{legs}"
    if "--objective" not in argv and config_from_argv(argv).resolved().objective != policy.meta["objective"]:
        argv += ["--objective", policy.meta["objective"]]
    return shlex.join(["fspgen", "train", *argv])


def readme(legs: int, cell: dict, report: dict, policy: Policy, machine: str, stock: str = "") -> str:
    checks = report["checks"]
    avr_line = avr_text(report, legs)
    walked = cell.get("time_to_walk_s", timing_of(policy.meta).get("time_to_walk_seconds"))
    ttw = (f"{walked / 60:.1f} min" if walked is not None
           else f"never (held-out distance stayed below {TABLE_I_FSP_DIMX[legs]} m)")
    from fspgen.show import show

    command = reproducing_command(cell["command"], policy, legs)

    return f"""# FSP w/ Dim-X, {legs} legs

Trained on this project's 2-core development machine ({machine}) by:

    {command}

| | |
|---|---|
| wall time | {cell['wall_s'] / 60:.1f} min |
| time-to-walk (held-out ≥ paper's {TABLE_I_FSP_DIMX[legs]} m) | {ttw} |
| `fspgen eval --episodes {cell['episodes']}` (seeds 1000…) | {cell['distance_mean']:.2f} ± {cell['distance_std']:.2f} m, falls {cell['falls']}/{cell['episodes']} |
| paper, Table I | {TABLE_I_FSP_DIMX[legs]} m |
| `fspgen verify` | {'PASS' if report['pass'] else 'FAIL'} ({', '.join(sorted(checks))}) |
| AVR | {avr_line} |
{stock}
Files: `policy.json` (the trained policy), `fsp_policy.h` / `fsp_policy.c` (C99 float32,
`fspgen export --lang c policy.json`), `fsp_policy.py` (stdlib Python,
`fspgen export --lang python policy.json`).

```
{show(policy)}
```
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", nargs="+", default=["runs/quality"],
                    help="folders of legs<N>/seed<S>/ cells (bench/train_quality.py, or DIR/fsp-dimx of fspgen experiment)")
    ap.add_argument("--legs", type=int, nargs="+")
    ap.add_argument("--machine", default=cpu_name(),
                    help="the CPU the cells were trained on, for the README (default: this machine's)")
    args = ap.parse_args()
    for n in args.legs or ():  # before any output: a bad count is refused, not half a table
        check_legs(n)
    cells: dict[int, list[dict]] = {}
    for path in sorted(p for runs in args.runs for p in Path(runs).glob("legs*/seed*/result.json")):
        r = json.loads(path.read_text())
        r["dir"] = path.parent
        cells.setdefault(r["legs"], []).append(r)
    for legs in sorted(args.legs or cells):
        if legs not in cells:
            print(f"{legs} legs: no finished run in {args.runs}")
            continue
        folder = ROOT / "exports" / f"fsp-dimx-legs{legs}"
        ranked = sorted(cells[legs], key=lambda r: (r["falls"] <= 5 * r["episodes"] / 100, r["distance_mean"]),
                        reverse=True)
        shipped = None
        for cell in ranked:  # the best cell whose exports exist and pass verify (float32 can fail a policy)
            policy = Policy.load(cell["dir"] / "policy.json")
            try:
                files = export_files(policy, str(folder.relative_to(ROOT)))
            except FspgenError as err:
                print(f"{legs} legs: seed {cell['seed']} skipped: {err}")
                continue
            report = verify(cell["dir"] / "policy.json", legs)
            if report["pass"]:
                shipped = cell
                break
            failed = [f"{row} {name}" for row, checks in report["checks"].items() for name, c in checks.items()
                      if not c.get("pass")]
            print(f"{legs} legs: seed {cell['seed']} ({cell['distance_mean']:.2f} m) skipped: verify FAIL "
                  f"({', '.join(failed) or 'see fspgen verify'})")
        if shipped is None:
            print(f"{legs} legs: no cell exports and passes verify; {folder.relative_to(ROOT)} left as it was")
            continue
        cell = shipped
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(cell["dir"] / "policy.json", folder / "policy.json")
        for rel, text in files.items():
            (ROOT / rel).write_text(text)
        # evaluated again with today's fspgen (the env's defaults can change, e.g. the fresh Box2D world per
        # reset), so the README says what `fspgen eval --episodes 100` prints now
        ev = subprocess.run([sys.executable, "-m", "fspgen.cli", "eval", str(folder / "policy.json"), "--episodes",
                             str(cell["episodes"]), "--json"], capture_output=True, text=True)
        if ev.returncode != 0:
            raise FspgenError(f"eval failed for {legs} legs: {ev.stderr.strip()}")
        cell = cell | json.loads(ev.stdout)
        stock = stock_line(folder) if legs == 2 else ""
        (folder / "README.md").write_text(readme(legs, cell, report, policy, args.machine, stock))
        print(f"{legs} legs: seed {cell['seed']}, {cell['distance_mean']:.2f} m, falls {cell['falls']}, "
              f"verify {'PASS' if report['pass'] else 'FAIL'} -> {folder.relative_to(ROOT)}")


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("zoo.py", main))
