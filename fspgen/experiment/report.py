"""results.csv and tables.md: our numbers beside the paper's, in the paper's layout."""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path
from typing import Callable

import numpy as np

from .. import paper

COLUMNS = ["method", "legs", "seed", "budget", "machine", "wall_s", "iterations", "env_steps", "s_per_iteration",
           "distance_mean", "distance_std", "falls", "episodes", "effort_mean", "saturated", "tokens", "weights", "ns_per_step_c",
           "time_to_walk_s", "walked_at_env_steps", "command"]


def write_csv(results: list[dict], path: Path) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in sorted(results, key=lambda r: (r["method"], r["legs"], r["seed"])):
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else "+".join(map(str, v)) if isinstance(v, list) else v)
                        for k, v in r.items()})


def _by_cell(results: list[dict]) -> dict[tuple[str, int], list[dict]]:
    out: dict[tuple[str, int], list[dict]] = defaultdict(list)
    for r in results:
        out[(r["method"], r["legs"])].append(r)
    return out


def method_order(results: list[dict]) -> list[str]:
    """The paper's six rows in its order, then any other method run."""
    ran = {r["method"] for r in results}
    return list(paper.NAMES) + sorted(ran - set(paper.NAMES))


def _fmt(v: float | None, digits: int = 1) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


def _minutes(seconds: float | None) -> str:
    return _fmt(None if seconds is None else seconds / 60)


def method_rows(methods: list[str], legs: list[int], ours: Callable[[str, int], str], theirs: dict,
                digits: int = 1) -> list[str]:
    """A Markdown row a method, a cell a leg count: ``ours(method, legs)``, then the paper's value in parentheses
    for a method the paper reports ("(—)" where it has no value at that leg count)."""
    lines = []
    for m in methods:
        row = []
        for n in legs:
            ref = theirs.get(m, {}).get(n)
            row.append(f"{ours(m, n)} ({_fmt(ref, digits)})" if m in theirs else ours(m, n))
        lines.append(f"| {paper.NAMES.get(m, m)} | " + " | ".join(row) + " |")
    return lines


def _table(title: str, results: list[dict], ours, theirs: dict, digits: int = 1) -> list[str]:
    cells = _by_cell(results)
    head = "| Framework | " + " | ".join(str(n) for n in paper.LEGS) + " |"
    lines = [f"### {title}", "", "Each cell: ours (paper). — : not run (ours) or not reported (paper).", "",
             head, "|---|" + "---:|" * len(paper.LEGS)]

    def mine(m: str, n: int) -> str:
        return ours(cells[(m, n)]) if (m, n) in cells else "—"

    return lines + method_rows(method_order(results), list(paper.LEGS), mine, theirs, digits) + [""]


def _distance(rs: list[dict]) -> str:
    d = np.array([r["distance_mean"] for r in rs])
    falls = sum(r["falls"] for r in rs)
    eps = sum(r["episodes"] for r in rs)
    spread = f" ± {np.mean([r['distance_std'] for r in rs]):.1f}" if len(rs) == 1 else f" ± {d.std():.1f} (seeds)"
    return f"{d.mean():.1f}{spread}, {falls}/{eps} falls, {_size(rs)}"


def _size(rs: list[dict]) -> str:
    """The cell's size beside its distance: tokens of the longest expression, or the network's weights (the
    largest over the seeds)."""
    from .figures import policy_size

    sizes = [s for r in rs if (s := policy_size(r)) is not None]
    if not sizes:
        return "size unknown"
    unit = "tokens" if any(r.get("tokens") for r in rs) else "weights"
    return f"{int(max(sizes)):,} {unit}"


def _mean_of(key: str, digits: int):
    def cell(rs: list[dict]) -> str:
        vals = [r[key] for r in rs if r.get(key) is not None]
        return _fmt(float(np.mean(vals)), digits) if vals else "—"
    return cell


def _every_cell(results: list[dict]) -> list[str]:
    """One row a cell, seeds apart: what a comparison of methods at one budget needs (distance, falls, size)
    beside when each began to walk, in this machine's minutes and in the work it had done by then."""
    lines = ["### Every cell: distance, falls, size and time-to-walk", "",
             "Walks: the held-out record first at or past the paper's Table I value for the leg count (FSP w/ "
             "Dim-X's row), in minutes on this machine and in environment steps; — : not within the budget.", "",
             "| method | legs | seed | distance (m) | falls | size | walks at (min) | walks at (env steps) | env steps |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in sorted(results, key=lambda r: (r["method"], r["legs"], r["seed"])):
        walked = r.get("time_to_walk_s")
        at = r.get("walked_at_env_steps")
        steps = r.get("env_steps")
        lines.append(f"| {r['method']} | {r['legs']} | {r['seed']} | {r['distance_mean']:.2f} ± {r['distance_std']:.2f} "
                     f"| {r['falls']}/{r['episodes']} | {_size([r])} | {_minutes(walked)} "
                     f"| {'—' if at is None else f'{at:,}'} | {'—' if steps is None else f'{steps:,}'} |")
    return lines + [""]


SAFE_FALLS = 0.05
"""A controller that falls in more than 5 episodes in 100 is not one a user puts on a walker: in the head-to-head
table it leads only a rival that falls more often too."""

HEAD_TO_HEAD = ("fsp-dimx", "linear-dimx")
"""The method the product is named for and the baseline it must lead at equal work: the linear leg law by ARS."""


def _falls_rate(r: dict) -> float:
    return r["falls"] / max(1, r["episodes"])


def leader(ours: dict, theirs: dict) -> str:
    """Which of two cells (same legs, seed and budget) leads: the farther of those that fall in at most
    ``SAFE_FALLS`` of their episodes; when neither does, the farther, marked as such."""
    safe = [r for r in (ours, theirs) if _falls_rate(r) <= SAFE_FALLS]
    best = max(safe or (ours, theirs), key=lambda r: r["distance_mean"])
    if not safe:
        return f"neither (both fall in over {SAFE_FALLS:.0%}); {best['method']} farther"
    if len(safe) == 1:
        return f"{best['method']} (the other falls in over {SAFE_FALLS:.0%})"
    gap = abs(ours["distance_mean"] - theirs["distance_mean"])
    return "level" if gap < 0.05 else f"{best['method']} by {gap:.1f} m"


EQUAL_WORK = 1.1
"""Two cells whose environment steps differ by more than this factor did not do the same work: the head-to-head
says so beside its leader, since a budget that counts work is what makes the comparison fair."""


def _step_count(steps: int | None) -> str:
    """Environment steps as a head-to-head cell reads them: 10.20M, 276k."""
    if steps is None:
        return "—"
    return f"{steps / 1e6:.2f}M" if steps >= 1e6 else f"{steps / 1e3:.0f}k" if steps >= 1e3 else str(steps)


def work_note(ours: dict, theirs: dict) -> str:
    """``""`` when the two cells did about the same work (environment steps), else the two counts."""
    a, b = ours.get("env_steps"), theirs.get("env_steps")
    if not a or not b or max(a, b) <= EQUAL_WORK * min(a, b):
        return ""
    return f"; unequal work: {_step_count(a)} against {_step_count(b)} steps"


def _head_to_head(results: list[dict]) -> list[str]:
    """FSP w/ Dim-X against linear-dimx, one row per leg count and seed both ran: held-out distance with the
    falls bar, when each began to walk and what each run spent, in wall time and in environment steps."""
    a, b = HEAD_TO_HEAD
    cells = {(r["method"], r["legs"], r["seed"]): r for r in results}
    pairs = sorted((k[1], k[2]) for k in cells if k[0] == a and (b, k[1], k[2]) in cells)
    if not pairs:
        return []

    def side(r: dict) -> str:
        return (f"{r['distance_mean']:.2f} m, {r['falls']}/{r['episodes']} falls, {_size([r])} | "
                f"{_minutes(r.get('time_to_walk_s'))} / {_step_count(r.get('walked_at_env_steps'))} | "
                f"{_minutes(r.get('wall_s'))} / {_step_count(r.get('env_steps'))}")

    lines = [f"### Head to head: {a} against {b}", "",
             f"Leads: the farther of the two among those that fall in at most {SAFE_FALLS:.0%} of the evaluation "
             "episodes. Walks at: minutes and environment steps to the first held-out record at the paper's Table I "
             "distance; run: the whole run's wall time and environment steps (both on this machine, same budget "
             "kind; the steps are the machine-free measure of the work).", "",
             f"| legs | seed | {a} | walks at (min / steps) | run (min / steps) | {b} | walks at (min / steps) "
             "| run (min / steps) | leads |",
             "|---:|---:|---|---:|---:|---|---:|---:|---|"]
    for legs, seed in pairs:
        ours, theirs = cells[(a, legs, seed)], cells[(b, legs, seed)]
        lines.append(f"| {legs} | {seed} | {side(ours)} | {side(theirs)} | {leader(ours, theirs)}"
                     f"{work_note(ours, theirs)} |")
    return lines + [""]


def tables(results: list[dict], command: str) -> str:
    lines = ["# fspgen experiment", "", f"Produced by `{command}`.", ""]
    lines += _table("Table I: distance traversed in 1000 steps (m), falls, and size (tokens of the longest "
                    "expression, or a network's weights)", results, _distance, paper.TABLE_I)
    lines += _table("Table II: seconds per training iteration (batch 1000 where the method has a batch)",
                    results, _mean_of("s_per_iteration", 1), paper.TABLE_II)
    lines[-1:] = ["Ours: the mean of the run's search iterations, measured at the cell's batch and scaled "
                  "linearly to 1000 (the physics is linear in the batch); the linear baselines' is one ARS step.", ""]
    lines += _table("Table III: nanoseconds per control step (C export, host gcc -O2)", results,
                    _mean_of("ns_per_step_c", 1), paper.TABLE_III)
    lines += _head_to_head(results)
    lines += _every_cell(results)
    lines += ["### Budgets", "", "Wall minutes are the machine's, named beside them (environment steps and iterations "
              "are any machine's: budgets count work).", "",
              "| method | legs | seed | budget | wall (min) | machine | iterations | env steps | evaluation | command |",
              "|---|---:|---:|---|---:|---|---:|---:|---:|---|"]
    for r in sorted(results, key=lambda r: (r["method"], r["legs"], r["seed"])):
        wall = _minutes(r.get("wall_s"))
        steps = "—" if r.get("env_steps") is None else f"{r['env_steps']:,}"
        lines.append(f"| {r['method']} | {r['legs']} | {r['seed']} | {r['budget']} | {wall} | {r.get('machine') or '—'} "
                     f"| {r.get('iterations')} | "
                     f"{steps} | {r['episodes']} episodes | `{r['command']}` |")
    lines += ["", "Paper budgets: 1000 iterations × batch 1000 (DSP: 1000 per dimension), on the authors' "
              "hardware; ours are stated per cell above."]
    return "\n".join(lines) + "\n"
