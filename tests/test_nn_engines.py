"""The TD3 engines (SB3, SBX): one policy file whichever trained it, and SBX's own run, resume and refusal.

A module of its own so that the test workers share these slow tests with test_nn.py's."""

import csv

import numpy as np

from fspgen.nn_policy import NNPolicy
from fspgen.policy import load_policy
from test_nn import NN


def test_the_policy_file_acts_as_the_engine_s_own_actor():
    """Whichever library trained it, the policy file's network is the actor the library ran: the same action on
    the walker's own observations (the clock and, with Dim-X, each leg's phase-shifted copy included). In a child
    process: JAX starts threads, and this worker forks evaluator processes in later tests."""
    import subprocess
    import sys
    from pathlib import Path

    code = ("from test_nn_engines import actor_matches_policy_file as check\n"
            "for engine, dimx in (('sb3', True), ('sbx', True), ('sbx', False)):\n    check(engine, dimx)")
    r = subprocess.run([sys.executable, "-c", code], cwd=Path(__file__).parent, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]


def actor_matches_policy_file(engine: str, dimx: bool) -> None:
    from fspgen.envs import MultiLegWalker
    from fspgen.train.nn.config import NNConfig
    from fspgen.train.nn.engines import engine_class
    from fspgen.train.nn.trainer import _phases, TD3Walker

    c = NNConfig(legs=4, dimx=dimx, engine=engine, net="16,8", seed=3)
    walker = TD3Walker(MultiLegWalker(legs=4, period=c.period, torque_cost=c.torque_cost), c.period, with_cos=dimx)
    phases = _phases("wave", 4) if dimx else None
    eng = engine_class(engine)(c, walker, phases)
    weights, biases = eng.layers()
    policy = NNPolicy(legs=4, weights=weights, biases=biases, dimx=dimx, phases=phases, period=c.period)
    obs, _ = walker.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(40):
        t = walker.env.unwrapped.t
        library, _ = eng.model.predict(obs[None], deterministic=True)
        mine = policy.act(obs[:-1] if dimx else obs, t)
        np.testing.assert_allclose(np.clip(library[0], -1, 1), mine, atol=1e-5)
        obs, *_ = walker.step(rng.uniform(-1, 1, size=8).astype(np.float32))


def test_sbx_engine_trains_resumes_and_refuses_another_engine(tmp_path, cli, monkeypatch):
    # the resume reuses the first run's compiled updates (JAX's persistent cache): 9 s less of compiling
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", str(tmp_path / "jax-cache"))
    monkeypatch.setenv("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
    out = tmp_path / "run"
    args = ["--method", "nn-dimx", "--engine", "sbx", *NN, "-o", str(out)]
    first = [("1000" if a == "2000" else a) for a in args]
    assert cli("train", *first).returncode == 0
    r = cli("train", *args, "--resume")
    assert r.returncode == 0, r.stderr[-2000:]
    assert [row["timesteps"] for row in csv.DictReader((out / "metrics.csv").open())] == ["1000", "2000"]
    policy = load_policy(out / "policy.json")
    assert isinstance(policy, NNPolicy) and policy.dimx and policy.meta["args"]["engine"] == "sbx"
    r = cli("train", "--method", "nn-dimx", "--engine", "sb3", *NN, "--resume", "-o", str(out))
    assert r.returncode == 2 and "--engine" in r.stderr and r.stderr.count("\n") == 1, r.stderr
