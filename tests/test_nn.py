"""The TD3 baselines: trained through the common run loop, and their NN policy files accepted everywhere."""

import base64
import csv
import json

import numpy as np
import pytest

from fspgen.nn_policy import NNPolicy
from fspgen.policy import load_policy

NN = ["--legs", "4", "--timesteps", "2000", "--learning-starts", "500", "--net", "32,32", "--chunk", "1000",
      "--validate-every", "1", "--validate-episodes", "1", "--workers", "1"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    from conftest import run_cli

    runs = {}
    for method in ("nn", "nn-dimx"):
        out = tmp_path_factory.mktemp(method)
        r = run_cli("train", "--method", method, *NN, "-o", str(out))
        assert r.returncode == 0, r.stderr[-2000:]
        runs[method] = out
    return runs


@pytest.mark.parametrize("method", ["nn", "nn-dimx"])
def test_nn_policies_train_and_go_everywhere_a_policy_goes(trained, cli, tmp_path, method):
    path = trained[method] / "policy.json"
    policy = load_policy(path)
    assert isinstance(policy, NNPolicy) and policy.dimx == (method == "nn-dimx") and policy.meta["method"] == method
    assert [w.shape[0] for w in policy.weights] == [32, 32, 2 if policy.dimx else 8]
    rows = list(csv.DictReader((trained[method] / "metrics.csv").open()))
    assert [r["timesteps"] for r in rows] == ["1000", "2000"]
    r = cli("eval", str(path), "--episodes", "2", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["episodes"] == 2
    r = cli("bench", str(path), "--repeats", "2", "--json")
    ns = json.loads(r.stdout)["ns_per_step"]
    assert r.returncode == 0 and {"c_host_O2", "python_export", "torch_actor"} <= set(ns)
    r = cli("verify", str(path), "--seeds", "1")
    assert r.returncode == 0 and "all checks passed" in r.stdout
    assert "MLP" in cli("show", str(path)).stdout
    r = cli("mcu", str(path), "--target", "atmega328p", "-o", str(tmp_path / "avr"))
    assert r.returncode == 0  # 2.5k weights fit the AVR's 12 KB budget
    assert cli("mcu", str(path), "--target", "cortex-m4", "-o", str(tmp_path / "m4"), "--run").returncode == 0


def test_nn_resume_continues_the_run(tmp_path, cli):
    out = tmp_path / "run"
    args = [("1000" if a == "2000" else a) for a in NN]
    assert cli("train", "--method", "nn", *args, "-o", str(out)).returncode == 0
    r = cli("train", "--method", "nn", *NN, "--resume", "-o", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [r["timesteps"] for r in rows] == ["1000", "2000"]


def test_malformed_nn_files_get_one_line(trained, cli, tmp_path):
    doc = json.loads((trained["nn"] / "policy.json").read_text())
    bad = []
    d = json.loads(json.dumps(doc))
    d["network"]["layers"][0]["weight"] = "!!!"
    bad.append((d, "base64"))
    d = json.loads(json.dumps(doc))
    d["network"]["layers"][0]["weight"] = base64.b64encode(b"\0" * 8).decode()
    bad.append((d, "float32 values"))
    d = json.loads(json.dumps(doc))
    d["env"]["legs"] = 8  # the network's input size no longer matches the observation
    bad.append((d, "previous width"))
    for k, (d, why) in enumerate(bad):
        path = tmp_path / f"bad{k}.json"
        path.write_text(json.dumps(d))
        r = cli("eval", str(path), "--episodes", "1")
        assert r.returncode == 2 and why in r.stderr and r.stderr.count("\n") == 1, r.stderr
    small = NNPolicy.from_dict(doc)  # a 32-32 network: fits the ATmega328P's 32 KB of flash
    assert small.parameters * 4 < 12 << 10
    r = cli("mcu", str(trained["nn"] / "policy.json"), "--target", "atmega328p", "-o", str(tmp_path / "x"))
    assert r.returncode == 0, r.stderr
    rng = np.random.default_rng(0)  # a 128-128 network on the same input: 80 KB of float32 weights
    widths = [small.weights[0].shape[1], 128, 128, small.weights[-1].shape[0]]
    big = NNPolicy(legs=small.legs, weights=[rng.normal(size=(o, i)) for i, o in zip(widths, widths[1:])],
                   biases=[np.zeros(o) for o in widths[1:]], dimx=small.dimx, phases=small.phases,
                   period=small.period, torque_cost=small.torque_cost)
    big.save(tmp_path / "big.json")
    r = cli("mcu", str(tmp_path / "big.json"), "--target", "atmega328p", "-o", str(tmp_path / "y"))
    assert r.returncode == 2 and "B of flash" in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_td3_defaults_are_rl_zoo_s_own_bipedalwalker_settings():
    """The one pinned table (``RL_ZOO_TD3``) equals rl_zoo3's hyperparams/td3.yml entry for BipedalWalker-v3, and
    every default of --method nn comes from it."""
    import re
    from importlib.resources import files

    import yaml

    from fspgen.train import config_from_argv
    from fspgen.train.nn.config import RL_ZOO_TD3

    zoo = yaml.safe_load(files("rl_zoo3").joinpath("hyperparams", "td3.yml").read_text())["BipedalWalker-v3"]
    arch = [int(w) for w in re.search(r"net_arch=\[([\d, ]+)\]", zoo.pop("policy_kwargs")).group(1).split(",")]
    assert zoo.pop("policy") == "MlpPolicy"
    assert {**zoo, "n_timesteps": int(zoo["n_timesteps"]), "net_arch": arch} == RL_ZOO_TD3
    c = config_from_argv(["--method", "nn", "--legs", "2", "--budget", "paper"]).resolved()
    assert (c.timesteps, c.gamma, c.buffer_size, c.learning_starts, c.action_noise, c.train_freq, c.gradient_steps,
            c.learning_rate, c.widths()) == (1_000_000, 0.98, 200_000, 10_000, 0.1, 1, 1, 1e-3, [400, 300])
