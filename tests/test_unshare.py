"""A Dim-X policy un-shared into the global policy it computes, and a global FSP run polishing it."""

import csv
import json
import math

import numpy as np
import pytest

from fspgen import FspgenError
from fspgen.envs import MultiLegWalker
from fspgen.policy import Policy
from fspgen.unshare import unshare
from test_train import BASE


@pytest.mark.parametrize("source", ["exports/fsp-dimx-legs2/policy.json", "exports/fsp-dimx-legs4/policy.json",
                                    "exports/hand_gait_8/policy.json"])
def test_the_unshared_policy_acts_as_the_shared_one(source):
    """Leg i's copy reads the global observation where its leg-centric row read it, the clock of phase pi as
    -s0: the two give the same actions on the walker's own trajectory (the zoo's 2- and 4-leg entries, whose
    feedback laws read every input, and an 8-leg gait)."""
    from conftest import ROOT

    shared = Policy.load(ROOT / source)
    flat = unshare(shared)
    assert not flat.dimx and len(flat.expressions) == 2 * shared.legs and flat.meta["unshared_from"]
    _assert_acts_alike(shared, flat, seed=5, steps=300)


def _assert_acts_alike(shared: Policy, flat: Policy, seed: int, steps: int) -> None:
    """The two give the same actions along the shared policy's own trajectory (up to the float32 clock)."""
    env = MultiLegWalker(legs=shared.legs)
    obs, _ = env.reset(seed=seed)
    for t in range(steps):
        a = shared.act(obs, t)
        np.testing.assert_allclose(flat.act(obs, t), a, atol=1e-6)
        obs, _, terminated, truncated, _ = env.step(a.astype(np.float32))
        if terminated or truncated:
            break


def test_the_side_input_unshares_into_each_leg_s_constant():
    """Leg i's copy reads s20 as the number cos(phi_i), written so that it parses to the same float: the copy
    acts as the shared policy on the walker's own trajectory (up to the observation's float32 clock, as above); a
    policy that reads the side but not the clock un-shares whatever its phases."""
    from cases import SIDE

    flat = unshare(SIDE)
    assert [e[3] for e in flat.expressions[:4:2]] == ["1.0", "-1.0"]
    _assert_acts_alike(SIDE, flat, seed=2, steps=200)
    quarter = Policy(legs=2, expressions=[["mul", "s20", "s5"], ["s20"]], phases=[math.pi / 2, -math.pi / 2])
    assert unshare(quarter).expressions[1] == [repr(math.cos(math.pi / 2))]


def test_a_phase_the_global_clock_cannot_give_is_refused():
    policy = Policy(legs=2, expressions=[["s0"], ["s5"]], phases=[0.0, math.pi / 2])
    with pytest.raises(FspgenError, match="leg 1's phase .* only phases of 0 and pi"):
        unshare(policy)
    with pytest.raises(FspgenError, match="global already"):
        unshare(unshare(Policy(legs=2, expressions=[["s0"], ["s5"]], phases=[0.0, math.pi])))


def test_a_global_run_starts_from_a_dimx_policy_unshared(tmp_path, cli):
    """``--method fsp --start-from`` a Dim-X policy: the polish starts from the un-shared copy (judged as the
    Dim-X policy walks) and may read the other leg's joints through its feedback law."""
    from conftest import ROOT

    gait = ROOT / "exports" / "hand_gait_2" / "policy.json"
    out = tmp_path / "run"
    r = cli("train", "--method", "fsp", *BASE, "--start-from", str(gait), "--polish-steps", "2",
            "--polish-feedback", "s5,s10", "--validate-every", "1", "--polish-confirm-episodes", "1",
            "--audit-episodes", "1", "-o", str(out))
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert {x["phase"] for x in rows} <= {"polish", "audit"}
    doc = json.loads((out / "policy.json").read_text())
    assert not doc["dimx"]["enabled"] and len(doc["expressions"]) == 4
