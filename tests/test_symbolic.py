"""One language, many faithful backends: property tests over random valid programs."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fspgen.symbolic import OPERATORS, Program, compile_program, evaluate, finish, interpret
from fspgen.spec import finish_scalar
from fspgen.symbolic.program import canonical_tokens
from fspgen.symbolic.sympy_bridge import numeric, simplify_program, to_sympy, input_symbols
from fspgen.symbolic.tokens import DIV_EPS, EXP_MAX, LOG_EPS

N_IN = 4
TERMINALS = [f"s{i}" for i in range(N_IN)] + ["0.1", "1.0", "5.0", "0.0"]
# values that sit on, next to, and across every protected threshold, plus NaN/inf-free extremes
SPECIAL = [0.0, DIV_EPS, -DIV_EPS, math.nextafter(DIV_EPS, 1), math.nextafter(DIV_EPS, 0), LOG_EPS,
           EXP_MAX, math.nextafter(EXP_MAX, 100), -EXP_MAX, 30.0, -30.0, 1e-9, 1.0, -1.0, 1e6]


@st.composite
def expressions(draw, depth=0):
    if depth >= 4 or draw(st.integers(0, 3)) == 0:
        return [draw(st.sampled_from(TERMINALS))]
    op = draw(st.sampled_from(sorted(OPERATORS)))
    out = [op]
    for _ in range(OPERATORS[op].arity):
        out += draw(expressions(depth + 1))
    return out


@st.composite
def programs(draw):
    return Program.from_lists([draw(expressions()) for _ in range(draw(st.integers(1, 3)))], N_IN)


inputs = st.lists(st.one_of(st.sampled_from(SPECIAL), st.floats(-50, 50)), min_size=N_IN, max_size=N_IN)


ULP = 2.0 ** -52


def forward_error(node, row) -> tuple[float, float]:
    """(value, first-order bound on its absolute rounding error) of one tree at one row.

    Two correct backends differ only where libm rounds a transcendental differently (a few ulps), and an
    ill-conditioned program (cos of exp(exp(x)), a cancelling subtraction) amplifies that without bound.
    Propagating the error like a numerical analyst lets the test be strict where agreement is meaningful
    instead of flaky where it is not. A guard whose argument lies within the error of its threshold could
    take either branch, so its bound is infinite.
    """
    if node.kind == "input":
        return float(row[node.index]), 0.0
    if node.kind == "const":
        return node.value, 0.0
    kids = [forward_error(c, row) for c in node.children]
    args = [v for v, _ in kids]
    errs = [e for _, e in kids]
    op = OPERATORS[node.name]
    if op.protected:
        x, ex = args[op.guard.arg], errs[op.guard.arg]
        margin = abs(x) - op.guard.bound if op.guard.kind == "abs_gt" else op.guard.bound - x
        if not margin > ex:
            return (interpret(node, row), math.inf) if margin == margin else (op.fallback, 0.0)
    with np.errstate(all="ignore"):
        value = interpret(node, row)
    a, ea = args[0], errs[0]
    b, eb = (args[1], errs[1]) if len(args) > 1 else (0.0, 0.0)
    own = 4 * ULP * abs(value)  # each backend rounds the result; libm may be off by a couple of ulps
    propagated = {
        "add": ea + eb, "sub": ea + eb, "mul": abs(b) * ea + abs(a) * eb,
        "div": (ea + abs(value) * eb) / abs(b) if b else math.inf,
        "sin": ea, "cos": ea, "exp": abs(value) * ea, "log": ea / abs(a) if a else math.inf,
    }[node.name]
    bound = own + propagated
    return value, bound if math.isfinite(value) and bound == bound else math.inf


def assert_agree(got: list[float], want: list[float], trees, row, slack: float = 8.0, floor: float = 1e-14):
    """Backends agree on every output whose forward error bound says agreement is meaningful."""
    for out, (g, w, tree) in enumerate(zip(got, want, trees)):
        _, bound = forward_error(tree, row)
        if bound < 1e-3:
            assert abs(g - w) <= slack * bound + floor, (out, g, w, bound)


@settings(max_examples=300, deadline=None)
@given(programs(), st.lists(inputs, min_size=1, max_size=8))
def test_all_evaluators_agree(program, rows):
    X = np.array(rows, dtype=np.float64)
    ref = evaluate(program, X)
    assert np.array_equal(compile_program(program, "numpy")(X), ref)  # same library, same operations
    scalar = compile_program(program, "math")
    syms = input_symbols(N_IN)
    via_sympy = numeric([to_sympy(t, syms) for t in program.trees], N_IN)(X)
    for i, row in enumerate(X):
        naive = [finish_scalar(interpret(t, row)) for t in program.trees]
        assert scalar(list(row)) == naive  # both libm, same operations: bit-identical
        assert_agree(naive, ref[i].tolist(), program.trees, row)  # libm vs numpy's own kernels
        assert_agree(via_sympy[i].tolist(), ref[i].tolist(), program.trees, row)  # sympy may reorder sums


@settings(max_examples=100, deadline=None)
@given(programs(), st.lists(inputs, min_size=1, max_size=8))
def test_canonical_spelling_is_bit_identical(program, rows):
    """The evaluator's cache key (commutative operands sorted) never changes an action."""
    canon = Program.from_lists([list(canonical_tokens(e)) for e in program.expressions], N_IN)
    X = np.array(rows, dtype=np.float64)
    assert np.array_equal(evaluate(canon, X), evaluate(program, X), equal_nan=True)
    assert canonical_tokens(["add", "s1", "mul", "s3", "s0"]) == ("add", "mul", "s0", "s3", "s1")


def test_error_bound_tells_ill_conditioned_from_meaningful():
    """The CI case that motivated the bound: cos(exp(exp(2.64))) differs by 7e-10 between libm and numpy."""
    tree = Program.from_lists([["add", "s0", "cos", "exp", "exp", "s3"]], 4).trees[0]
    assert forward_error(tree, [0.0, 0.0, 0.0, 2.6420057700252784])[1] > 1e-10
    assert forward_error(tree, [0.0, 0.0, 0.0, -1.0])[1] < 1e-14


@settings(max_examples=60, deadline=None)
@given(programs())
def test_simplified_form_agrees(program):
    result = simplify_program(program, probes=400)
    X = np.array([[a, b, c, d] for a in SPECIAL[:6] for b in SPECIAL[6:9] for c in (0.5,) for d in (-2.0,)])
    X = np.vstack([X, np.random.default_rng(1).normal(0, 3, (200, N_IN))])
    got = numeric(result.simplified, N_IN)(X)
    want = evaluate(program, X)
    for i, row in enumerate(X):
        # simplification may re-associate, so allow the rounding of a differently ordered program too
        assert_agree(got[i].tolist(), want[i].tolist(), program.trees, row, slack=64.0, floor=1e-6)


def test_protected_branches_exactly():
    p = Program.from_lists([["div", "s0", "s1"], ["log", "s0"], ["exp", "s0"]], 2)
    X = np.array([[1.0, DIV_EPS], [1.0, math.nextafter(DIV_EPS, 1)], [LOG_EPS, 1.0], [EXP_MAX, 0.0],
                  [EXP_MAX + 5.0, 0.0], [float("nan"), float("nan")]])
    with np.errstate(all="ignore"):
        raw = np.stack([
            np.array([interpret(t, r) for r in X]) for t in p.trees], axis=-1)
    assert raw[0, 0] == 1.0                                  # |b| == eps -> fallback
    assert raw[1, 0] == pytest.approx(1 / DIV_EPS)           # just above -> real division
    assert raw[2, 1] == 0.0                                  # |a| == eps -> fallback
    assert raw[3, 2] == pytest.approx(math.exp(EXP_MAX))     # at the bound -> exp
    assert raw[4, 2] == math.exp(EXP_MAX) != math.exp(EXP_MAX + 5.0)  # past it -> saturated, not exp
    assert raw[5].tolist() == [1.0, 0.0, math.exp(EXP_MAX)]  # NaN fails every guard
    assert finish(np.array([np.inf, -np.nan, 3.0, -0.5, -np.inf])).tolist() == [1.0, 0.0, 1.0, -0.5, -1.0]  # inf saturates


def test_simplification_folds_and_reports_tokens():
    p = Program.from_lists([["add", "mul", "1.0", "s0", "sub", "s1", "s1"], ["div", "s0", "5.0"]], 2)
    r = simplify_program(p)
    assert str(r.simplified[0]) == "s0"
    assert r.tokens_before == [7, 3] and r.tokens_after[0] == 1
    assert r.accepted == [True, True]


def test_program_metrics_and_printing():
    p = Program.from_lists([["add", "s0", "sin", "s1"]], 2)
    assert p.length == 4 and p.depth == 3
    assert p.infix() == ["(s0 + sin(s1))"]


@settings(max_examples=150, deadline=None)
@given(programs(), st.lists(inputs, min_size=1, max_size=8))
def test_torch_evaluator_agrees_and_differentiates(program, rows):
    """The differentiable evaluator computes what the numpy one does, and its gradient never carries the NaN
    of a protected operator's discarded branch."""
    import torch

    from fspgen.symbolic.differentiable import TorchProgram
    from fspgen.train.fitting import parametrize

    X = np.array(rows, dtype=np.float64)
    template, theta0 = parametrize(program.expressions)
    theta = torch.tensor(theta0, requires_grad=True)
    got = TorchProgram(template)(torch.tensor(X), theta)
    ref = evaluate(program, X)
    for i, row in enumerate(X):
        assert_agree(got[i].tolist(), ref[i].tolist(), program.trees, row)
    got.sum().backward()
    assert not torch.isnan(theta.grad).any()


def test_torch_evaluator_at_the_guards_and_the_clip():
    import torch

    from fspgen.symbolic.differentiable import TorchProgram

    X = torch.tensor([[1.0, 0.0], [0.0, 1.0], [1.0, 2.0]], dtype=torch.float64, requires_grad=True)
    p = TorchProgram([["div", "s0", "s1"], ["log", "s0"]])
    out = p(X, torch.zeros(0, dtype=torch.float64))
    assert out[:, 0].tolist() == [1.0, 0.0, 0.5] and out[:, 1].tolist() == [0.0, 0.0, 0.0]
    out.sum().backward()
    assert torch.isfinite(X.grad).all()                       # div by 0 and log of 0 take the fallback
    assert X.grad[0, 1].item() == 0.0 and X.grad[1, 0].item() == 1.0  # a fallback is constant; 0 / 1 is not
    theta = torch.tensor([5.0], dtype=torch.float64, requires_grad=True)
    a = TorchProgram([["mul", 0, "s0"]])(torch.ones(1, 1, dtype=torch.float64), theta)
    assert a.item() == 1.0                                    # clipped, as spec.finish clips
    a.sum().backward()
    assert theta.grad.item() == 1.0                           # a loss that descends inward passes the clip
    theta.grad = None
    (-TorchProgram([["mul", 0, "s0"]])(torch.ones(1, 1, dtype=torch.float64), theta)).sum().backward()
    assert theta.grad.item() == 0.0                           # one that pushes past the limit does not
