"""Training for real on a tiny budget: valid policy.json, exact resume, a cache that never changes results."""

import csv
import json

import numpy as np
import pytest

from fspgen.cli import build_parser
from fspgen.evaluator import EnvSpec, InlineBackend, JointEvaluator, ProcessBackend, Task, run_task
from fspgen.train.fsp import FSPTrainer
from fspgen.gaits import HIP, KNEE
from fspgen.policy import Policy

TINY = ["--legs", "2", "--iterations", "2", "--batch-size", "8", "--episode-steps", "60", "--episodes", "1",
        "--workers", "1", "--checkpoint-every", "1", "--max-len", "12", "--validate-episodes", "1"]


@pytest.mark.parametrize("method", ["fsp-dimx", "fsp"])
def test_short_training_run_writes_a_valid_policy(tmp_path, cli, method):
    out = tmp_path / "run"
    r = cli("train", "--method", method, *TINY, "-o", str(out))
    assert r.returncode == 0, r.stderr
    policy = Policy.load(out / "policy.json")
    assert policy.dimx == (method == "fsp-dimx")
    assert policy.meta["method"] == method and policy.meta["iterations"] == 2
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [int(r["iteration"]) for r in rows] == [1, 2]
    assert all(float(r["env_steps"]) > 0 and float(r["seconds"]) > 0 for r in rows)


def test_resume_continues_where_it_stopped(tmp_path, cli):
    a, b = tmp_path / "a", tmp_path / "b"
    assert cli("train", *TINY, "--iterations", "4", "-o", str(a)).returncode == 0
    assert cli("train", *TINY, "--iterations", "2", "-o", str(b)).returncode == 0
    r = cli("train", *TINY, "--iterations", "4", "--resume", "-o", str(b))
    assert r.returncode == 0, r.stderr
    ra = list(csv.DictReader((a / "metrics.csv").open()))
    rb = list(csv.DictReader((b / "metrics.csv").open()))
    assert [x["iteration"] for x in rb] == ["1", "2", "3", "4"]
    keys = ["best_return", "batch_mean_return", "quantile_return", "entropy", "loss"]
    assert [[x[k] for k in keys] for x in ra] == [[x[k] for k in keys] for x in rb]
    assert json.loads((a / "policy.json").read_text())["expressions"] == \
        json.loads((b / "policy.json").read_text())["expressions"]


def test_existing_run_is_not_overwritten(tmp_path, cli):
    out = tmp_path / "run"
    assert cli("train", *TINY, "-o", str(out)).returncode == 0
    r = cli("train", *TINY, "-o", str(out))
    assert r.returncode == 2 and "--resume" in r.stderr


def test_cache_never_changes_a_result():
    spec = EnvSpec(legs=2)
    pols = [[HIP, KNEE], [["s5"], ["mul", "5.0", "s0"]], [HIP, KNEE], [["s5"], ["mul", "s0", "5.0"]]]
    phases = [[0.0, np.pi]] * 4
    cached = JointEvaluator(spec, (1, 2), max_steps=150)
    r1, d1 = cached.evaluate(pols, phases)
    r2, d2 = cached.evaluate(pols, phases)
    assert cached.cache_hits == 2 + 4  # the repeat and the reordered product; then all four
    fresh = JointEvaluator(spec, (1, 2), max_steps=150)
    for k, p in enumerate(pols):
        fr, fd = JointEvaluator(spec, (1, 2), max_steps=150).evaluate([p], [phases[k]])  # alone, fresh
        own = run_task(Task(tuple(map(tuple, p)), tuple(phases[k]), spec, (1, 2), 150, 0, 0.1))  # its own spelling
        assert fr[0] == r1[k] == r2[k] == own.ret and fd[0] == d1[k] == d2[k] == own.distance
    pool = JointEvaluator(spec, (1, 2), max_steps=150, backend=ProcessBackend(2))
    try:
        rp, dp = pool.evaluate(pols, phases)
    finally:
        pool.backend.close()
    assert rp.tolist() == r1.tolist() and dp.tolist() == d1.tolist()
    assert fresh.env_steps == 0 and isinstance(fresh.backend, InlineBackend)


def test_bad_training_arguments(tmp_path, cli):
    for args, reason in ((["--legs", "5"], "legs"), (["--epsilon", "0"], "epsilon"), (["--phases", "gallop"], "phases")):
        r = cli("train", *TINY, *args, "-o", str(tmp_path / "x"))
        assert r.returncode == 2 and reason in r.stderr and "Traceback" not in r.stderr


def test_best_policy_is_chosen_on_held_out_episodes(tmp_path):
    args = build_parser().parse_args(["train", *TINY, "--iterations", "3", "--validate-episodes", "2", "-o", str(tmp_path)])
    trainer = FSPTrainer(args)
    rows = [trainer.step() for _ in range(3)]
    assert sum(r["validated"] for r in rows) >= 1
    assert not set(trainer.validator.seeds) & set(trainer.evaluator.seeds)  # held out from training
    best = trainer.best
    again = JointEvaluator(trainer.validator.env, trainer.validator.seeds, max_steps=1000,
                           stall_steps=args.stall_steps)
    ret, dist = again.evaluate([best["expressions"]], [best["phases"]])
    assert (ret[0], dist[0]) == (best["validation_return"], best["validation_distance"])
    # every validated candidate's held-out score is in the validator's cache; none beats the chosen one
    assert max(r.ret for r in trainer.validator.cache.values()) == best["validation_return"]
    saved = Policy.load(tmp_path / "policy.json")
    assert saved.meta["validation_return"] == best["validation_return"] and saved.meta["validation_episodes"] == 2
