"""The README's Table I, its work table and Table III: one seed's cells of an experiment folder, one row a method.

``fspgen experiment`` writes tables.md with every seed averaged; the README shows one seed's cells so that every
number sits beside the budget that produced it (environment steps, iterations, wall minutes). Reads each finished
cell's result.json with the experiment's own checked loader and prints three Markdown tables.
Usage:
    python bench/table_one.py EXPERIMENT_DIR [--seed 0] [--legs 2,4,8]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from fspgen import paper
from fspgen.errors import FspgenError
from fspgen.experiment.grid import RESULT, load_result, parse_list
from fspgen.experiment.report import method_order, method_rows


def _size(r: dict) -> str:
    return f"{r['weights']:,} weights" if r.get("weights") else f"{max(r['tokens'])} tokens"


def _steps(n: int) -> str:
    return f"{n / 1e6:.2f}M" if n >= 1e6 else f"{n / 1e3:.0f}k"


def distance(r: dict) -> str:
    falls = r["falls"]
    return f"{r['distance_mean']:.1f} m, {falls} fall{'' if falls == 1 else 's'}, {_size(r)}"


def work(r: dict) -> str:
    its = "" if r["method"].startswith("nn") else f"{r['iterations']} it, "
    return f"{_steps(r['env_steps'])} steps, {its}{r['wall_s'] / 60:.0f} min"


def speed(r: dict) -> str:
    ns = r.get("ns_per_step_c")
    return "—" if not ns else f"{ns:,.0f}" if ns >= 1000 else f"{ns:.1f}"


def table(cells: dict, methods: list[str], legs: list[int], cell_text, paper_table=None) -> str:
    """One Markdown table: a row a method, a column a leg count, the paper's value in parentheses."""
    head = ["| method | " + " | ".join(f"{n} legs" for n in legs) + " |", "|---|" + "---|" * len(legs)]

    def ours(m: str, n: int) -> str:
        return "—" if (m, n) not in cells else cell_text(cells[(m, n)])

    return "\n".join(head + method_rows(methods, legs, ours, paper_table or {}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, help="an fspgen experiment folder")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--legs", default="2,4,8", help="comma-separated leg counts (columns)")
    a = ap.parse_args()
    legs = parse_list(a.legs, "legs", int)
    if not a.folder.is_dir():
        raise FspgenError(f"{a.folder}: not a folder (an fspgen experiment's -o)")
    results = [load_result(p) for p in sorted(a.folder.glob(f"*/legs*/seed{a.seed}/{RESULT}"))]
    if not results:
        raise FspgenError(f"{a.folder}: no finished cell of seed {a.seed} (METHOD/legsN/seed{a.seed}/{RESULT})")
    cells = {(r["method"], r["legs"]): r for r in results}
    methods = [m for m in method_order(results) if any((m, n) in cells for n in legs)]
    print(table(cells, methods, legs, distance, paper.TABLE_I), "", table(cells, methods, legs, work), "",
          table(cells, methods, legs, speed, paper.TABLE_III), sep="\n")


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("table_one.py", main))
