"""Kill a run at different moments, resume it each time: the result is the uninterrupted run's.

Timing columns (seconds, wall_seconds) and policy.json's ``meta.timing`` are the only differences
allowed: they measure the machine, not the run.
"""

import csv
import json
import signal

from conftest import wait_running
from test_train import BASE, TINY

RUN = [*TINY, "--iterations", "8", "--seed", "3"]  # the last kill lands at row 5: three iterations to spare
# 2 search iterations, 4 polish steps (the feedback law on running moments, validated every 2), the audit; the
# 2-leg default --fit-episodes (2), which each resume must take from the checkpoint, not re-derive
POLISH = [*BASE, "--seed", "3", "--polish-steps", "6",
          "--validate-every", "2", "--confirm-episodes", "0", "--polish-confirm-episodes", "2", "--audit-episodes", "2"]
TIMING = {"seconds", "wall_seconds"}


def _rows(run):
    with (run / "metrics.csv").open() as f:
        return [{k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(f)]


def _policy(run):
    doc = json.loads((run / "policy.json").read_text())
    doc["meta"].pop("timing")
    doc["meta"]["args"].pop("output")  # the two runs live in two folders
    assert "resume" not in doc["meta"]["args"]
    return doc


def _start(run, resume, args=RUN):
    """The run in the background, in a process of its own (a fork of the pre-imported server: cli_child.py)."""
    import cli_child
    from conftest import ROOT

    return cli_child.start(["train", *args, "-o", str(run)] + (["--resume"] if resume else []), ROOT)


def _kill_and_resume(tmp_path, cli, args, plan):
    whole = tmp_path / "whole"
    assert cli("train", *args, "-o", str(whole)).returncode == 0
    run = tmp_path / "killed"
    for k, sig in plan:
        proc = _start(run, (run / "checkpoint.pt").exists(), args)
        wait_running(run, proc, rows=k)  # the handshake: handlers in place, row k on disk, the run still going
        proc.send_signal(sig)
        code = proc.wait(timeout=60)
        assert code == (130 if sig != signal.SIGKILL else -signal.SIGKILL), (k, sig, code)  # it landed mid-run
    r = cli("train", *args, "--resume", "-o", str(run))
    assert r.returncode == 0, r.stderr
    assert _rows(run) == _rows(whole)
    assert _policy(run) == _policy(whole)
    return _rows(whole)


def test_kill_and_resume_at_five_moments_matches_an_uninterrupted_run(tmp_path, cli):
    # SIGKILL right after row k reached the disk (before or after its checkpoint, whichever the
    # moment hits), then SIGINT and SIGTERM in mid-run
    plan = [(1, signal.SIGKILL), (2, signal.SIGKILL), (3, signal.SIGINT), (4, signal.SIGKILL), (5, signal.SIGTERM)]
    _kill_and_resume(tmp_path, cli, RUN, plan)


def test_a_polish_killed_and_resumed_matches_an_uninterrupted_one(tmp_path, cli):
    """The polish's fitter, its feedback slots and the running moments its weights are normalised by
    are all in the checkpoint: a polish cut twice ends exactly where an uncut one does."""
    rows = _kill_and_resume(tmp_path, cli, POLISH, [(3, signal.SIGKILL), (4, signal.SIGTERM), (6, signal.SIGINT)])
    assert [r["phase"] for r in rows] == ["search"] * 2 + ["polish"] * 6 + ["audit"]
    args = json.loads((tmp_path / "killed" / "policy.json").read_text())["meta"]["args"]
    assert args["polish_steps"] == 6 and args["fit_episodes"] == 2 and args["time_budget"] is None


V1 = ["--legs", "2", "--base-steps", "0", "--seed", "4", "--batch-size", "16", "--episode-steps", "80", "--episodes", "1", "--workers", "1",
      "--max-len", "14", "--validate-episodes", "2", "--confirm-episodes", "2", "--fit-top", "1", "--fit-steps", "1",
      "--fit-directions", "2", "--fit-keep", "1", "--stall-steps", "30", "--validate-every", "1",
      "--polish-confirm-episodes", "2", "--audit-episodes", "2", "--polish-structures", "2"]


def test_a_version_1_checkpoint_resumes_into_the_same_run(tmp_path, cli):
    """tests/data/fsp-checkpoint-v1 is a run of 2 search iterations saved in the flat format of before the
    phases were objects (``V1 --iterations 2 --polish-steps 0``): upgraded and resumed to 3 iterations and 4
    polish steps, it ends where a fresh run of that size does."""
    import shutil
    from pathlib import Path

    old = tmp_path / "old"
    shutil.copytree(Path(__file__).parent / "data" / "fsp-checkpoint-v1", old)
    more = ["--iterations", "3", "--polish-steps", "4"]
    r = cli("train", *V1, *more, "--resume", "-o", str(old))
    assert r.returncode == 0, r.stderr[-1500:]
    whole = tmp_path / "whole"
    # the old run saved no side, base steps or objectives: it resumes with what it ran with, not the 2-leg recipe
    former = ["--no-side", "--polish-objective", "", "--fit-objective", "steady"]
    assert cli("train", *V1, *more, *former, "-o", str(whole)).returncode == 0
    assert _rows(old) == _rows(whole)
    assert _policy(old) == _policy(whole)
