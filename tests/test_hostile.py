"""Hostile input: what a file or a flag can try, and the one-line refusal (or correct result) it gets."""

import json
import time
import subprocess
import sys

import pytest
import torch

from fspgen import FspgenError
from fspgen.export import render
from fspgen.gaits import hand_gait
from fspgen.policy import Policy
from fspgen.symbolic import Program

TINY = ["--legs", "2", "--base-steps", "0", "--iterations", "1", "--batch-size", "4", "--episode-steps", "20", "--episodes", "1",
        "--workers", "1", "--max-len", "8", "--validate-episodes", "1", "--confirm-episodes", "2", "--fit", "none"]


def _one_line_error(r, *words):
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    for w in words:
        assert w in r.stderr, r.stderr


def test_file_name_cannot_inject_code_into_the_python_export(tmp_path, cli):
    name = 'q"""; open("PWNED", "w"); """\n*/ x.json'
    path = tmp_path / name
    hand_gait(2).save(path)
    r = cli("export", "--lang", "python", str(path), "-o", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    r = cli("export", "--lang", "c", str(path), "-o", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    run = subprocess.run([sys.executable, "-c", "import fsp_policy; print(fsp_policy.ACT_DIM)"],
                         cwd=tmp_path / "out", capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout.strip() == "4", run.stderr
    assert not (tmp_path / "out" / "PWNED").exists()
    cc = subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-fsyntax-only", "fsp_policy.c"], cwd=tmp_path / "out",
                        capture_output=True, text=True)
    assert cc.returncode == 0, cc.stderr  # the name did not end the comment


class _Evil:
    def __reduce__(self):
        import os

        return (os.system, ("touch PWNED",))


def test_a_crafted_checkpoint_is_not_unpickled(tmp_path, cli):
    run = tmp_path / "run"
    run.mkdir()
    torch.save({"config": {"method": "fsp-dimx"}, "payload": _Evil()}, run / "checkpoint.pt")
    r = cli("train", *TINY, "--resume", "-o", str(run), cwd=tmp_path)
    _one_line_error(r, "checkpoint")
    assert not (tmp_path / "PWNED").exists()


def test_truncated_checkpoint_and_contradicting_resume_flags(tmp_path, cli):
    run = tmp_path / "run"
    assert cli("train", *TINY, "-o", str(run)).returncode == 0
    r = cli("train", *TINY, "--legs", "8", "--resume", "-o", str(run))
    _one_line_error(r, "--legs 8 contradicts")
    metrics = (run / "metrics.csv").read_bytes()
    with (run / "metrics.csv").open("r+b") as f:  # a resume reads the run's own record under a bound too
        f.truncate(65 << 20)
    _one_line_error(cli("train", *TINY, "--resume", "-o", str(run)), "metrics.csv", "larger than 64 MB")
    (run / "metrics.csv").write_bytes(metrics)
    data = (run / "checkpoint.pt").read_bytes()
    (run / "checkpoint.pt").write_bytes(data[: len(data) // 2])
    _one_line_error(cli("train", *TINY, "--resume", "-o", str(run)), "checkpoint")


def test_a_checkpoint_is_read_only_from_a_bounded_regular_file(tmp_path, cli):
    """A FIFO named checkpoint.pt would block a resume forever and a huge file would be mapped into memory:
    both are refused in one line before torch reads a byte."""
    import os

    from fspgen.reading import read_torch_checkpoint

    run = tmp_path / "run"
    run.mkdir()
    os.mkfifo(run / "checkpoint.pt")
    _one_line_error(cli("train", *TINY, "--resume", "-o", str(run)), "not a regular file")
    big = tmp_path / "big.pt"
    torch.save({"config": {"method": "fsp-dimx"}, "weights": torch.zeros(64)}, big)
    assert read_torch_checkpoint(big, "FSP")["config"] == {"method": "fsp-dimx"}
    with pytest.raises(FspgenError, match="larger than any checkpoint"):
        read_torch_checkpoint(big, "FSP", limit=big.stat().st_size - 1)


@pytest.mark.parametrize("token", ["s²", "s١", "s01", "1_000", "1.0 ", "１.0", "nan", "inf", "1e9999", "1" * 41])
def test_odd_tokens_are_refused(token):
    with pytest.raises(FspgenError):
        Program.from_lists([["add", "s0", token]], 20)


def test_constants_outside_float32_are_refused_by_the_c_export(tmp_path, cli):
    p = hand_gait(2).to_dict()
    p["expressions"][0] = ["mul", "1e39", "s5"]
    path = tmp_path / "big.json"
    path.write_text(json.dumps(p))
    _one_line_error(cli("export", "--lang", "c", str(path), "-o", str(tmp_path / "o")), "float32")
    assert cli("export", "--lang", "python", str(path), "-o", str(tmp_path / "o")).returncode == 0


@pytest.mark.parametrize("lang,prefix,why", [("c", "f32", "collides"), ("c", "_X", "reserved"),
                                             ("c", "int", "keyword"), ("python", "math", "standard library"),
                                             ("python", "class", "reserved"), ("c", "p" * 300, "at most")])
def test_bad_prefixes_are_refused(lang, prefix, why):
    with pytest.raises(FspgenError, match=why):
        render(hand_gait(2), lang, prefix=prefix)


def test_policy_round_trip_still_exact():
    p = hand_gait(4)
    assert Policy.from_dict(json.loads(json.dumps(p.to_dict()))).expressions == p.expressions


def _policy_file(tmp_path, text, name="p.json"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


GOOD = json.dumps(hand_gait(2).to_dict())


@pytest.mark.parametrize("content,why", [
    (b"", "not valid JSON"),
    ("\u00e9".encode("latin-1"), "not UTF-8"),
    (GOOD.encode("utf-16"), "not UTF-8"),
    ("[" * 100000 + "]" * 100000, "nested"),
    (GOOD.replace('"legs": 2', '"legs": ' + "9" * 5000), "characters"),
    (GOOD.replace('"legs": 2', '"legs": 2, "legs": 128'), "duplicate key"),
    (GOOD.replace('"omega": 0.10471975511965977', '"omega": NaN'), "NaN"),
    (GOOD.replace("[0.0, 3.141592653589793]", "[0.0, 1e20]"), "phases"),
    (GOOD.replace('"format": "fspgen-policy"', '"format": {"fspgen-policy": 1}'), "format"),
    (GOOD.replace('"format": "fspgen-policy"', '"format": ["fspgen-policy"]'), "format"),
])
def test_malformed_policy_files_get_one_line(tmp_path, cli, content, why):
    path = _policy_file(tmp_path, content)
    for cmd in ("show", "export"):
        extra = ["--lang", "c", "-o", str(tmp_path / "o")] if cmd == "export" else []
        _one_line_error(cli(cmd, str(path), *extra), why)
    assert not (tmp_path / "o").exists()


def test_an_error_repeats_a_hostile_value_and_name_in_one_short_line(tmp_path, cli):
    """A value from the file is repeated cut short (a 4 MB token is not a 4 MB message), and a file name holding a
    newline or a terminal escape is printed escaped (the error stays one line)."""
    doc = hand_gait(2).to_dict()
    doc["expressions"][0] = ["x" * 100_000]
    path = _policy_file(tmp_path, json.dumps(doc), name="bad\nname\x1b[2J.json")
    r = cli("show", str(path))
    _one_line_error(r, "unknown token", "bad\\nname\\x1b[2J.json")
    assert len(r.stderr) < 300 + len(str(tmp_path)), r.stderr


def test_special_files_and_deep_expressions(tmp_path, cli):
    (tmp_path / "zero.json").symlink_to("/dev/zero")
    _one_line_error(cli("show", str(tmp_path / "zero.json")), "not a regular file")
    for depth in (200, 5000):
        doc = hand_gait(2).to_dict()
        doc["expressions"][0] = ["sin"] * depth + ["s5"]
        _one_line_error(cli("show", str(_policy_file(tmp_path, json.dumps(doc), f"d{depth}.json"))), "nested deeper")


def test_outputs_are_all_or_nothing(tmp_path, cli):
    gait = _policy_file(tmp_path, GOOD)
    out = tmp_path / "out"
    out.mkdir()
    (out / "fsp_policy.c").mkdir()  # the .c cannot be written: the .h must not appear either
    r = cli("export", "--lang", "c", str(gait), "-o", str(out))
    _one_line_error(r, "cannot write")
    assert sorted(p.name for p in out.iterdir()) == ["fsp_policy.c"]
    _one_line_error(cli("export", "--lang", "c", str(gait), "-o", "/proc/fspgen-out"), "cannot")


def test_train_refuses_foreign_or_impossible_output(tmp_path, cli):
    other = tmp_path / "other"
    other.mkdir()
    (other / "policy.json").write_text(GOOD)
    (other / "metrics.csv").write_text("iteration\n1\n")
    _one_line_error(cli("train", *TINY, "-o", str(other)), "already holds a run")
    afile = tmp_path / "afile"
    afile.write_text("x")
    _one_line_error(cli("train", *TINY, "-o", str(afile)), "not a directory")
    _one_line_error(cli("train", *TINY, "--legs", "5", "-o", str(tmp_path / "new")), "legs")
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("expr", [["sin", "mul", "s5", "mul", "5.0", "mul", "5.0", "mul", "5.0", "mul", "5.0",
                                   "mul", "5.0", "mul", "5.0", "5.0"],
                                  ["sin", "exp", "exp", "exp", "s7"]])
def test_ill_conditioned_expressions_are_refused_for_float32(tmp_path, cli, expr):
    doc = hand_gait(2).to_dict()
    doc["expressions"][0] = expr
    path = _policy_file(tmp_path, json.dumps(doc), "ill.json")
    _one_line_error(cli("export", "--lang", "c", str(path), "-o", str(tmp_path / "o")), "float32")
    assert cli("export", "--lang", "python", str(path), "-o", str(tmp_path / "o")).returncode == 0


def test_simplification_size_bound_keeps_show_fast(tmp_path, cli):
    doc = hand_gait(2).to_dict()
    doc["expressions"][0] = ["sin", "exp"] * 10 + ["s5"]  # 20 nested calls: sympy's simplify would take minutes
    path = _policy_file(tmp_path, json.dumps(doc), "nest.json")
    t0 = time.perf_counter()
    r = cli("show", str(path))
    # the size bound is what is tested (the whole is past it, so it goes term by term); the time bound only
    # catches a simplification that ignores it (minutes), with room for a loaded machine
    assert r.returncode == 0 and "simplified term by term" in r.stdout and time.perf_counter() - t0 < 120


def test_a_run_folder_with_planted_links_is_refused(tmp_path, capsys):
    """A run file that is a symbolic link (even a dangling one) would be written where it points."""
    from fspgen.cli import main
    from test_train import TINY

    for name in ("config.json", "metrics.csv", "policy.json", "checkpoint.pt", "run.lock"):
        run = tmp_path / f"run-{name}"
        run.mkdir()
        target = tmp_path / f"target-{name}"
        (run / name).symlink_to(target)
        assert main(["train", *TINY, "-o", str(run)]) == 2
        err = capsys.readouterr().err
        assert "symbolic link" in err and err.count("\n") == 1, err
        assert not target.exists()


def test_a_second_writer_of_a_run_folder_is_refused_naming_the_holder(tmp_path, capsys):
    import signal
    import subprocess
    import sys

    from conftest import spawn, wait_running
    from test_train import TINY

    run = tmp_path / "run"
    first = spawn([sys.executable, "-m", "fspgen.cli", "train", *TINY, "--iterations", "1000", "-o", str(run)],
                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_running(run, first, rows=1)
        from fspgen.cli import main

        assert main(["train", *TINY, "--iterations", "3", "--resume", "-o", str(run)]) == 2
        err = capsys.readouterr().err
        assert f"in use by another fspgen run (pid {first.pid})" in err and err.count("\n") == 1, err
        assert main(["train", *TINY, "--seed", "2", "-o", str(run)]) == 2  # a fresh run: the folder holds one
        assert "already holds a run" in capsys.readouterr().err
    finally:
        first.send_signal(signal.SIGINT)
        assert first.wait(timeout=120) == 130
    rows = (run / "metrics.csv").read_text().splitlines()
    assert len(rows) == len(set(rows))  # no row written twice


@pytest.mark.parametrize("args, why", [
    (["eval", "exports/hand_gait_2/policy.json", "--seed", "-1"], "--seed must be at least 0"),
    (["eval", "exports/hand_gait_2/policy.json", "--episodes", "0"], "--episodes must be at least 1"),
    (["env", "--steps", "0"], "--steps must be at least 1"),
    (["env", "--seed", "-1"], "--seed must be at least 0"),
    (["verify", "exports/hand_gait_2/policy.json", "--seeds", "0"], "--seeds must be at least 1"),
    (["bench", "exports/hand_gait_2/policy.json", "--repeats", "-1"], "--repeats must be at least 1"),
    (["mcu", "exports/hand_gait_2/policy.json", "--target", "atmega328p", "--vectors", "0", "-o", "x"],
     "--vectors must be at least 1"),
    (["experiment", "--episodes", "0"], "--episodes must be at least 1"),
    (["train", "--seed", "-5"], "--seed must be at least 0"),
    (["train", "--seed", "100000000000000000000000"], "--seed must be below 2^32"),
    (["train", "--lr", "nan"], "--lr must be a positive number"),
    (["train", "--lr", "-1"], "--lr must be a positive number"),
    (["train", "--entropy-weight", "nan"], "--entropy-weight must be a non-negative number"),
    (["train", "--workers", "10000"], "--workers 10000: at most"),
    (["train", "--period", "1"], "--period must be at least 2"),
    (["train", "--method", "fsp-dimx", "--legs", "0"], "legs must be an even number from 2 to 128, got 0"),
    (["train", "--method", "dsp", "--legs", "-2"], "legs must be an even number from 2 to 128, got -2"),
    # the 2-leg recipe's base law takes the run's held-out judge, and needs one episode
    (["train", "--method", "fsp-dimx", "--legs", "2", "--validate-episodes", "0"], "--validate-episodes must be at least 1"),
])
def test_out_of_range_numbers_are_refused_in_one_line_before_any_work(args, why, tmp_path, capsys, monkeypatch):
    from pathlib import Path

    from fspgen.cli import main

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    out = ["-o", str(tmp_path / "run")] if args[0] in ("train", "experiment") else []
    assert main([*args, *out]) == 2
    err = capsys.readouterr().err
    assert why in err and err.count("\n") == 1, err
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("setting, why", [
    ("legs=4", "legs names the cell; choose it with --methods, --legs or --seeds"),
    ("seed=3", "seed names the cell"),
    ("bogus_key=1", "linear-dimx at 2 legs: unrecognized arguments: --bogus-key 1"),
    ("time_budget=-1", "--time-budget must be a positive number of minutes"),
    ("ars_steps=abc", "invalid int value: 'abc'"),
])
def test_an_experiment_grid_is_checked_before_any_cell_trains(setting, why, tmp_path, capsys):
    """``--set`` cannot rename a cell (results.csv would say 2 legs of a 4-leg policy), and a value no cell's
    ``fspgen train`` takes is refused before the first cell runs, not after every cell failed."""
    from fspgen.cli import main

    out = tmp_path / "exp"
    assert main(["experiment", "--methods", "linear-dimx", "--legs", "2", "--set", setting, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert why in err and err.count("\n") == 1, err
    assert not out.exists()


def test_an_experiment_whose_cells_all_fail_keeps_the_folder_s_results(tmp_path, capsys):
    from fspgen.cli import main
    from fspgen.experiment.grid import Cell

    out = tmp_path / "exp"
    cell = Cell("linear-dimx", 2, 0).folder(out)
    cell.mkdir(parents=True)
    (cell / "config.json").symlink_to(tmp_path / "elsewhere.json")  # the cell's training refuses the folder
    (out / "results.csv").write_text("kept\n")
    (out / "tables.md").write_text("kept\n")
    assert main(["experiment", "--methods", "linear-dimx", "--legs", "2", "--budget", "smoke", "--no-gifs",
                 "-o", str(out)]) == 2
    assert "no cell finished" in capsys.readouterr().err
    assert (out / "results.csv").read_text() == (out / "tables.md").read_text() == "kept\n"


def _tiny_network(dimx: bool):
    import numpy as np

    from fspgen.nn_policy import NNPolicy
    from fspgen.spec import LEG_ACT_DIM, LEG_OBS_DIM, act_dim, obs_dim

    rng = np.random.default_rng(0)
    n_in, n_out = (LEG_OBS_DIM, LEG_ACT_DIM) if dimx else (obs_dim(2), act_dim(2))
    return NNPolicy(legs=2, weights=[rng.normal(size=(8, n_in)), rng.normal(size=(n_out, 8))],
                    biases=[np.zeros(8), np.zeros(n_out)], dimx=dimx, phases=[0.0, 3.14159] if dimx else None)


@pytest.mark.parametrize("kind", ["symbolic", "nn", "nn-dimx"])
def test_the_python_export_refuses_an_observation_of_the_wrong_length(kind, tmp_path, cli):
    """The same contract as the reference (``Policy.act``): an observation of another length is an error, not
    actions computed from the wrong sensors or a bare IndexError."""
    import importlib.util

    if kind == "symbolic":
        policy_file = "exports/hand_gait_2/policy.json"
    else:
        policy_file = str(tmp_path / "net.json")
        _tiny_network(kind == "nn-dimx").save(policy_file)
    r = cli("export", "--lang", "python", policy_file, "-o", str(tmp_path / "py"))
    assert r.returncode == 0, r.stderr
    spec = importlib.util.spec_from_file_location("exported", tmp_path / "py" / "fsp_policy.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert len(module.step(0, [0.0] * module.OBS_DIM)) == module.ACT_DIM
    for n in (module.OBS_DIM - 1, module.OBS_DIM + 1, 100):
        with pytest.raises(ValueError, match=f"observation must have {module.OBS_DIM} values, got {n}"):
            module.step(0, [0.0] * n)


def test_a_clock_slower_than_a_million_steps_is_refused(tmp_path, cli):
    doc = json.loads(open("exports/hand_gait_2/policy.json").read())
    doc["env"] = {k: v for k, v in doc["env"].items() if k != "omega"} | {"period": 10 ** 30}
    path = tmp_path / "slow.json"
    path.write_text(json.dumps(doc))
    _one_line_error(cli("export", "--lang", "c", str(path), "-o", str(tmp_path / "c")), "env.period", "1000000")
    assert not (tmp_path / "c").exists()
    _one_line_error(cli("train", "--period", "2000000", "-o", str(tmp_path / "run")), "--period must be at most")


@pytest.mark.parametrize("text, why", [
    ('{"format": "fspgen-linear-checkpoint", "iteration": Infinity}', "Infinity"),
    ("[" * 5000 + "]" * 5000, "nested"),
    ('{"format": "fspgen-linear-checkpoint", "wall": NaN}', "NaN"),
])
def test_state_files_are_read_by_the_strict_reader(text, why, tmp_path, cli):
    """checkpoint.json, config.json and result.json go through the policy files' reader: no NaN/Infinity,
    bounded nesting and size, one line naming the cause."""
    run = tmp_path / "run"
    r = cli("train", "--method", "linear-dimx", "--legs", "2", "--ars-steps", "1", "--ars-directions", "1",
            "--ars-keep", "1", "--validate-episodes", "1", "--confirm-episodes", "0", "--workers", "1", "-o", str(run))
    assert r.returncode == 0, r.stderr
    (run / "checkpoint.json").write_text(text)
    _one_line_error(cli("train", "--resume", "-o", str(run)), "checkpoint", why)
    (run / "config.json").write_text(text)
    _one_line_error(cli("train", "--resume", "-o", str(run)), "config.json")


@pytest.mark.parametrize("args, why", [
    (["env", "--legs", "2", "--render", "{tmp}"], "the output must be a .gif file"),
    (["env", "--legs", "2", "--render", "{tmp}/frames.txt"], "the output must be a .gif file"),
    (["env", "--legs", "2", "--render", "/proc/fspgen/x.gif"], "cannot write the output"),
    (["train", "--constants", "abc", "-o", "{tmp}/run"], "--constants: 'abc' is not a finite decimal number"),
    (["train", "--constants", "0.1,inf", "-o", "{tmp}/run"], "--constants: 'inf' is not a finite decimal number"),
    (["train", "--operators", "add,tanh", "-o", "{tmp}/run"], "--operators: 'tanh' is not an operator"),
    (["train", "--operators", ",", "-o", "{tmp}/run"], "--operators: at least one of add, sub"),
    (["train", "--method", "fsp", "--legs", "2", "--phases", "wave", "-o", "{tmp}/run"],
     "--phases applies to Dim-X methods only"),
    (["export", "--lang", "c", "exports/hand_gait_2/policy.json", "-o", ""], "-o/--output: empty"),
])
def test_outputs_and_flags_that_cannot_work_are_refused_before_any_file(args, why, tmp_path, capsys, monkeypatch):
    from pathlib import Path

    from fspgen.cli import main

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    before = set(Path(".").iterdir())
    assert main([a.replace("{tmp}", str(tmp_path)) for a in args]) == 2
    err = capsys.readouterr().err
    assert why in err and err.count("\n") == 1, err
    assert not (tmp_path / "run").exists() and set(Path(".").iterdir()) == before


def test_a_render_replaces_a_planted_link_instead_of_writing_through_it(tmp_path, cli):
    target = tmp_path / "elsewhere.gif"
    (tmp_path / "out.gif").symlink_to(target)
    r = cli("env", "--legs", "2", "--steps", "3", "--render", str(tmp_path / "out.gif"))
    assert r.returncode == 0, r.stderr
    assert not target.exists() and not (tmp_path / "out.gif").is_symlink()
    assert (tmp_path / "out.gif").stat().st_mode & 0o044  # readable like any file the user writes


def test_a_network_whose_activations_exceed_the_ram_is_refused_before_the_project(tmp_path, cli):
    """Its 2,520 weights fit the ATmega328P's flash; its two 500-wide activation buffers (4 KB) do not fit 2 KB."""
    import numpy as np

    from fspgen.nn_policy import NNPolicy
    from fspgen.spec import LEG_ACT_DIM, LEG_OBS_DIM

    widths = [LEG_OBS_DIM, 1, 500, LEG_ACT_DIM]
    rng = np.random.default_rng(0)
    NNPolicy(legs=2, weights=[rng.normal(size=(o, i)) for i, o in zip(widths, widths[1:])],
             biases=[np.zeros(o) for o in widths[1:]], dimx=True, phases=[0.0, 3.14159]).save(tmp_path / "wide.json")
    r = cli("mcu", str(tmp_path / "wide.json"), "--target", "atmega328p", "-o", str(tmp_path / "proj"))
    _one_line_error(r, "B of RAM", "activation buffers", "atmega328p")
    assert not (tmp_path / "proj").exists()


@pytest.mark.parametrize("hidden", [0, 1, 2])
def test_the_network_c_export_compiles_warning_free_at_any_depth(hidden, tmp_path, cli):
    import shutil

    import numpy as np

    from fspgen.nn_policy import NNPolicy
    from fspgen.spec import LEG_ACT_DIM, LEG_OBS_DIM

    widths = [LEG_OBS_DIM, *[8] * hidden, LEG_ACT_DIM]
    rng = np.random.default_rng(hidden)
    NNPolicy(legs=2, weights=[rng.normal(size=(o, i)) for i, o in zip(widths, widths[1:])],
             biases=[np.zeros(o) for o in widths[1:]], dimx=True, phases=[0.0, 3.14159]).save(tmp_path / "net.json")
    assert cli("export", "--lang", "c", str(tmp_path / "net.json"), "-o", str(tmp_path / "c")).returncode == 0
    gcc = subprocess.run([shutil.which("gcc"), "-std=c99", "-Wall", "-Wextra", "-Werror", "-c",
                          str(tmp_path / "c" / "fsp_policy.c"), "-o", str(tmp_path / "p.o")], capture_output=True, text=True)
    assert gcc.returncode == 0, gcc.stderr
    assert cli("verify", str(tmp_path / "net.json"), "--seeds", "1").returncode == 0


def _with(doc: dict, path: str, value):
    import copy

    doc = copy.deepcopy(doc)
    *parents, last = path.split(".")
    node = doc
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    node[int(last) if isinstance(node, list) else last] = value
    return doc


@pytest.mark.parametrize("kind", ["symbolic", "nn"])
@pytest.mark.parametrize("path, value, why", [
    ("dimx.phases", [1e20, 0.0], "within ±1000 rad"),
    ("dimx.phases", "ab", "must be a list of 2 numbers"),
    ("dimx.phases", {}, "must be a list of 2 numbers"),
    ("dimx.phases", ["0", "1"], "every phase must be a number"),
    ("dimx.phases", [True, False], "every phase must be a number"),
    ("dimx.phases", [0.0], "1 phases for 2 legs"),
    ("dimx.pattern", "wave", "dimx.pattern: unknown field"),
])
def test_both_policy_kinds_check_phases_by_one_rule(kind, path, value, why, tmp_path, cli):
    doc = json.loads(open("exports/hand_gait_2/policy.json").read()) if kind == "symbolic" else \
        _tiny_network(True).to_dict()
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_with(doc, path, value)))
    _one_line_error(cli("eval", str(bad), "--episodes", "1"), why)


@pytest.mark.parametrize("path, why", [("network.precision", "network.precision: unknown field"),
                                       ("network.layers.0.dropout", "network.layers[0].dropout: unknown field")])
def test_unknown_network_fields_are_refused(path, why, tmp_path, cli):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_with(_tiny_network(True).to_dict(), path, 0.5)))
    _one_line_error(cli("show", str(bad)), why)


@pytest.mark.parametrize("dimx", [True, False], ids=["nn-dimx", "nn"])
def test_network_exports_follow_the_reference_on_non_finite_sensors(dimx, tmp_path):
    """NaN and ±inf in any sensor: the reference, the C and the Python export give the same actions."""
    import numpy as np

    from fspgen.export import export
    from fspgen.harness.recording import build_controller
    from fspgen.harness.toolchain import HostController, build_shared

    policy = _tiny_network(dimx)
    export(policy, "c", tmp_path)
    c = HostController(build_shared(tmp_path / "fsp_policy.c", tmp_path / "lib.so"), "fsp_policy", policy.act_dim)
    py = build_controller(policy, "python", tmp_path / "py")
    rng = np.random.default_rng(0)
    for k in range(270):
        obs = rng.uniform(-1, 1, policy.obs_dim)
        bad = rng.choice(policy.obs_dim, size=1 + k % 3, replace=False)
        obs[bad] = rng.choice([np.nan, np.inf, -np.inf], size=bad.size)
        ref = policy.act(obs, k)
        np.testing.assert_allclose(py(obs, k), ref, atol=1e-9, err_msg=str(obs))
        np.testing.assert_allclose(c(obs, k), ref, atol=2e-4, err_msg=str(obs))


@pytest.mark.parametrize("scale, why", [(1e39, "holds a non-finite weight"), (1e38, "too large for float32")])
def test_a_network_outside_float32_is_refused_by_the_c_export(scale, why, tmp_path, cli):
    from fspgen.nn_policy import NNPolicy

    net = _tiny_network(True)
    NNPolicy(legs=2, weights=[net.weights[0] * scale, net.weights[1]], biases=net.biases, dimx=True,
             phases=net.phases).save(tmp_path / "big.json")
    _one_line_error(cli("export", "--lang", "c", str(tmp_path / "big.json"), "-o", str(tmp_path / "c")), why)
    assert not (tmp_path / "c").exists()
    if scale < 3.4e38:  # a float32-finite file: the float64 Python export keeps it
        assert cli("export", "--lang", "python", str(tmp_path / "big.json"), "-o", str(tmp_path / "py")).returncode == 0


def test_every_command_holds_policy_json_to_its_own_size_bound(tmp_path, cli):
    """The CLI reads either kind through one registry; a 5 MB policy.json is refused at once (its bound is
    4 MB), though a network file may be larger."""
    doc = json.loads(open("exports/hand_gait_2/policy.json").read())
    doc["meta"] = {"padding": "x" * (5 << 20)}
    big = tmp_path / "big.json"
    big.write_text(json.dumps(doc))
    t0 = time.perf_counter()
    _one_line_error(cli("show", str(big)), "a fspgen-policy file may have at most 4194304")
    assert time.perf_counter() - t0 < 30
    net = _tiny_network(True)
    net.meta = {"padding": "x" * (5 << 20)}
    net.save(tmp_path / "net.json")
    assert cli("show", str(tmp_path / "net.json")).returncode == 0


@pytest.mark.parametrize("math", ["libm", "fast", "simd"])
def test_an_action_that_overflows_float32_saturates_like_the_reference(math, tmp_path):
    """A hip of five exp(s1) reaches 2.7e43 at s1 = 20: float32 overflows to inf where float64 does not. The
    finish rule (NaN -> 0, then clip) gives both forms the same full-torque action, on sensors far outside the
    sensor box as well (|s| up to 40: a hull speed after a fall, a corrupted sensor)."""
    import numpy as np

    from fspgen.export import export
    from fspgen.harness.recording import build_controller
    from fspgen.harness.toolchain import HostController, build_shared

    five = ["mul"] * 4 + ["exp", "s1"] * 5
    policy = Policy(legs=2, expressions=[five, ["sub", "s2"] + five], phases=[0.0, 3.14159])
    export(policy, "c", tmp_path, math=math)
    c = HostController(build_shared(tmp_path / "fsp_policy.c", tmp_path / "lib.so"), "fsp_policy", policy.act_dim)
    py = build_controller(policy, "python", tmp_path / "py")
    rng = np.random.default_rng(1)
    for k in range(200):
        obs = rng.uniform(-40, 40, policy.obs_dim)
        ref = policy.act(obs, k)
        np.testing.assert_allclose(py(obs, k), ref, atol=1e-9)
        np.testing.assert_allclose(c(obs, k), ref, atol=2e-4, err_msg=str(obs[:4]))


def test_a_large_global_policy_exports_without_the_full_rewrite(tmp_path, cli):
    """A legal global policy of 128 expressions (64 legs, ~3,800 tokens) is folded but not simplified (its size is
    past SIMPLIFY_POLICY_OPS), so export and verify do not take minutes (128 legs: 7,700 tokens); it says so."""
    import numpy as np

    from fspgen.spec import act_dim, obs_dim

    rng = np.random.default_rng(0)
    exprs = []
    for _ in range(act_dim(64)):
        e = []
        for k in range(8):
            e += ["add", "mul", f"{rng.normal():.4f}", f"s{rng.integers(obs_dim(64))}"] if k < 7 else \
                ["sin", f"s{rng.integers(obs_dim(64))}"]
        exprs.append(e)
    Policy(legs=64, expressions=exprs, dimx=False).save(tmp_path / "big.json")
    t0 = time.perf_counter()
    assert cli("export", "--lang", "python", str(tmp_path / "big.json"), "-o", str(tmp_path / "py")).returncode == 0
    assert time.perf_counter() - t0 < 120
    assert "folded (factor_terms, expand) but not simplified" in (tmp_path / "py" / "fsp_policy.py").read_text()


@pytest.mark.parametrize("where", ["/proc/fspgen-experiment", "{tmp}/a-file/sub"])
def test_an_unwritable_experiment_folder_is_refused_in_one_line(where, tmp_path, capsys):
    from fspgen.cli import main

    (tmp_path / "a-file").write_text("")
    assert main(["experiment", "--methods", "linear-dimx", "--legs", "2", "--budget", "smoke",
                 "-o", where.replace("{tmp}", str(tmp_path))]) == 2
    err = capsys.readouterr().err
    assert "cannot write the experiment folder" in err and err.count("\n") == 1, err


def test_a_hostile_result_file_in_an_experiment_folder_is_left_out_naming_its_field(tmp_path, capsys):
    """A folder restored from docs/ or edited by hand: a result.json whose method is a list or whose distance is
    text is left out of the tables with a line saying why (it was a traceback); text fields reach tables.md
    through the table sanitiser."""
    from fspgen.cli import main
    from fspgen.experiment.grid import Cell

    out = tmp_path / "exp"
    good = {"method": "linear-dimx", "legs": 2, "seed": 0, "budget": "smoke", "overrides": {},
            "command": "fspgen train | `x`\nrm", "machine": "a|b", "episodes": 10, "falls": 1,
            "distance_mean": 3.5, "distance_std": 0.5, "tokens": [3, 3], "weights": None}
    bad = {("fsp", 7): dict(good, method=["fsp"]), ("linear", 5): dict(good, method="linear", seed=5,
                                                                         distance_mean="far"),
           ("linear", 6): dict(good, method="linear", seed=6, falls=11), ("dsp", 1): [1, 2]}
    for (method, seed), doc in [(("linear-dimx", 0), good), *bad.items()]:
        folder = Cell(method, 2, seed).folder(out)
        folder.mkdir(parents=True)
        (folder / "result.json").write_text(json.dumps(doc))
    hand_gait(2).save(Cell("linear-dimx", 2, 0).folder(out) / "policy.json")
    assert main(["experiment", "--methods", "linear-dimx", "--legs", "2", "--budget", "smoke", "--no-gifs",
                 "-o", str(out)]) == 0
    said = capsys.readouterr().out
    for why in ("method: ['fsp'] is no method", "distance_mean: must be a number, got 'far'", "falls: 11 in 10",
                "not a result object"):
        assert f"left out of the tables: {out}" in said and why in said, said
    tables = (out / "tables.md").read_text()
    assert "3.50" in tables and "`x`" not in tables and "a|b" not in tables
    assert (out / "results.csv").read_text().count("\n") == 2
