"""Policies and observations shared by the export, harness and MCU tests."""

import numpy as np

from fspgen.dimx import phase_pattern
from fspgen.policy import Policy
from fspgen.symbolic.tokens import DIV_EPS, EXP_MAX, LOG_EPS

# A policy whose leg-level expressions hit every protected operator and depend on shared and per-leg inputs.
PROTECTED = Policy(legs=4, dimx=True, phases=[0.0, 3.14159, 1.5708, 4.7124], expressions=[
    ["add", "div", "s5", "s1", "mul", "0.1", "log", "s12"],
    ["sub", "exp", "mul", "5.0", "s7", "sin", "s0"]])
# The polish's shape: an RNN expression plus a linear feedback law, whose hull and lidar terms are the same
# for every leg (the C export computes them once per step).
FEEDBACK = Policy(legs=8, dimx=True, phases=phase_pattern("alternating", 8).tolist(), expressions=[
    ["add", "add", "add", "0.3", "mul", "-0.31", "s1", "add", "mul", "-4.2", "s10", "mul", "2.6", "s2",
     "add", "mul", "-0.04", "s5", "sin", "add", "mul", "2.0", "s0", "add", "mul", "0.8", "s12", "s6"],
    ["add", "mul", "1.5", "s13", "mul", "0.7", "cos", "mul", "s7", "s0"]])
# The side input s20 = cos(phi_i): with the clock and a joint (two distinct phases: the phase loop computes it),
# and alone beside per-leg phases (no phase shared: read per leg from the cosine table, no sine table).
SIDE = Policy(legs=4, dimx=True, phases=phase_pattern("alternating", 4).tolist(), expressions=[
    ["add", "mul", "0.47", "s20", "sin", "add", "s0", "mul", "0.3", "s20"],
    ["add", "mul", "-0.2", "s20", "mul", "s7", "add", "1.0", "s20"]])
SIDE_WAVE = Policy(legs=4, dimx=True, phases=phase_pattern("wave", 4).tolist(), expressions=[
    ["mul", "s20", "s5"], ["add", "s2", "mul", "0.5", "s20"]])
GLOBAL = Policy(legs=2, dimx=False, expressions=[["mul", "5.0", "sub", "s0", "s5"], ["div", "s1", "s7"],
                                                 ["log", "s16"], ["exp", "s10"]])


def probe_observations(policy: Policy, n: int = 300) -> np.ndarray:
    """Observations that put protected arguments on, beside and across their thresholds."""
    rng = np.random.default_rng(0)
    X = rng.normal(0, 1, (n, policy.obs_dim))
    specials = [0.0, DIV_EPS, -DIV_EPS, DIV_EPS * 1.0001, LOG_EPS, EXP_MAX / 5, EXP_MAX / 5 + 0.01, 10.0, -10.0]
    X[: n // 2] = rng.choice(specials, size=(n // 2, policy.obs_dim))
    return X.astype(np.float32).astype(np.float64)


MATH_DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "fsp_policy.c"   /* one translation unit: the static f32_* functions are visible */

int main(int argc, char **argv)
{
    long n, k;
    if (argc != 4) return 2;
    n = atol(argv[3]);
    {
    float *x = malloc((size_t)n * sizeof(float)), *y = malloc(COLUMNSu * (size_t)n * sizeof(float));
    FILE *in = fopen(argv[1], "rb"), *out = fopen(argv[2], "wb");
    if (!x || !y || !in || !out || fread(x, sizeof(float), (size_t)n, in) != (size_t)n) return 1;
    for (k = 0; k < n; ++k) {
BODY
    }
    fwrite(y, sizeof(float), COLUMNSu * (size_t)n, out);
    }
    return 0;
}
"""


def run_math_driver(folder, outputs: list[str], x: np.ndarray, prelude: str = "",
                    optimise: tuple[str, ...] = ("-O2",)) -> np.ndarray:
    """Compile a C main that #includes the export's fsp_policy.c from ``folder`` and writes, for every input
    ``x[k]``, the C expressions ``outputs`` (after the statements ``prelude``), with gcc and the strict flags;
    run it over ``x``; its outputs, one row per input. How the --math fast and --math simd tests read the
    generated functions on dense grids."""
    import subprocess

    from fspgen.harness.toolchain import STRICT_FLAGS

    columns = len(outputs)
    body = "\n".join([f"        {prelude}"] * bool(prelude) +
                     [f"        y[{columns} * k + {j}] = {out};" for j, out in enumerate(outputs)])
    driver = MATH_DRIVER.replace("COLUMNS", str(columns)).replace("BODY", body)
    (folder / "driver.c").write_text(driver)
    exe = folder / "driver"
    subprocess.run(["gcc", *[f for f in STRICT_FLAGS if f != "-Wpedantic"], *optimise, "-I", str(folder),
                    str(folder / "driver.c"), "-o", str(exe), "-lm"], check=True)
    x = x.astype(np.float32)
    x.tofile(folder / "x.f32")
    subprocess.run([str(exe), str(folder / "x.f32"), str(folder / "y.f32"), str(len(x))], check=True)
    return np.fromfile(folder / "y.f32", dtype=np.float32).reshape(-1, columns)


def excess_error(got: np.ndarray, exact: np.ndarray, kind: str) -> np.ndarray:
    """Error beyond float32's rounding of the exact result (½ ulp), absolute or relative: the measure the
    stated bounds of the fast math functions use."""
    half_ulp = np.spacing(np.abs(exact).astype(np.float32)).astype(np.float64) / 2
    err = np.abs(got.astype(np.float64) - exact) - half_ulp
    return err / np.abs(exact) if kind == "relative" else err


def check_math_export(cli, tmp_path, policy: Policy, math: str, target: str) -> None:
    """``policy``'s export with ``--math math`` passes fspgen verify on the host and its test vectors on ``target``."""
    path = tmp_path / "policy.json"
    policy.save(path)
    r = cli("verify", str(path), "--lang", "c", "--math", math, "--seeds", "1")
    assert r.returncode == 0 and f"c+{math}" in r.stdout, r.stdout + r.stderr
    r = cli("mcu", str(path), "--target", target, "--math", math, "--vectors", "8", "--run", "-o", str(tmp_path / target))
    assert r.returncode == 0 and "PASS" in r.stdout, r.stdout + r.stderr
