"""policy.json: round trip, act(), and every kind of malformed file refused in one line."""

import copy
import json

import numpy as np
import pytest

from fspgen.gaits import hand_gait
from fspgen.policy import Policy


def good() -> dict:
    return hand_gait(4).to_dict()


def test_round_trip_and_act(tmp_path):
    p = hand_gait(4)
    p.save(tmp_path / "p.json")
    q = Policy.load(tmp_path / "p.json")
    assert q.to_dict() == p.to_dict()
    obs = np.random.default_rng(0).normal(size=35)
    a = q.act(obs, 7)
    assert a.shape == (8,) and np.all(np.abs(a) <= 1)
    # Dim-X: leg 1's actions come from leg 1's joints with phase pi
    theta = q.omega * 7 + np.pi
    hip1 = np.clip(3 * (0.5 * np.sin(theta) - obs[10]), -1, 1)
    assert a[2] == pytest.approx(hip1)


def test_global_policy(tmp_path):
    exprs = [["s0"]] * 4
    p = Policy(legs=2, expressions=exprs, dimx=False)
    obs = np.zeros(25)
    obs[0] = 0.25
    assert p.act(obs, 0).tolist() == [0.25] * 4


def mutate(path, *keys, value=None, delete=False):
    doc = good()
    node = doc
    for k in keys[:-1]:
        node = node[k]
    if delete:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return doc


CASES = [
    (lambda: mutate(None, "version", value=2), "version"),
    (lambda: mutate(None, "format", value="other"), "format"),
    (lambda: mutate(None, "expressions", 0, 0, value="pow"), "unknown token 'pow'"),
    (lambda: mutate(None, "expressions", 0, value=["add", "s0"]), "incomplete"),
    (lambda: mutate(None, "expressions", 0, value=["s0", "s1"]), "trailing"),
    (lambda: mutate(None, "expressions", 0, value=["s21"]), "out of range"),
    (lambda: mutate(None, "expressions", 0, value=["1e999"]), "not finite"),
    (lambda: mutate(None, "expressions", value=[["s0"]]), "need 2"),
    (lambda: mutate(None, "dimx", "phases", value=[0.0, 1.0]), "phases"),
    (lambda: mutate(None, "env", "legs", value=3), "env.legs"),
    (lambda: mutate(None, "env", "legs", value=256), "env.legs"),
    (lambda: mutate(None, "env", "omega", value=0.1), "env.omega"),
    (lambda: mutate(None, "env", "omega", delete=True) | {"env": {"legs": 4}}, "env.omega"),
    (lambda: mutate(None, "expressions", delete=True), "expressions"),
    (lambda: mutate(None, "meta", value=[]), "meta"),
    (lambda: mutate(None, "env", "id", value="Other-v0"), "env.id"),
]


@pytest.mark.parametrize("make,reason", CASES)
def test_malformed_policies_give_one_line_errors(tmp_path, cli, make, reason):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(make()))
    commands = [["show"], ["eval", "--episodes", "1"], ["export", "--lang", "c", "-o", str(tmp_path / "o")]]
    # every command shares Policy.load; all three are exercised on the first cases only (subprocesses are slow)
    for command in commands if reason in ("version", "format", "unknown token 'pow'") else commands[:1]:
        r = cli(*command, str(path))
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r.stderr
        assert reason in lines[0], lines[0]


def test_not_json_and_missing_file(tmp_path, cli):
    bad = tmp_path / "x.json"
    bad.write_text("{not json")
    assert "not valid JSON" in cli("show", str(bad)).stderr
    r = cli("show", str(tmp_path / "missing.json"))
    assert r.returncode == 2 and "no such policy file" in r.stderr


def test_dict_is_not_mutated_by_loading():
    doc = good()
    before = copy.deepcopy(doc)
    Policy.from_dict(doc)
    assert doc == before
