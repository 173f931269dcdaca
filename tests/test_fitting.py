"""Constant fitting: the parametrised structure is the structure, and ARS climbs a known optimum."""

import numpy as np
import pytest

from fspgen.symbolic import Program, evaluate
from fspgen.train.fitting import ARSConfig, ARSFitter, Feedback, instantiate, number_token, parametrize, with_feedback


def test_parametrize_starts_at_the_sampled_policy():
    exprs = [["add", "mul", "5.0", "s0", "sin", "s3"], ["sub", "s7", "0.1"]]
    template, theta = parametrize(exprs)
    assert theta.tolist() == [1.0, 5.0, 1.0, 1.0, 1.0, 1.0, 0.1]  # gain, const, input gains..., const
    X = np.random.default_rng(0).normal(size=(64, 20))
    same = Program.from_lists(instantiate(template, theta), 20)
    assert np.allclose(evaluate(same, X), evaluate(Program.from_lists(exprs, 20), X), atol=1e-12)


def test_feedback_terms_start_silent_and_are_linear_in_their_inputs():
    exprs = [["sin", "s0"], ["mul", "5.0", "s0"]]
    template, theta, fb = with_feedback(*parametrize(exprs), ("s1", "s2"))
    assert theta.size == parametrize(exprs)[1].size + 6 and not theta[fb.slots()].any()
    X = 0.05 * np.random.default_rng(0).normal(size=(64, 20))  # small enough that no action clips
    base = evaluate(Program.from_lists(exprs, 20), X)
    assert np.allclose(evaluate(Program.from_lists(instantiate(template, theta), 20), X), base, atol=1e-12)
    # expression 0: 0.25 + 0.5 s1 - 2 s2; expression 1: +1.5 s2
    theta[[fb.biases[0], *fb.weights[0], fb.biases[1], *fb.weights[1]]] = [0.25, 0.5, -2.0, 0.0, 0.0, 1.5]
    moved = evaluate(Program.from_lists(instantiate(template, theta), 20), X)
    assert np.allclose(moved[:, 0], base[:, 0] + 0.25 + 0.5 * X[:, 1] - 2.0 * X[:, 2], atol=1e-9)
    assert np.allclose(moved[:, 1], base[:, 1] + 1.5 * X[:, 2], atol=1e-9)
    # searched on normalised inputs: the folded law computes w (s - mu) / sigma + b from the raw ones
    mean, std = np.full(20, 0.01), np.full(20, 0.5)
    std[2] = np.inf  # an input that never moved gets no weight
    folded = evaluate(Program.from_lists(instantiate(template, fb.fold(theta, mean, std)), 20), X)
    assert np.allclose(folded[:, 0], base[:, 0] + 0.25 + 0.5 * (X[:, 1] - 0.01) / 0.5, atol=1e-6)
    assert np.allclose(folded[:, 1], base[:, 1], atol=1e-9)
    assert Feedback.from_state(fb.state()) == fb


def test_number_tokens_read_back_as_the_printed_value():
    for v in (1.0, -0.5, 1e-7, 123456.789, -3.14159265):
        tok = number_token(v)
        assert float(tok) == float(f"{v:.6g}")
    assert number_token(5.0) == "5.0"


def test_ars_climbs_a_quadratic_and_checkpoints_exactly():
    template, theta = parametrize([["mul", "1.0", "s0"]], input_gains=False, output_gain=False)
    target = 3.0

    def score(policies, step):
        return np.array([-(float(p[0][1]) - target) ** 2 for p in policies])

    a = ARSFitter(template, theta, ARSConfig(directions=4, top=2, step_size=0.2, noise=0.1), seed=1)
    for _ in range(5):
        a.step(score)
    b = ARSFitter.from_state(a.state())
    for _ in range(40):
        a.step(score)
        b.step(score)
    assert a.theta.tolist() == b.theta.tolist()
    assert abs(a.theta[0] - target) < 0.3


def test_cap_effects_shrinks_only_the_numbers_that_move_the_action_past_the_cap():
    """``--fit-scale effect``: a number whose unit of noise moves the action more than the cap gets its scale cut
    to the cap; one that moves it less keeps ``max(1, |value|)`` (no scale is raised)."""
    from fspgen.train.fitting import action_effects, cap_effects

    rows = np.zeros((400, 20))
    rng = np.random.default_rng(1)
    rows[:, 3] = 0.01 * rng.standard_normal(400)  # barely moves the action
    rows[:, 4] = 0.2 * rng.standard_normal(400)   # moves it 20 times as much, unclipped (|a| < 1)
    template, theta = parametrize([["add", "mul", "2.0", "s3", "mul", "1.0", "s4"]], input_gains=False,
                                  output_gain=False)
    fitter = ARSFitter(template, theta, ARSConfig(noise=0.05), seed=0)
    assert fitter.scale.tolist() == [2.0, 1.0]

    def actions(exprs):
        return evaluate(Program.from_lists(exprs, 20), rows)  # finished: clipped to [-1, 1]

    before = cap_effects(fitter, actions, [0, 1], cap=0.05)
    assert before == pytest.approx([2.0 * 0.01, 0.2], rel=0.1)
    assert fitter.scale[0] == 2.0 and fitter.scale[1] == pytest.approx(1.0 * 0.05 / before[1])
    after = action_effects(fitter, actions, [0, 1])
    assert after[0] == pytest.approx(before[0]) and after[1] == pytest.approx(0.05, rel=1e-3)  # numbers are written to 6 digits
