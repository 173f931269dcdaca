"""Exported controllers compile warning-free everywhere and reproduce the reference."""

import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from fspgen.export import export, render
from fspgen.export.fastmath import MATHS
from fspgen.gaits import hand_gait
from fspgen.policy import Policy
from fspgen.harness.toolchain import STRICT_FLAGS, HostController, build_shared
from fspgen.harness.recording import T_MAX, build_controller, record
from fspgen.harness.verify import closed_loop
from cases import FEEDBACK, GLOBAL, PROTECTED, SIDE, SIDE_WAVE, probe_observations

ROOT = Path(__file__).resolve().parents[1]

@pytest.mark.parametrize("math", MATHS)
@pytest.mark.parametrize("policy", [PROTECTED, GLOBAL, hand_gait(8), FEEDBACK, SIDE, SIDE_WAVE],
                         ids=["protected", "global", "gait8", "feedback", "side", "side-wave"])
def test_host_c_and_python_match_reference(tmp_path, policy, math):
    """Observations that sit on and beside every protected operator's threshold, at clocks near 0, 2^31 and
    2^32 - 1: the C export with each math library and the Python export give the reference's actions."""
    export(policy, "c", tmp_path, math=math)
    ctrl = HostController(build_shared(tmp_path / "fsp_policy.c", tmp_path / "lib.so"), "fsp_policy", policy.act_dim)
    py = build_controller(policy, "python", tmp_path / "py")
    X = probe_observations(policy)
    for k, obs in enumerate(X):
        for t in (k, T_MAX - k, 2 ** 31 + k):
            ref = policy.act(obs, t)
            np.testing.assert_allclose(py(obs, t), ref, atol=1e-9)
            np.testing.assert_allclose(ctrl(obs, t), ref, atol=2e-4)


def test_step_wide_terms_are_computed_once_per_step_not_per_leg():
    """The feedback law's hull and lidar terms (s1, s2, s10, s12, s13) leave the leg loop; the leg's own do not."""
    for lang, file, start, loop_head in (("c", "fsp_policy.c", "void fsp_policy_step", "for (leg = 0;"),
                                         ("python", "fsp_policy.py", "def step", "for leg in range")):
        code = render(FEEDBACK, lang)[file]
        before, loop = code[code.index(start):].split(loop_head, 1)
        for sym in ("s1", "s2", "s10", "s12", "s13"):
            assert re.search(rf"\b{sym}\b", before) and not re.search(rf"\b{sym}\b", loop), (lang, sym)
        assert re.search(r"\bs5\b", loop) and re.search(r"\bs7\b", loop)


def test_recorded_rollouts_match_including_falls(tmp_path):
    policy = hand_gait(4)
    export(policy, "c", tmp_path)
    ctrl = HostController(build_shared(tmp_path / "fsp_policy.c", tmp_path / "lib.so"), "fsp_policy", 8)
    obs, ts = record(policy, seeds=2)
    err = max(np.max(np.abs(ctrl(o, int(t)) - policy.act(o, int(t)))) for o, t in zip(obs, ts))
    assert err < 1e-5


def test_generated_files_are_deterministic_and_documented():
    a, b = render(PROTECTED, "c"), render(PROTECTED, "c")
    assert a == b
    c = a["fsp_policy.c"]
    assert "M_PI" not in c and "sha256" in c
    # only the avr-libc wrappers name double: nothing from the other branch's wrappers on does
    assert "double" not in c.split("static inline float f32_sin(float x) { return sinf(x); }", 1)[1]
    assert "static const float FSP_POLICY_PHASE_COS[4]" in c and "FSP_POLICY_PHASE_SIN[4]" in c
    # the clock: a table read per step (period 60 <= 256), not a sinf per step, let alone per leg
    assert "FSP_POLICY_CLOCK_SIN[60]" in c and c.count("= fsp_policy_clock_sin(t);") == 1 and "f32_sin(theta" not in c
    long_period = render(Policy(legs=4, expressions=PROTECTED.expressions, dimx=True, phases=PROTECTED.phases,
                                period=300), "c")["fsp_policy.c"]
    assert "CLOCK_SIN[" not in long_period and "f32_sin((float)(t % FSP_POLICY_PERIOD)" in long_period
    assert "fsp_policy_div" in c and "0.0009765625F" in c
    assert "#ifndef FSP_POLICY_H" in a["fsp_policy.h"] and 'extern "C"' in a["fsp_policy.h"]
    h = render(PROTECTED, "c", prefix="walker")["walker.h"]
    assert "#define WALKER_OBS_DIM  35" in h and "void walker_step(uint32_t t" in h


@pytest.mark.parametrize("cc,flags", [
    ("gcc", []),
    ("arm-none-eabi-gcc", ["-mcpu=cortex-m0plus", "-mthumb"]),
    ("arm-none-eabi-gcc", ["-mcpu=cortex-m3", "-mthumb"]),
    ("arm-none-eabi-gcc", ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]),
    ("avr-gcc", ["-mmcu=atmega328p"]),
])
@pytest.mark.parametrize("math", MATHS)
@pytest.mark.parametrize("policy", [PROTECTED, GLOBAL, SIDE_WAVE], ids=["dimx", "global", "side"])
def test_compiles_warning_free_with_strict_flags(tmp_path, cc, flags, policy, math):
    export(policy, "c", tmp_path, math=math)
    r = subprocess.run([cc, *STRICT_FLAGS, "-O2", *flags, "-c", str(tmp_path / "fsp_policy.c"), "-o",
                        str(tmp_path / "p.o")], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr


def test_the_side_input_is_read_from_the_baked_cosine_table():
    """s20 is cos(phi_i) of the policy's own phases, baked: once per distinct phase when legs share phases, per
    leg from the cosine table otherwise (and then no sine table, which only the clock needs)."""
    c = render(SIDE, "c")["fsp_policy.c"]
    assert "const float s20 = FSP_POLICY_ROM_FLOAT(&FSP_POLICY_PHASE_COS[phase]);" in c and "PHASE_SIN[2]" in c
    wave = render(SIDE_WAVE, "c")["fsp_policy.c"]
    assert "s20 = FSP_POLICY_ROM_FLOAT(&FSP_POLICY_PHASE_COS[leg]);" in wave and "PHASE_SIN" not in wave
    assert "cosf" not in wave.split("void fsp_policy_step", 1)[1]
    py = render(SIDE_WAVE, "python")["fsp_policy.py"]
    assert "s20 = SIDE[leg]" in py and "SIDE = (" in py


def test_python_export_is_stdlib_only():
    src = render(PROTECTED, "python")["fsp_policy.py"]
    imports = {ln.split()[1] for ln in src.splitlines() if ln.startswith(("import ", "from "))}
    assert imports == {"math"}


def test_bad_prefix_and_missing_compiler(tmp_path, cli, monkeypatch):
    p = tmp_path / "p.json"
    hand_gait(2).save(p)
    r = cli("export", "--lang", "c", str(p), "-o", str(tmp_path / "o"), "--prefix", "9bad")
    assert r.returncode == 2 and "--prefix" in r.stderr
    from fspgen import FspgenError
    from fspgen.harness.toolchain import require

    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(FspgenError, match="apt-get install -y gcc-avr"):
        require("avr-gcc", "gcc-avr")


def test_shipped_exports_have_not_drifted():
    """exports/ is regenerated by `python -m fspgen.shipped`; this fails if it was not."""
    from fspgen.shipped import expected_files

    for path, text in expected_files(ROOT).items():
        assert (ROOT / path).read_text() == text, f"{path} is stale: run `python -m fspgen.shipped`"


def test_trained_zoo_is_complete_and_documented():
    """Every zoo entry holds a trained policy of its own leg count, its exports and a README with its numbers."""
    from fspgen.experiment.grid import timing_of
    from fspgen.shipped import zoo_policies

    zoo = zoo_policies(ROOT)
    assert zoo, "exports/fsp-dimx-legs<N>/ is empty: run bench/train_quality.py and bench/zoo.py"
    for folder, policy in zoo.items():
        compact = folder.endswith("-compact")  # the compact zoo: every expression within 32 tokens as stored
        assert folder.removesuffix("-compact").endswith(f"legs{policy.legs}") and policy.dimx
        assert not compact or max(len(e) for e in policy.expressions) <= 32
        assert policy.meta["method"] == "fsp-dimx" and timing_of(policy.meta)["wall_seconds"] > 0
        text = (ROOT / folder / "README.md").read_text()
        assert "fspgen eval --episodes" in text and "fspgen verify" in text and "fspgen train" in text
        for name in ("fsp_policy.h", "fsp_policy.c", "fsp_policy.py"):
            assert (ROOT / folder / name).is_file()


def test_shipped_networks_are_trained_exported_and_documented():
    """exports/nn-legs<N>/ and nn-dimx-legs<N>/ (bench/nn_zoo.py): a trained TD3 actor of its own method and
    leg count, its exports (drift-tested above) and a README that names its budget in environment steps."""
    from fspgen.nn_policy import NNPolicy
    from fspgen.shipped import network_policies

    nets = network_policies(ROOT)
    assert "exports/nn-legs2" in nets, "exports/nn-legs2/ is missing: run bench/nn_zoo.py on a trained nn run"
    for folder, policy in nets.items():
        assert isinstance(policy, NNPolicy) and folder.endswith(f"{policy.meta['method']}-legs{policy.legs}")
        assert policy.meta["timesteps"] >= 100_000  # trained, not the 2-3 % of a budget the old rows had
        text = (ROOT / folder / "README.md").read_text()
        assert f"{policy.meta['timesteps']:,}" in text and "fspgen eval --episodes 100" in text
        for name in ("fsp_policy.h", "fsp_policy.c", "fsp_policy.py"):
            assert (ROOT / folder / name).is_file()


def test_shipped_linear_laws_are_trained_exported_and_documented():
    """exports/linear-legs<N>/ (bench/linear_zoo.py): a trained linear law of its own method and leg count, read
    back as one (fspgen.train.linear.law), its exports (drift-tested above) and a README with its commands, work
    and, at 2 legs, the stock BipedalWalker-v3 return."""
    from fspgen.shipped import linear_policies
    from fspgen.spec import LEG_OBS_DIM, obs_dim
    from fspgen.train.linear.law import coefficients

    laws = linear_policies(ROOT)
    assert "exports/linear-legs2" in laws, "exports/linear-legs2/ is missing: run bench/linear_zoo.py on a linear run"
    for folder, policy in laws.items():
        compact = folder.endswith("-compact")  # --max-terms: within the compact zoo's 32 tokens an expression
        assert folder.removesuffix("-compact").endswith(f"{policy.meta['method']}-legs{policy.legs}")
        assert policy.meta["env_steps"] > 0 and (not compact or max(len(e) for e in policy.expressions) <= 32)
        n_inputs = LEG_OBS_DIM if policy.dimx else obs_dim(policy.legs)
        assert coefficients(policy.expressions, n_inputs).shape == (len(policy.expressions), 1 + n_inputs)
        text = (ROOT / folder / "README.md").read_text()
        assert "fspgen train --method" in text and "fspgen eval --episodes 100" in text and "fspgen verify" in text
        assert policy.legs != 2 or "BipedalWalker-v3" in text
        for name in ("fsp_policy.h", "fsp_policy.c", "fsp_policy.py"):
            assert (ROOT / folder / name).is_file()


def test_closed_loop_judges_actions_along_the_exports_own_trajectory(tmp_path):
    """A falling 2-leg gait is chaotic: distances may differ, the actions in every visited state may not."""
    policy = hand_gait(2)
    export(policy, "c", tmp_path)
    ctrl = HostController(build_shared(tmp_path / "fsp_policy.c", tmp_path / "lib.so"), "fsp_policy", 4)
    good = closed_loop(policy, ctrl, probes=1)
    assert good["pass"] and good["max_abs_error_along_trajectory"] < 1e-5
    assert good["export_steps"] > 0 and len(good["ref_envelope"]) == 2

    def wrong_in_some_states(obs, t):  # off only while the hull tilts back past 0.1 rad
        act = policy.act(obs, t)
        return act * 0.5 if obs[1] < -0.1 else act

    bad = closed_loop(policy, wrong_in_some_states, probes=1)
    assert not bad["pass"] and bad["max_abs_error_along_trajectory"] > 1e-3


def test_verify_compares_distance_distributions(cli):
    r = cli("verify", "exports/hand_gait_2/policy.json", "--lang", "c", "--seeds", "1", "--episodes", "3", "--json")
    assert r.returncode == 0, r.stderr
    dist = json.loads(r.stdout)["checks"]["c"]["distribution"]
    assert dist["episodes"] == 3 and dist["pass"] and dist["max_abs_error_along_trajectories"] < 1e-4
    assert dist["reference"]["ci95"][0] <= dist["reference"]["mean"] <= dist["reference"]["ci95"][1]
