"""Same command, same seed: the same policy.json on a fast machine and a slow one.

The "slow machine" is this one with its clock running 1000 times fast for the run (a ``sitecustomize``
on the child's path scales ``time.perf_counter`` and ``time.time``): every second a run measures is then
1000 seconds, so anything a run decided by the clock (a phase split, an audit sized to what is left, a
budget in minutes) would come out different. Only ``meta.timing`` and the timing columns may differ.
"""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

from fspgen.experiment.grid import TIMING

SLOW_CLOCK = """
import time
_perf, _wall = time.perf_counter, time.time
_p0, _w0 = _perf(), _wall()
time.perf_counter = lambda: _p0 + (_perf() - _p0) * 1000.0
time.time = lambda: _w0 + (_wall() - _w0) * 1000.0
"""
TIMING_COLUMNS = {"seconds", "wall_seconds"}
RUN = ["--legs", "2", "--base-steps", "0", "--seed", "5", "--iterations", "2", "--batch-size", "8", "--episode-steps", "60", "--episodes", "1",
       "--workers", "1", "--max-len", "12", "--validate-episodes", "1", "--confirm-episodes", "1", "--fit-top", "1",
       "--fit-steps", "1", "--fit-directions", "2", "--fit-keep", "1", "--stall-steps", "30", "--polish-steps", "2",
       "--validate-every", "1", "--polish-confirm-episodes", "1", "--audit-episodes", "1"]


def _fspgen(args: list[str], cwd: Path, slow: Path | None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if slow is not None:
        slow.mkdir(exist_ok=True)
        (slow / "sitecustomize.py").write_text(SLOW_CLOCK)
        env["PYTHONPATH"] = os.pathsep.join([str(slow), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return subprocess.run([sys.executable, "-m", "fspgen.cli", *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=600)


def _policy(path: Path) -> dict:
    doc = json.loads(path.read_text())
    assert set(doc["meta"]["timing"]) == {"wall_seconds", "time_to_walk_seconds", "cut", "machines"}
    doc["meta"].pop("timing")
    return doc


def _metrics(path: Path) -> list[dict]:
    with path.open() as f:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in csv.DictReader(f)]


def test_a_slow_clock_trains_the_same_policy(tmp_path):
    (tmp_path / "fast").mkdir()
    (tmp_path / "slow").mkdir()
    fast = _fspgen(["train", *RUN, "-o", "run"], tmp_path / "fast", None)
    slow = _fspgen(["train", *RUN, "-o", "run"], tmp_path / "slow", tmp_path / "clock")
    assert fast.returncode == 0 and slow.returncode == 0, (fast.stderr[-1500:], slow.stderr[-1500:])
    a, b = tmp_path / "fast" / "run", tmp_path / "slow" / "run"
    timed = [json.loads((d / "policy.json").read_text())["meta"]["timing"]["wall_seconds"] for d in (a, b)]
    assert timed[1] > 50 * timed[0]  # the slow clock was in force
    assert _policy(a / "policy.json") == _policy(b / "policy.json")
    assert _metrics(a / "metrics.csv") == _metrics(b / "metrics.csv")
    phases = [r["phase"] for r in _metrics(a / "metrics.csv")]
    assert phases[:4] == ["search", "search", "polish", "polish"]  # the search, the polish and its audit ran


def test_a_slow_clock_gives_the_same_experiment_cells(tmp_path):
    """The experiment's own layer (budgets, cells, results.csv) takes nothing from the clock; that a trainer
    does not either is the test above, so one cheap method stands for all here."""
    grid = ["experiment", "--methods", "linear-dimx", "--legs", "2", "--seeds", "1", "--budget", "smoke",
            "--set", "validate_episodes=1", "--set", "workers=1", "--episodes", "2", "--no-gifs", "-o", "exp"]
    for name, clock in (("fast", None), ("slow", tmp_path / "clock")):
        (tmp_path / name).mkdir()
        r = _fspgen(grid, tmp_path / name, clock)
        assert r.returncode == 0, r.stderr[-2000:]

    def cells(name: str) -> list[dict]:
        with (tmp_path / name / "exp" / "results.csv").open() as f:
            return [{k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(f)]

    assert cells("fast") == cells("slow") and len(cells("fast")) == 1
    folder = Path("exp") / "linear-dimx" / "legs2" / "seed1"
    assert _policy(tmp_path / "fast" / folder / "policy.json") == _policy(tmp_path / "slow" / folder / "policy.json")


def test_an_export_is_the_same_under_load_and_idle(tmp_path):
    """Simplification is bounded by expression size, not time: the zoo's 2-leg policy (a 20-term linear law
    around a small core) is simplified, and its exports are byte-identical with two busy processes beside the
    export and a slow clock in it."""
    policy = Path(__file__).resolve().parents[1] / "exports" / "fsp-dimx-legs2" / "policy.json"
    outputs = {}
    for name, clock in (("idle", None), ("loaded", tmp_path / "clock")):
        hogs = [] if clock is None else [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                                         for _ in range(2)]
        try:
            for lang in ("c", "python"):
                r = _fspgen(["export", "--lang", lang, str(policy), "-o", str(tmp_path / name)], tmp_path, clock)
                assert r.returncode == 0, r.stderr[-1500:]
        finally:
            for hog in hogs:
                hog.kill()
                hog.wait()
        outputs[name] = {p.name: p.read_bytes() for p in sorted((tmp_path / name).iterdir())}
    assert outputs["idle"] == outputs["loaded"] and len(outputs["idle"]) >= 3
    source = outputs["idle"]["fsp_policy.c"].decode()
    assert "past its budget" not in source and "simplified one additive term at a time" in source
