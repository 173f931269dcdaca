"""--math fast: the table-driven float32 functions meet their stated bounds on dense grids (real gcc),
and a fast export still matches the policy (host, and on the emulated ATmega2560)."""

import numpy as np
import pytest

from fspgen.export import export
from fspgen.export.fastmath import MAX_ERROR, used_functions
from fspgen.policy import Policy

from cases import check_math_export, excess_error, run_math_driver

ALL_FOUR = Policy(legs=2, expressions=[["add", "sin", "s5", "cos", "s7"], ["add", "exp", "s6", "log", "s8"]],
                  dimx=True, phases=[0.0, 3.141592653589793])

@pytest.fixture(scope="module")
def fast_functions(tmp_path_factory):
    """(inputs, outputs[:, sin cos exp log]) of the compiled fast functions over dense grids."""
    d = tmp_path_factory.mktemp("fastmath")
    export(ALL_FOUR, "c", d, math="fast")
    rng = np.random.default_rng(0)
    x = np.concatenate([
        np.linspace(-7.0, 7.0, 1_500_001),                          # sin, cos: the fast path and past it
        np.linspace(-9.0, 9.0, 1_000_001),                          # exp
        2.0 ** np.linspace(-20.0, 20.0, 1_000_001),                 # log, across the fast exponents and past
        rng.uniform(-1e4, 1e4, 20_000), [0.0, -0.0, 2 * np.pi, -2 * np.pi, 8.0, -8.0, 1.0, 0.5, 2.0 ** -16]]
    ).astype(np.float32)
    return x, run_math_driver(d, ["f32_sin(x[k])", "f32_cos(x[k])", "f32_exp(x[k])", "f32_log(x[k])"], x)


@pytest.mark.parametrize("name,column", [("sin", 0), ("cos", 1), ("exp", 2), ("log", 3)])
def test_fast_functions_meet_their_bounds(fast_functions, name, column):
    x, y = fast_functions
    xd = x.astype(np.float64)
    keep = {"exp": np.abs(xd) <= 80, "log": xd > 0}.get(name, np.ones_like(xd, dtype=bool))
    exact = getattr(np, name)(xd[keep])
    kind, bound = MAX_ERROR[name]
    assert np.max(excess_error(y[keep, column], exact, kind)) <= bound


def test_only_called_functions_get_tables(tmp_path):
    sin_only = Policy(legs=2, expressions=[["sin", "s5"], ["s7"]], dimx=True, phases=[0.0, 3.141592653589793])
    code = export(sin_only, "c", tmp_path, math="fast")[1].read_text()
    assert "F32_SIN_Q30" in code and "F32_EXP2_Q30" not in code and "F32_LOG_Q30" not in code
    assert used_functions("y = f32_exp(x) + f32_log(f32_abs(z));") == {"exp", "log"}


def test_fast_export_matches_the_policy_on_the_host_and_the_atmega2560(tmp_path, cli):
    check_math_export(cli, tmp_path, ALL_FOUR, "fast", "atmega2560")
    r = cli("export", str(tmp_path / "policy.json"), "--lang", "python", "--math", "fast", "-o", str(tmp_path / "py"))
    assert r.returncode == 2 and "--math fast: the python export offers libm" in r.stderr
