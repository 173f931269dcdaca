"""Microcontroller projects build with the real cross toolchains and pass on the real emulators."""

import re
import subprocess

import numpy as np
import pytest

from cases import GLOBAL, PROTECTED, SIDE, probe_observations
from fspgen.errors import FspgenError
from fspgen.gaits import hand_gait
from fspgen.harness.mcu.project import project, run_project
from fspgen.harness.mcu.targets import TARGETS
from fspgen.harness.recording import T_MAX

ALL_TARGETS = sorted(TARGETS)


@pytest.mark.parametrize("target", ALL_TARGETS)
@pytest.mark.parametrize("policy", [PROTECTED, GLOBAL], ids=["protected-dimx", "protected-global"])
def test_every_protected_branch_and_huge_t_pass_on_target(tmp_path, target, policy):
    obs = probe_observations(policy, n=24)
    ts = np.array([k if k % 3 else T_MAX - k for k in range(len(obs))], dtype=np.int64)
    ts[5] = T_MAX
    project(policy, target, tmp_path, obs=obs, ts=ts)
    assert "4294967295UL" in (tmp_path / "vectors.h").read_text()
    result = run_project(tmp_path, target)
    assert result["pass"], result
    assert result["vectors"] == len(obs) and result["max_abs_error"] < 1e-4
    assert 0 < result["controller_flash"] < result["firmware_flash"]


@pytest.mark.parametrize("target", ["atmega328p", "cortex-m0"])
def test_the_side_input_passes_on_target(tmp_path, target):
    """The side table in PROGMEM on the AVR (read with pgm_read) and in flash on a Cortex-M give the reference."""
    obs = probe_observations(SIDE, n=16)
    project(SIDE, target, tmp_path, obs=obs, ts=np.arange(len(obs)) * 7)
    result = run_project(tmp_path, target)
    assert result["pass"] and result["max_abs_error"] < 1e-4, result


@pytest.mark.parametrize("target", ALL_TARGETS)
def test_recorded_gait_passes_and_reports_size(tmp_path, target):
    project(hand_gait(4), target, tmp_path)
    result = run_project(tmp_path, target)
    assert result["pass"] and result["legs"] == 4 and result["vectors"] == 32
    if TARGETS[target].family == "avr":
        # four legs: four sinf calls (~1,400-1,700 cycles each) and a few float multiplies per leg
        assert 4 * 1400 < result["cycles_per_step"] <= result["cycles_max"] < 60000
        assert result["control_rate_hz"] == pytest.approx(16e6 / result["cycles_max"])
    else:  # QEMU does not model timing: instructions (from -icount), never cycles
        assert "cycles_per_step" not in result and "control_rate_hz" not in result
        assert 100 < result["instructions_per_step"] < 100000 and result["instructions_resolution"] in (40, 62.5)


@pytest.mark.parametrize("target", ["cortex-m4", "atmega328p"])
def test_a_wrong_reference_fails_on_target(tmp_path, target):
    project(hand_gait(2), target, tmp_path, count=8)
    vectors = tmp_path / "vectors.h"
    text = vectors.read_text()
    head, acts = text.split("VEC_ACT", 1)
    acts = re.sub(r"\{ (-?[0-9.]+(?:e-?[0-9]+)?)F", "{ 0.75F", acts, count=1)  # first expected hip action
    vectors.write_text(head + "VEC_ACT" + acts)
    result = run_project(tmp_path, target)
    assert not result["pass"]
    done = subprocess.run(["make", "-s", "-C", str(tmp_path), "run"], capture_output=True, text=True)
    assert done.returncode != 0 and "RESULT FAIL" in done.stdout + done.stderr


def test_128_legs_run_on_the_atmega2560(tmp_path):
    project(hand_gait(128), "atmega2560", tmp_path, count=4)
    result = run_project(tmp_path, "atmega2560")
    assert result["pass"] and result["legs"] == 128 and result["firmware_ram"] <= 8192 - 384
    assert result["cycles_per_step"] > 128 * 1000  # soft float on 128 legs is measured, not guessed


def test_too_many_legs_for_the_avr_is_one_clear_error(tmp_path, cli):
    with pytest.raises(FspgenError, match="128 legs need .* B of RAM .* atmega328p has 2048 B"):
        project(hand_gait(128), "atmega328p", tmp_path)
    done = cli("mcu", "exports/hand_gait_32/policy.json", "--target", "atmega328p", "-o", str(tmp_path / "p"),
               "--vectors", "4", "--run")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("atmega328p: PASS") and "cycles/step" in done.stdout


def test_missing_cross_compiler_is_named(tmp_path, monkeypatch):
    project(hand_gait(2), "cortex-m3", tmp_path, count=2)
    monkeypatch.setenv("PATH", str(tmp_path / "nothing-here"))
    with pytest.raises(FspgenError, match="arm-none-eabi-gcc not found; install it with: apt-get install -y "
                                          "gcc-arm-none-eabi"):
        run_project(tmp_path, "cortex-m3")


def test_cli_verify_runs_on_target(cli):
    done = cli("verify", "exports/hand_gait_2/policy.json", "--lang", "c", "--seeds", "1",
               "--target", "atmega328p", "--target", "cortex-m4")
    assert done.returncode == 0, done.stdout + done.stderr
    assert re.search(r"mcu:atmega328p +on_target +PASS", done.stdout)
    assert re.search(r"mcu:cortex-m4 +on_target +PASS", done.stdout)
    bad = cli("verify", "exports/hand_gait_2/policy.json", "--target", "pic16")
    assert bad.returncode == 2 and "invalid choice: 'pic16'" in bad.stderr


def test_export_compiles_for_cortex_m0plus(tmp_path):
    from fspgen.export import export
    from fspgen.harness.toolchain import STRICT_FLAGS

    c_file = next(p for p in export(PROTECTED, "c", tmp_path) if p.suffix == ".c")
    r = subprocess.run(["arm-none-eabi-gcc", "-mcpu=cortex-m0plus", "-mthumb", *STRICT_FLAGS, "-O2", "-c",
                        str(c_file), "-o", str(tmp_path / "m0plus.o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
