"""``fspgen experiment``: run the grid, then write results.csv, tables.md, the figures and GIFs."""

from __future__ import annotations

import os
import shlex
import sys
import tempfile
from pathlib import Path

from ..errors import FspgenError
from .adopt import ADOPTED, adopt as adopt_run
from .grid import EVAL_EPISODES, RESULT, check_cells, grid, load_result, parse_overrides, run_cell


def _run_on_ray(cells, out: Path, budget: str, extra: dict, episodes: int, address: str | None) -> None:
    """Every unfinished cell as a Ray task of one CPU (its training on one worker process, on its node).

    The run directories must be on a file system every node sees (the usual shared home or NFS)."""
    from ..train.ray_backend import _ray, connect

    ray = _ray()
    started = connect(address)
    try:
        task = ray.remote(num_cpus=1)(run_cell)
        todo = [c for c in cells if not (c.folder(out) / RESULT).exists()]
        print(f"scheduling {len(todo)} cells on Ray ({int(ray.cluster_resources().get('CPU', 1))} CPUs)", flush=True)
        ray.get([task.remote(c, out, budget, {"workers": "1"} | extra, episodes) for c in todo])
    finally:
        if started:
            ray.shutdown()


def finished_cells(out: Path, ran: list[dict]) -> list[dict]:
    """This grid's results and every other finished cell already in ``out`` (an earlier invocation's): the
    folder's tables cover all it holds, so grids run one after another into one folder add up."""
    mine = {(r["method"], r["legs"], r["seed"]) for r in ran}
    others = []
    for path in sorted(out.glob(f"*/legs*/seed*/{RESULT}")):
        try:
            r = load_result(path)
        except FspgenError as err:
            print(f"    left out of the tables: {err}", flush=True)
            continue
        key = (r["method"], r["legs"], r["seed"])
        if key not in mine:
            others.append(r)
    return ran + others


def experiment(methods: str, legs: str, seeds: str, budget: str, out: Path, overrides: list[str],
               episodes: int | None = None, gifs: bool = True, backend: str = "pool",
               address: str | None = None, adopt: list[str] | None = None) -> int:
    from .figures import draw, gifs as draw_gifs
    from .report import tables, write_csv

    cells = grid(methods, legs, seeds)
    extra = parse_overrides(overrides)
    check_cells(cells, budget, extra)
    episodes = episodes or EVAL_EPISODES[budget]
    if episodes < 1:
        raise FspgenError(f"--episodes must be at least 1, got {episodes}")
    if out.exists() and not out.is_dir():
        raise FspgenError(f"-o {out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
        # a probe file of this process's own: grids run side by side into one folder must not remove each other's
        fd, probe = tempfile.mkstemp(prefix=".fspgen-write-test-", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise FspgenError(f"-o {out}: cannot write the experiment folder ({err.strerror or err})") from None
    for run in adopt or []:  # runs trained apart, each the cell of its own method, legs and seed
        cell = adopt_run(Path(run), out)
        print(f"adopted {run} as {cell.method} {cell.legs} legs seed {cell.seed}", flush=True)
        cells += [cell] if cell not in cells else []
    if backend == "ray":
        _run_on_ray(cells, out.resolve(), budget, extra, episodes, address)
    results = []
    for k, cell in enumerate(cells, 1):
        folder = cell.folder(out)
        state = ("finished before, skipped" if (folder / RESULT).exists()
                 else "adopted, evaluating" if (folder / ADOPTED).exists() else "training")
        print(f"[{k}/{len(cells)}] {cell.method} {cell.legs} legs seed {cell.seed}: {state}", flush=True)
        try:
            r = run_cell(cell, out, budget, extra, episodes)
        except FspgenError as err:  # one failed cell does not stop the grid; it is "—" in the tables
            print(f"    failed: {err}", flush=True)
            continue
        c_ns = r["ns_per_step_c"]
        print(f"    {r['distance_mean']:.2f} ± {r['distance_std']:.2f} m, {r['falls']}/{r['episodes']} falls, "
              + (f"C {c_ns:.1f} ns/step" if c_ns else "no C timing (no gcc, or the export failed its float32 check)"),
              flush=True)
        results.append(r)
    results = finished_cells(out, results)
    if not results:
        raise FspgenError(f"no cell finished (each cell's log is in its folder under {out}); "
                          "results.csv and tables.md left as they were")
    write_csv(results, out / "results.csv")
    command = "fspgen " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else "fspgen experiment"
    (out / "tables.md").write_text(tables(results, command))
    written = [out / "results.csv", out / "tables.md", *draw(results, out)]
    if gifs:
        written += draw_gifs(results, out, out)
    for path in written:
        print(path)
    return 0
