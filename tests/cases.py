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
GLOBAL = Policy(legs=2, dimx=False, expressions=[["mul", "5.0", "sub", "s0", "s5"], ["div", "s1", "s7"],
                                                 ["log", "s16"], ["exp", "s10"]])


def probe_observations(policy: Policy, n: int = 300) -> np.ndarray:
    """Observations that put protected arguments on, beside and across their thresholds."""
    rng = np.random.default_rng(0)
    X = rng.normal(0, 1, (n, policy.obs_dim))
    specials = [0.0, DIV_EPS, -DIV_EPS, DIV_EPS * 1.0001, LOG_EPS, EXP_MAX / 5, EXP_MAX / 5 + 0.01, 10.0, -10.0]
    X[: n // 2] = rng.choice(specials, size=(n // 2, policy.obs_dim))
    return X.astype(np.float32).astype(np.float64)
