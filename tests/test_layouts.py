"""Firmware packaging: the CMake layout configures and builds with real cmake, for the host and for ARM; the
Arduino layout is an Arduino library whose example builds headless with Debian's arduino-builder."""

import subprocess

import pytest

from fspgen.export import export
from fspgen.gaits import hand_gait

CONSUMER = """cmake_minimum_required(VERSION 3.13)
project(consumer C)
add_subdirectory(ctrl)
add_executable(walk main.c)
target_link_libraries(walk PRIVATE fsp_policy)
"""
MAIN = """#include <stdio.h>
#include "fsp_policy.h"
int main(void) {
    float obs[FSP_POLICY_OBS_DIM] = {0}, act[FSP_POLICY_ACT_DIM];
    fsp_policy_step(15u, obs, act);
    printf("%.6f %d\\n", (double)act[0], FSP_POLICY_ACT_DIM);
    return 0;
}
"""


def _cmake(*args, cwd):
    r = subprocess.run(["cmake", *args], cwd=cwd, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]


def test_cmake_layout_links_into_a_host_program_and_cross_builds(tmp_path):
    policy = hand_gait(2)
    export(policy, "c", tmp_path / "ctrl", layout="cmake")
    (tmp_path / "CMakeLists.txt").write_text(CONSUMER)
    (tmp_path / "main.c").write_text(MAIN)
    _cmake("-S", ".", "-B", "build", cwd=tmp_path)
    _cmake("--build", "build", cwd=tmp_path)
    out = subprocess.run([str(tmp_path / "build" / "walk")], capture_output=True, text=True).stdout.split()
    import numpy as np

    obs = np.zeros(policy.obs_dim)
    assert float(out[0]) == pytest.approx(policy.act(obs, 15)[0], abs=1e-5) and out[1] == "4"
    ctrl = tmp_path / "ctrl"
    _cmake("-S", ".", "-B", "build-arm", "-DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake", cwd=ctrl)
    _cmake("--build", "build-arm", cwd=ctrl)
    lib = ctrl / "build-arm" / "libfsp_policy.a"
    info = subprocess.run(["arm-none-eabi-objdump", "-f", str(lib)], capture_output=True, text=True).stdout
    assert "elf32-littlearm" in info


def test_arduino_layout_is_a_library_whose_example_builds_for_uno_and_mega(tmp_path):
    from fspgen.harness.toolchain import arduino_compile

    libs = tmp_path / "libraries"
    written = export(hand_gait(2), "c", libs / "walker2", prefix="walker2", layout="arduino")
    assert sorted(p.relative_to(libs / "walker2").as_posix() for p in written) == [
        "examples/Walk/Walk.ino", "library.properties", "src/walker2.c", "src/walker2.h"]
    props = (libs / "walker2" / "library.properties").read_text()
    assert "name=walker2\n" in props and "includes=walker2.h\n" in props
    export(hand_gait(64), "c", libs / "walker64", prefix="walker64", layout="arduino", math="fast")
    uno = arduino_compile(libs / "walker2" / "examples" / "Walk" / "Walk.ino", libs, "uno", tmp_path / "b-uno")
    mega = arduino_compile(libs / "walker64" / "examples" / "Walk" / "Walk.ino", libs, "mega", tmp_path / "b-mega")
    assert "Sketch uses" in uno and "Maximum is 32256 bytes" in uno
    assert "Sketch uses" in mega and "Maximum is 253952 bytes" in mega
    assert (tmp_path / "b-mega" / "Walk.ino.hex").stat().st_size > 0
