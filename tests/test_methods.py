"""The method registry: every method trains through the same run loop, its flags come from its config."""

import csv
import dataclasses
import json

from fspgen.policy import Policy
from fspgen.train import config_from_argv, registry
from fspgen.train.linear.trainer import balanced_sum, linear_law

LINEAR = ["--legs", "4", "--ars-directions", "2", "--ars-keep", "1", "--validate-every", "1",
          "--validate-episodes", "1", "--confirm-episodes", "2", "--workers", "1", "--stall-steps", "30"]


def test_registry_builds_the_flags_and_refuses_foreign_ones(cli):
    assert {"fsp", "fsp-dimx", "linear", "linear-dimx"} <= set(registry.methods())
    r = cli("train", "--help")
    assert "FSP options" in r.stdout and "Linear options" in r.stdout and "--ars-steps" in r.stdout
    cfg = config_from_argv(["--method", "linear", "--legs", "2"])
    assert type(cfg).__name__ == "LinearConfig" and cfg.dimx is False
    r = cli("train", "--method", "linear-dimx", "--batch-size", "4", "-o", "unused")  # refused before any file
    assert r.returncode == 2 and "--batch-size does not apply to --method linear-dimx" in r.stderr
    r = cli("train", "--method", "no-such-method", "-o", "unused")
    assert r.returncode == 2 and "invalid choice" in r.stderr


def test_a_leg_count_has_its_own_defaults_and_a_resumed_run_keeps_its_own():
    """2 legs get FSP's 30-minute budget, a 2/3 polish and 2 episodes per ARS candidate; a flag given wins even
    where it equals another size's default; other methods keep 20 minutes; --resume takes the checkpoint's value
    unless a flag is given."""
    two, four = (config_from_argv(["--legs", n]).resolved() for n in ("2", "4"))
    assert (two.time_budget, two.polish_fraction, two.fit_episodes) == (30.0, 2 / 3, 2)
    assert (four.time_budget, four.polish_fraction, four.fit_episodes) == (20.0, 0.5, 1)
    given = config_from_argv(["--legs", "2", "--time-budget", "20", "--polish-fraction", "0.5"]).resolved()
    assert (given.time_budget, given.polish_fraction) == (20.0, 0.5)
    assert config_from_argv(["--method", "linear-dimx", "--legs", "2"]).resolved().time_budget == 20.0
    saved = dataclasses.asdict(config_from_argv(["--legs", "4", "--time-budget", "45"]).resolved())
    resumed = config_from_argv(["--legs", "4", "--resume"]).merged_with_saved(saved).resolved()
    assert (resumed.time_budget, resumed.polish_fraction) == (45.0, 0.5)
    longer = config_from_argv(["--legs", "4", "--resume", "--time-budget", "60"]).merged_with_saved(saved)
    assert longer.resolved().time_budget == 60.0


def test_linear_law_is_a_shallow_expression():
    law = linear_law(655)  # a 128-leg global observation
    assert law.count("mul") == 655 and law.count("add") == 655
    best = 0
    stack = []
    for tok in law:  # prefix depth: operators push, leaves pop
        stack.append(2 if tok in ("add", "mul") else 0)
        while stack and stack[-1] == 0:
            stack.pop()
            if stack:
                stack[-1] -= 1
        best = max(best, len(stack))
    assert best <= 12
    assert balanced_sum([["s0"]]) == ["s0"]


def test_linear_methods_train_resume_and_are_exported(tmp_path, cli):
    whole, part = tmp_path / "whole", tmp_path / "part"
    for method in ("linear-dimx", "linear"):
        out = tmp_path / method
        r = cli("train", "--method", method, *LINEAR, "--ars-steps", "2", "-o", str(out))
        assert r.returncode == 0, r.stderr
        policy = Policy.load(out / "policy.json")
        assert policy.dimx == (method == "linear-dimx") and policy.meta["method"] == method
        assert cli("eval", str(out / "policy.json"), "--episodes", "1", "--json").returncode == 0
        assert cli("export", "--lang", "c", str(out / "policy.json"), "-o", str(out / "c")).returncode == 0
    assert cli("train", "--method", "linear-dimx", *LINEAR, "--ars-steps", "4", "-o", str(whole)).returncode == 0
    assert cli("train", "--method", "linear-dimx", *LINEAR, "--ars-steps", "2", "-o", str(part)).returncode == 0
    r = cli("train", "--method", "linear-dimx", *LINEAR, "--ars-steps", "4", "--resume", "-o", str(part))
    assert r.returncode == 0, r.stderr
    rows = lambda d: [{k: v for k, v in row.items() if k not in ("seconds", "wall_seconds")}  # noqa: E731
                      for row in csv.DictReader((d / "metrics.csv").open())]
    assert rows(part) == rows(whole) and [r["iteration"] for r in rows(part)] == ["1", "2", "3", "4"]
    assert json.loads((part / "policy.json").read_text())["expressions"] == \
        json.loads((whole / "policy.json").read_text())["expressions"]


def test_v2_folds_the_state_normalisation_into_the_written_law(tmp_path):
    """ARS V2 searches W (s - mu) / sigma; the law it writes computes exactly that from the raw inputs."""
    import numpy as np

    from fspgen.symbolic import Program, evaluate
    from fspgen.train.linear.config import LinearConfig
    from fspgen.train.linear.trainer import LinearTrainer

    trainer = LinearTrainer(LinearConfig(method="linear-dimx", legs=2, output=str(tmp_path)))
    rng = np.random.default_rng(0)
    X = rng.normal(0.5, 0.1 + np.arange(20) / 4, size=(500, 20))
    X[:, 7] = 0.3  # an input that never moves gets no weight
    trainer.moments.add((len(X), *X.sum(0), *np.square(X).sum(0)))
    mean, std = trainer.moments.mean_std()
    assert np.allclose(mean, X.mean(0)) and np.isinf(std[7])
    assert np.allclose(np.delete(std, 7), np.delete(X.std(0, ddof=1), 7))
    trainer.fitter.theta = 0.05 * rng.normal(size=trainer.fitter.theta.size)
    law = trainer.fitter.theta.reshape(trainer.shape)
    expected = law[:, 0] + np.delete((X - mean) / std, 7, axis=1) @ np.delete(law[:, 1:], 7, axis=1).T
    written = evaluate(Program.from_lists(trainer.fitter.policy(), 20), X)
    assert np.allclose(written, np.clip(expected, -1, 1), atol=1e-4)


def test_the_evaluator_returns_the_moments_of_every_row_a_policy_read():
    import numpy as np

    from fspgen.train.evaluator import EnvSpec, JointEvaluator

    ev = JointEvaluator(EnvSpec(4), (3,), max_steps=40, moments=True)
    (r,) = ev.results([[["s0"], ["s5"]]], [[0.0, np.pi, 0.0, np.pi]])
    count, sums, squares = r.moments[0], np.array(r.moments[1:21]), np.array(r.moments[21:])
    assert count == r.steps * 4  # one 20-value row per leg and step
    assert np.all(squares >= sums ** 2 / count - 1e-9)  # a variance is never negative
    assert JointEvaluator(EnvSpec(4), (3,), max_steps=40).results([[["s0"], ["s5"]]], [[0.0] * 4])[0].moments == ()
