"""--math fast: the table-driven float32 functions meet their stated bounds on dense grids (real gcc),
and a fast export still matches the policy (host, and on the emulated ATmega2560)."""

import subprocess

import numpy as np
import pytest

from fspgen.export import export
from fspgen.export.fastmath import MAX_ERROR, used_functions
from fspgen.harness.toolchain import STRICT_FLAGS
from fspgen.policy import Policy

ALL_FOUR = Policy(legs=2, expressions=[["add", "sin", "s5", "cos", "s7"], ["add", "exp", "s6", "log", "s8"]],
                  dimx=True, phases=[0.0, 3.141592653589793])

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "fsp_policy.c"   /* one translation unit: the static f32_* functions are visible */

int main(int argc, char **argv)
{
    long n, k;
    if (argc != 4) return 2;
    n = atol(argv[3]);
    {
    float *x = malloc((size_t)n * sizeof(float)), *y = malloc(4u * (size_t)n * sizeof(float));
    FILE *in = fopen(argv[1], "rb"), *out = fopen(argv[2], "wb");
    if (!x || !y || !in || !out || fread(x, sizeof(float), (size_t)n, in) != (size_t)n) return 1;
    for (k = 0; k < n; ++k) {
        y[4 * k] = f32_sin(x[k]);
        y[4 * k + 1] = f32_cos(x[k]);
        y[4 * k + 2] = f32_exp(x[k]);
        y[4 * k + 3] = f32_log(x[k]);
    }
    fwrite(y, sizeof(float), 4u * (size_t)n, out);
    }
    return 0;
}
"""


@pytest.fixture(scope="module")
def fast_functions(tmp_path_factory):
    """(inputs, outputs[:, sin cos exp log]) of the compiled fast functions over dense grids."""
    d = tmp_path_factory.mktemp("fastmath")
    export(ALL_FOUR, "c", d, math="fast")
    (d / "driver.c").write_text(DRIVER)
    exe = d / "driver"
    subprocess.run(["gcc", *[f for f in STRICT_FLAGS if f != "-Wpedantic"], "-O2", "-I", str(d), str(d / "driver.c"),
                    "-o", str(exe), "-lm"], check=True)
    rng = np.random.default_rng(0)
    x = np.concatenate([
        np.linspace(-7.0, 7.0, 1_500_001),                          # sin, cos: the fast path and past it
        np.linspace(-9.0, 9.0, 1_000_001),                          # exp
        2.0 ** np.linspace(-20.0, 20.0, 1_000_001),                 # log, across the fast exponents and past
        rng.uniform(-1e4, 1e4, 20_000), [0.0, -0.0, 2 * np.pi, -2 * np.pi, 8.0, -8.0, 1.0, 0.5, 2.0 ** -16]]
    ).astype(np.float32)
    x.tofile(d / "x.f32")
    subprocess.run([str(exe), str(d / "x.f32"), str(d / "y.f32"), str(len(x))], check=True)
    return x, np.fromfile(d / "y.f32", dtype=np.float32).reshape(-1, 4)


def _excess(got: np.ndarray, exact: np.ndarray, kind: str) -> np.ndarray:
    """Error beyond float32's rounding of the exact result (½ ulp), absolute or relative."""
    half_ulp = np.spacing(np.abs(exact).astype(np.float32)).astype(np.float64) / 2
    err = np.abs(got.astype(np.float64) - exact) - half_ulp
    return err / np.abs(exact) if kind == "relative" else err


@pytest.mark.parametrize("name,column", [("sin", 0), ("cos", 1), ("exp", 2), ("log", 3)])
def test_fast_functions_meet_their_bounds(fast_functions, name, column):
    x, y = fast_functions
    xd = x.astype(np.float64)
    keep = {"exp": np.abs(xd) <= 80, "log": xd > 0}.get(name, np.ones_like(xd, dtype=bool))
    exact = getattr(np, name)(xd[keep])
    kind, bound = MAX_ERROR[name]
    assert np.max(_excess(y[keep, column], exact, kind)) <= bound


def test_only_called_functions_get_tables(tmp_path):
    sin_only = Policy(legs=2, expressions=[["sin", "s5"], ["s7"]], dimx=True, phases=[0.0, 3.141592653589793])
    code = export(sin_only, "c", tmp_path, math="fast")[1].read_text()
    assert "F32_SIN_Q30" in code and "F32_EXP2_Q30" not in code and "F32_LOG_Q30" not in code
    assert used_functions("y = f32_exp(x) + f32_log(f32_abs(z));") == {"exp", "log"}


def test_fast_export_matches_the_policy_on_the_host_and_the_atmega2560(tmp_path, cli):
    path = tmp_path / "policy.json"
    ALL_FOUR.save(path)
    r = cli("verify", str(path), "--lang", "c", "--math", "fast", "--seeds", "1")
    assert r.returncode == 0 and "c+fast" in r.stdout, r.stdout + r.stderr
    r = cli("mcu", str(path), "--target", "atmega2560", "--math", "fast", "--vectors", "8", "--run",
            "-o", str(tmp_path / "avr"))
    assert r.returncode == 0 and "PASS" in r.stdout, r.stdout + r.stderr
    r = cli("export", str(path), "--lang", "python", "--math", "fast", "-o", str(tmp_path / "py"))
    assert r.returncode == 2 and "--math fast: the python export offers libm" in r.stderr
