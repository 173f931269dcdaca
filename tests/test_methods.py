"""The method registry: every method trains through the same run loop, its flags come from its config."""

import csv
import dataclasses
import json

from fspgen.policy import Policy
from fspgen.train import config_from_argv, parse_train_argv, registry
from fspgen.train.linear.law import balanced_sum, linear_law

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


def test_a_leg_count_has_its_own_work_budget_and_a_resumed_run_keeps_its_own():
    """Every default budget is work (iterations, steps, episodes) per leg count, with no time cap; --iterations
    alone scales the polish with it; a flag given wins even where it equals a default; --resume keeps the
    checkpoint's values unless a flag is on the command line, whatever its value."""
    two, four, many = (config_from_argv(["--legs", n]).resolved() for n in ("2", "4", "128"))
    assert (two.iterations, two.polish_steps, two.audit_episodes, two.fit_episodes) == (91, 160, 64, 1)  # on its base
    assert config_from_argv(["--legs", "2", "--base-steps", "0"]).resolved().fit_episodes == 2
    assert (four.iterations, four.polish_steps, four.audit_episodes, four.fit_episodes) == (10, 35, 64, 1)  # on its law
    scratch = config_from_argv(["--legs", "4", "--base-steps", "0"]).resolved()  # the search from nothing
    assert (scratch.iterations, scratch.polish_steps, scratch.audit_episodes) == (65, 110, 64)
    assert (many.iterations, many.polish_steps, many.audit_episodes) == (3, 9, 9)
    assert two.time_budget is None and four.time_budget is None
    assert config_from_argv(["--legs", "6"]).resolved().iterations == 50  # nearer 8 than 4 on a log scale
    short = config_from_argv(["--legs", "2", "--iterations", "45"]).resolved()
    assert (short.iterations, short.polish_steps) == (45, round(160 * 45 / 91))
    given = config_from_argv(["--legs", "2", "--iterations", "45", "--polish-steps", "160"]).resolved()
    assert given.polish_steps == 160
    assert config_from_argv(["--method", "linear-dimx", "--legs", "2"]).resolved().ars_steps == 350
    assert config_from_argv(["--method", "dsp-dimx", "--legs", "2"]).resolved().iterations == 91  # per dimension
    assert config_from_argv(["--method", "dsp", "--legs", "8"]).resolved().iterations == 4  # 16 dimensions
    demo = config_from_argv(["--legs", "4", "--budget", "demo", "--polish-steps", "7"]).resolved()
    assert (demo.iterations, demo.polish_steps, demo.fit_objective) == (21, 7, "walk")  # a flag beats the budget
    assert (demo.objective, demo.polish_objective) == ("walk", "")  # the demo keeps walk (DIMX_RECIPE's note)
    saved = dataclasses.asdict(config_from_argv(["--legs", "4", "--iterations", "40", "--lr", "0.01"]).resolved())
    config, flags = parse_train_argv(["--legs", "4", "--resume"])
    resumed = config.merged_with_saved(saved, flags).resolved()
    assert (resumed.iterations, resumed.polish_steps, resumed.lr) == (40, 140, 0.01)  # 35 steps per 10 iterations
    config, flags = parse_train_argv(["--legs", "4", "--resume", "--lr", "0.005", "--time-budget", "60"])
    back = config.merged_with_saved(saved, flags).resolved()  # --lr back to its default, a cap added
    assert (back.lr, back.time_budget, back.iterations) == (0.005, 60.0, 40)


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
    # a checkpoint from before the work counters existed: the resumed run recounts them from metrics.csv
    state = json.loads((part / "checkpoint.json").read_text())
    del state["run"]["work_steps"], state["run"]["walked_at_steps"]
    (part / "checkpoint.json").write_text(json.dumps(state))
    r = cli("train", "--method", "linear-dimx", *LINEAR, "--ars-steps", "4", "--resume", "-o", str(part))
    assert r.returncode == 0, r.stderr
    rows = lambda d: [{k: v for k, v in row.items() if k not in ("seconds", "wall_seconds")}  # noqa: E731
                      for row in csv.DictReader((d / "metrics.csv").open())]
    assert rows(part) == rows(whole) and [r["iteration"] for r in rows(part)] == ["1", "2", "3", "4"]
    assert json.loads((part / "policy.json").read_text())["expressions"] == \
        json.loads((whole / "policy.json").read_text())["expressions"]
    work = lambda d: {k: json.loads((d / "policy.json").read_text())["meta"][k]  # noqa: E731
                      for k in ("env_steps", "walked_at_env_steps")}
    assert work(part) == work(whole) and work(whole)["env_steps"] > 0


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


def test_flags_a_method_does_not_use_are_refused_before_any_work_and_hidden_from_its_help(tmp_path, cli):
    for args, why in ((["--method", "dsp", "--polish-steps", "3"], "--polish-steps does not apply to --method dsp"),
                      (["--method", "dsp-dimx", "--audit-episodes", "3"], "--audit-episodes does not apply"),
                      (["--method", "dsp", "--fit", "ars"], "--fit does not apply to --method dsp")):
        out = tmp_path / "x"
        r = cli("train", *args, "--legs", "2", "-o", str(out))
        assert r.returncode == 2 and why in r.stderr and r.stderr.count("\n") == 1, r.stderr
        assert not out.exists()  # refused before the anchor trained, before any file
    linear = cli("train", "--method", "linear-dimx", "--help").stdout
    assert "--ars-steps" in linear and "--batch-size" not in linear and "--polish-steps" not in linear
    dsp = cli("train", "--method", "dsp", "--help").stdout
    assert "--anchor" in dsp and "--iterations" in dsp and "--polish-steps" not in dsp and "--fit " not in dsp
    everything = cli("train", "--help").stdout
    assert "--ars-steps" in everything and "--polish-steps" in everything


def test_a_linear_law_reads_back_and_anything_else_is_refused():
    import numpy as np
    import pytest

    from fspgen.errors import FspgenError
    from fspgen.train.fitting import instantiate, parametrize
    from fspgen.train.linear.law import coefficients

    template, theta = parametrize([linear_law(5)] * 2, input_gains=False, output_gain=False)
    numbers = np.arange(12, dtype=float) - 5.5
    assert np.allclose(coefficients(instantiate(template, numbers), 5), numbers.reshape(2, 6))
    assert np.allclose(coefficients([["sub", "s1", "mul", "2.0", "add", "s0", "0.5"]], 3), [[-1.0, -2.0, 1.0, 0.0]])
    for nonlinear in (["mul", "s0", "s1"], ["sin", "s0"]):
        with pytest.raises(FspgenError, match="expression 0 is not a linear law"):
            coefficients([nonlinear], 3)


def test_unfold_inverts_the_v2_fold_and_keeps_a_constant_input_s_part():
    import numpy as np

    from fspgen.train.fitting import Feedback

    law = Feedback((0, 1, 2), ((1, 2, 3), (5, 6, 7)), (0, 4))
    mean, std = np.array([0.5, -1.0, 2.0]), np.array([2.0, np.inf, 0.25])
    raw = np.array([0.3, 1.0, -2.0, 4.0, -0.7, 0.5, 3.0, -1.0])
    searched = law.unfold(raw, mean, std)
    assert searched[2] == 0.0 and searched[6] == 0.0  # the input that never moved has no search weight
    back = law.fold(searched, mean, std)
    X = np.column_stack([np.linspace(-3, 3, 7), np.full(7, mean[1]), np.linspace(1, 2, 7)])  # s1 stays at its mean
    act = lambda n: np.stack([n[0] + X @ n[1:4], n[4] + X @ n[5:8]])  # noqa: E731
    assert np.allclose(act(back), act(raw))


def test_a_linear_run_starts_from_a_dimx_law_un_shared(tmp_path, cli):
    """--start-from: a linear-dimx law in a global run is each leg's own copy, the first step's candidates are
    that law plus noise (V2-t's normalisation measured on it first), and a law that is not linear is refused."""
    import numpy as np

    from fspgen.train.linear.config import LinearConfig
    from fspgen.train.linear.law import coefficients
    from fspgen.train.linear.trainer import LinearTrainer
    from fspgen.unshare import unshare

    dimx = tmp_path / "dimx"
    r = cli("train", "--method", "linear-dimx", *LINEAR, "--legs", "2", "--ars-steps", "3", "-o", str(dimx))
    assert r.returncode == 0, r.stderr
    start = Policy.load(dimx / "policy.json")
    trainer = LinearTrainer(LinearConfig(method="linear", dimx=False, legs=2, output=str(tmp_path / "g"), workers=1,
                                         start_from=str(dimx / "policy.json"), ars_directions=2, ars_keep=1))
    trainer.start()
    try:
        trainer._take_start_law()
    finally:
        trainer.close()
    expected = coefficients(unshare(start).expressions, trainer.shape[1] - 1)
    assert np.allclose(coefficients(trainer.fitter.policy(), trainer.shape[1] - 1), expected, atol=1e-6)
    assert np.all(trainer.fitter.scale == 1.0) and trainer.env_steps > 0
    out = tmp_path / "global"
    r = cli("train", "--method", "linear", *LINEAR, "--legs", "2", "--ars-steps", "2", "--start-from",
            str(dimx / "policy.json"), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert not Policy.load(out / "policy.json").dimx
    pruned = tmp_path / "pruned"  # --max-terms 3: each joint keeps its 3 largest normalised weights
    r = cli("train", "--method", "linear", *LINEAR, "--legs", "2", "--ars-steps", "2", "--max-terms", "3",
            "--start-from", str(dimx / "policy.json"), "-o", str(pruned))
    assert r.returncode == 0, r.stderr
    small = Policy.load(pruned / "policy.json")
    assert all(len(e) <= 13 for e in small.expressions) and small.meta["tokens"] == [len(e) for e in small.expressions]
    assert all(np.count_nonzero(row[1:]) <= 3 for row in coefficients(small.expressions, trainer.shape[1] - 1))
    r = cli("train", "--method", "linear", "--resume", "--ars-steps", "3", "-o", str(pruned))
    assert r.returncode == 0, r.stderr
    assert all(len(e) <= 13 for e in Policy.load(pruned / "policy.json").expressions)
    r = cli("train", "--method", "linear", *LINEAR, "--legs", "2", "--max-terms", "3", "-o", str(tmp_path / "no"))
    assert r.returncode == 2 and "--max-terms" in r.stderr and "needs --start-from" in r.stderr
    (dimx / "policy.json").unlink()  # a resumed run needs its checkpoint, not the law it started from
    r = cli("train", "--method", "linear", "--resume", "--ars-steps", "3", "-o", str(out))
    assert r.returncode == 0, r.stderr
    r = cli("train", "--method", "linear-dimx", *LINEAR, "--legs", "2", "--ars-steps", "1", "--side", "--start-from",
            "exports/fsp-dimx-legs2/policy.json", "-o", str(tmp_path / "refused"))
    assert r.returncode != 0 and "is not a linear law" in r.stderr and "Traceback" not in r.stderr


def test_operators_limits_what_the_search_samples(tmp_path):
    """--operators: the run's library holds the operators given, in the language's order however the flag spells
    them (a run's token ids do not depend on the spelling), and the generator samples no other."""
    import torch

    from fspgen.symbolic import OPERATORS
    from fspgen.train.fsp.config import FSPConfig
    from fspgen.train.fsp.shared import RunContext
    from fspgen.train.generator import PolicyGenerator

    ctx = RunContext(FSPConfig(legs=2, operators="cos, mul,add,sub,sin", output=str(tmp_path / "x")), lambda: None)
    assert [t for t in ctx.library.tokens if t in OPERATORS] == ["add", "sub", "mul", "sin", "cos"]
    torch.manual_seed(0)
    sampled = {t for policy in PolicyGenerator(ctx.library, 2).sample(512).tokens for e in policy for t in e}
    assert sampled & set(OPERATORS) == {"add", "sub", "mul", "sin", "cos"}
    everything = RunContext(FSPConfig(legs=2, output=str(tmp_path / "y")), lambda: None)
    assert [t for t in everything.library.tokens if t in OPERATORS] == list(OPERATORS)


def test_side_gives_the_shared_law_a_weight_on_each_leg_s_side(tmp_path, cli):
    """--side: the linear-dimx law and the FSP generator read s20 = cos(phi_i), the policy file says so by reading
    it, and the C export verifies; without the flag nothing reads it, and the flag is refused where a method has
    no shared leg row to add it to (a global law, the TD3 actor of 20 inputs) or a run cannot read it."""
    from fspgen.train.fsp.config import FSPConfig
    from fspgen.train.fsp.shared import RunContext

    out = tmp_path / "side"
    r = cli("train", "--method", "linear-dimx", *LINEAR, "--legs", "2", "--ars-steps", "2", "--side", "-o", str(out))
    assert r.returncode == 0, r.stderr
    law = Policy.load(out / "policy.json")
    assert law.reads_side and all("s20" in e for e in law.expressions)
    assert cli("verify", "--lang", "c", str(out / "policy.json")).returncode == 0
    plain = tmp_path / "plain"
    assert cli("train", "--method", "linear-dimx", *LINEAR, "--legs", "2", "--ars-steps", "1", "-o",
               str(plain)).returncode == 0
    assert not Policy.load(plain / "policy.json").reads_side
    r = cli("train", "--method", "linear-dimx", *LINEAR, "--legs", "2", "--ars-steps", "1", "--start-from",
            str(out / "policy.json"), "-o", str(tmp_path / "blind"))
    assert r.returncode == 2 and "reads the side input s20; train with --side" in r.stderr
    for method, why in (("linear", "Dim-X methods only"), ("nn-dimx", "does not apply")):
        r = cli("train", "--method", method, "--legs", "2", "--side", "-o", str(tmp_path / method))
        assert r.returncode == 2 and why in r.stderr and "Traceback" not in r.stderr, r.stderr
    on, off = (RunContext(FSPConfig(legs=2, side=s, output=str(tmp_path / "x")), lambda: None) for s in (True, False))
    assert "s20" in on.library.tokens and "s20" not in off.library.tokens and "s19" in off.library.tokens
