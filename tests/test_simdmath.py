"""--math simd: the polynomial float32 functions meet their stated bounds on dense grids (real gcc), a
step whose sin argument is past the polynomial's range falls back to libm, a simd export matches the
policy, and its per-leg loop is one gcc vectorises."""

import platform
import subprocess

import numpy as np
import pytest

from fspgen.export import export
from fspgen.export.simdmath import MAX_ERROR, TRIG_LIMIT
from fspgen.export.targets.c import SIMD_FLAGS
from fspgen.harness.toolchain import STRICT_FLAGS, HostController, build_shared
from fspgen.policy import Policy

from cases import check_math_export, excess_error, run_math_driver

ALL_FOUR = Policy(legs=4, expressions=[["add", "sin", "s5", "cos", "s7"], ["add", "exp", "s6", "log", "s8"]],
                  dimx=True, phases=[0.0, 3.141592653589793, 0.0, 3.141592653589793])


@pytest.fixture(scope="module", params=[("-O2",), tuple(SIMD_FLAGS)], ids=["O2", "bench-flags"])
def simd_functions(tmp_path_factory, request):
    """(inputs, outputs[:, sin cos exp log far]) of the compiled polynomial functions over dense grids, built
    as ISO C at -O2 and with the flags ``fspgen bench`` uses (vectorised, fused multiply-adds)."""
    d = tmp_path_factory.mktemp("simdmath")
    export(ALL_FOUR, "c", d, math="simd")
    rng = np.random.default_rng(0)
    x = np.concatenate([
        np.linspace(-7.0, 7.0, 1_500_001),                          # sin, cos near the origin
        rng.uniform(-TRIG_LIMIT, TRIG_LIMIT, 500_000),              # and across the reduction's range
        np.linspace(-104.0, 89.0, 1_000_001),                       # exp, into the subnormals and past overflow
        2.0 ** np.linspace(-149.0, 127.9, 1_000_001),               # log, subnormals to near the largest float
        [0.0, -0.0, -1.0, np.inf, -np.inf, np.nan, TRIG_LIMIT, -TRIG_LIMIT, 1e4, 3e38]]
    ).astype(np.float32)
    return x, run_math_driver(d, ["f32_simd_sin(&far, x[k])", "f32_simd_cos(&far, x[k])", "f32_exp(x[k])", "f32_log(x[k])",
                                   "(float)far"], x, prelude="uint32_t far = 0u;",
                                   optimise=request.param)


@pytest.mark.parametrize("name,column", [("sin", 0), ("cos", 1), ("exp", 2), ("log", 3)])
def test_simd_functions_meet_their_bounds(simd_functions, name, column):
    x, y = simd_functions
    xd = x.astype(np.float64)
    finite = np.isfinite(xd)
    keep = {"sin": finite & (np.abs(xd) <= TRIG_LIMIT), "cos": finite & (np.abs(xd) <= TRIG_LIMIT),
            "exp": finite & (xd >= -87.3) & (xd <= 88.7), "log": finite & (xd > 0)}[name]
    with np.errstate(over="ignore"):
        exact = getattr(np, name)(xd[keep])
    kind, bound = MAX_ERROR[name]
    assert np.max(excess_error(y[keep, column], exact, kind)) <= bound


def test_simd_edges(simd_functions):
    x, y = simd_functions
    xd = x.astype(np.float64)
    far = y[:, 4] != 0
    assert not far[np.abs(xd) <= TRIG_LIMIT].any() and far[~(np.abs(xd) <= TRIG_LIMIT)].all()
    deep = (xd < -87.3) & (xd >= -104.0)
    assert np.max(np.abs(y[deep, 2].astype(np.float64) - np.exp(xd[deep]))) <= 1.2e-38
    assert np.isposinf(y[xd >= 88.73, 2]).all() and np.isnan(y[np.isnan(xd), 2]).all()
    log = {v: y[np.where((x == v) & (np.signbit(x) == np.signbit(np.float32(v))))[0][0], 3]
           for v in (0.0, -1.0, np.inf)}
    assert np.isneginf(log[0.0]) and np.isnan(log[-1.0]) and np.isposinf(log[np.inf])
    assert np.isnan(y[np.isnan(xd), 3]).all()


def test_a_step_past_the_polynomial_range_falls_back_to_libm(tmp_path):
    """s5 is each leg's hip angle: hostile values of 1e5 put sin past TRIG_LIMIT; the step must then give
    libm's answer, not the reduction's."""
    paths = export(ALL_FOUR, "c", tmp_path, math="simd")
    step = HostController(build_shared(paths[1], tmp_path / "libsimd.so"), "fsp_policy", ALL_FOUR.act_dim)
    rng = np.random.default_rng(1)
    for scale in (1.0, 1e5):
        obs = rng.uniform(-1, 1, ALL_FOUR.obs_dim).astype(np.float32)
        obs[5:5 + 5 * ALL_FOUR.legs:5] = scale * np.linspace(1.0, 1.5, ALL_FOUR.legs)
        for t in (0, 7, 2**32 - 1):
            assert np.max(np.abs(step(obs, t) - ALL_FOUR.act(obs.astype(np.float64), t))) <= 1e-4


def test_simd_export_matches_the_policy_on_the_host_and_a_cortex_m0(tmp_path, cli):
    check_math_export(cli, tmp_path, ALL_FOUR, "simd", "cortex-m0")
    r = cli("mcu", str(tmp_path / "policy.json"), "--target", "atmega328p", "--math", "simd", "-o", str(tmp_path / "avr"))
    assert r.returncode == 2 and "--math simd is for hosts with a vector unit" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.skipif(platform.machine() != "x86_64", reason="checks gcc's x86-64 AVX2 code generation")
def test_the_simd_leg_loop_vectorises(tmp_path):
    """The shape the template promises: with -O3 -fno-trapping-math and AVX2, gcc reports the per-leg loop
    (the one that calls the polynomials) as vectorised (from 16 legs; at 4 there is one vector's worth)."""
    legs16 = Policy(legs=16, expressions=ALL_FOUR.expressions, dimx=True, phases=[0.0, 3.141592653589793] * 8)
    code = export(legs16, "c", tmp_path, math="simd")[1]
    text = code.read_text().splitlines()
    line = next(k for k, ln in enumerate(text, 1) if ln.lstrip().startswith("for (leg") and ln.rstrip().endswith("{"))
    r = subprocess.run(["gcc", *STRICT_FLAGS, "-O3", "-fno-trapping-math", "-march=x86-64-v3", "-fopt-info-vec",
                        "-c", str(code), "-o", str(tmp_path / "policy.o")], capture_output=True, text=True, check=True)
    assert f"fsp_policy.c:{line}:" in r.stderr and "loop vectorized" in r.stderr, r.stderr
