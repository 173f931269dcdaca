"""Hostile input: what a file or a flag can try, and the one-line refusal (or correct result) it gets."""

import json
import subprocess
import sys

import pytest
import torch

from fspgen import FspgenError
from fspgen.export import render
from fspgen.gaits import hand_gait
from fspgen.policy import Policy
from fspgen.symbolic import Program

TINY = ["--legs", "2", "--iterations", "1", "--batch-size", "4", "--episode-steps", "20", "--episodes", "1",
        "--workers", "1", "--max-len", "8", "--validate-episodes", "1", "--fit", "none"]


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
    data = (run / "checkpoint.pt").read_bytes()
    (run / "checkpoint.pt").write_bytes(data[: len(data) // 2])
    _one_line_error(cli("train", *TINY, "--resume", "-o", str(run)), "checkpoint")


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
