"""Does the float32 form of a lowered program act like the policy? Checked before C is written.

Training, ``Policy.act`` and verify compute in float64; the C export in float32. For most
programs the difference is rounding (~1e-7), but an ill-conditioned one (``sin`` of a 1e5-scale
argument, products of ``exp``) can differ by the whole action range. The C target therefore
evaluates the lowered program (the very expressions it prints, temporaries included) in float32
with numpy, on float32 inputs sampled from the box ``spec.input_ranges`` plus its corners, and
compares with the float64 reference on the same inputs.

The box is generous (it holds states a walker never visits together). When it fails, the check
goes to the states the policy actually reaches: observations recorded from reference rollouts
(``RECORDED_SEEDS`` episodes). If float32 matches there, the export is written with a note saying
where outside those states it does not (fspgen verify then checks the closed loop); if it fails
there too, the export is refused with the output, the size of the difference and where it happens.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from .. import spec
from ..errors import FspgenError
from ..symbolic.evaluate import _numpy_apply, evaluate
from ..symbolic.sympy_bridge import PROTECTED_FUNCTIONS, input_symbols
from .lowering import Lowered

TOLERANCE = 1e-4
"""The same bound as verify's open-loop check (``harness.recording.OPEN_LOOP_TOLERANCE``)."""
SAMPLES = 4000
RECORDED_SEEDS = 2

_F32_MODULE = {fn.__name__: (lambda name: lambda *a: _numpy_apply(name, [np.asarray(x, np.float32) for x in a]))(name)
               for name, fn in PROTECTED_FUNCTIONS.items()}


def sample_inputs(dimx: bool, legs: int, width: int, rows: int = SAMPLES, seed: int = 0) -> np.ndarray:
    """``width`` float32-representable inputs: uniform in the box, a quarter of them on its faces. The side input
    (a Dim-X row's 21st) is drawn after the 20 of the leg row, so their sample is the one it was before the side."""
    box = np.array(spec.input_ranges(dimx, legs))[:width]
    rng = np.random.default_rng(seed)

    def draw(part: np.ndarray) -> np.ndarray:
        X = rng.uniform(part[:, 0], part[:, 1], (rows, len(part)))
        faces = rng.integers(0, 2, (rows // 4, len(part)))
        X[: rows // 4] = np.where(faces, part[:, 1], part[:, 0])
        return X

    row = min(width, spec.LEG_OBS_DIM) if dimx else width
    return np.concatenate([draw(box[:row]), draw(box[row:])], axis=1).astype(np.float32)


def float32_actions(low: Lowered, X: np.ndarray) -> np.ndarray:
    """(rows, outputs) finished actions of the lowered program computed in float32."""
    syms = input_symbols(X.shape[1])
    values: dict[sp.Symbol, np.ndarray] = {s: X[:, i] for i, s in enumerate(syms)}

    def run(expr: sp.Expr) -> np.ndarray:
        free = sorted(expr.free_symbols, key=lambda s: s.name)
        fn = sp.lambdify(free, expr, modules=[_F32_MODULE, "numpy"])
        out = np.asarray(fn(*(values[s] for s in free)))
        return np.broadcast_to(out.astype(np.float32, copy=False), (X.shape[0],))

    with np.errstate(all="ignore"):
        for sym, expr in [*low.shared, *low.phase, *low.local]:
            values[sym] = run(expr)
        raw = np.stack([run(e) for e in low.outputs], axis=-1)
    return spec.finish(raw.astype(np.float64))


def _worst(low: Lowered, X: np.ndarray) -> tuple[float, int, int]:
    err = np.abs(float32_actions(low, X) - evaluate(low.policy.program, X.astype(np.float64)))
    row, j = np.unravel_index(int(err.argmax()), err.shape)
    return float(err.max()), int(row), int(j)


def recorded_inputs(policy, seeds: int = RECORDED_SEEDS) -> np.ndarray:
    """Policy inputs along reference rollouts (leg-centric rows with Dim-X), as float32 (either policy kind)."""
    from ..dimx import DimX
    from ..rollout import rollout

    env = policy.make_env()
    dimx = DimX(policy.legs, policy.period, policy.phases, side=policy.input_dim > spec.LEG_OBS_DIM) \
        if policy.dimx else None  # once, not per recorded step
    rows = []
    for seed in range(seeds):
        ep = rollout(env, policy.act, seed=seed, record=True)
        for t, obs in enumerate(ep.observations):
            o = np.asarray(obs, np.float32).astype(np.float64)
            rows.append(dimx.leg_obs(o, t) if dimx is not None else o[None, :])
    return np.concatenate(rows).astype(np.float32)


def check_float32(low: Lowered) -> str | None:
    """None when float32 matches on the whole box; a note when only on the recorded states; else a FspgenError."""
    policy = low.policy
    names = spec.action_names(policy.dimx, policy.legs)
    X = sample_inputs(policy.dimx, policy.legs, policy.input_dim)
    worst, row, j = _worst(low, X)
    if worst <= TOLERANCE:
        return None
    where = ", ".join(f"s{i}={X[row, i]:.4g}" for i in sorted(low.inputs))[:160]
    R = recorded_inputs(policy)
    on_path, prow, pj = _worst(low, R)
    if on_path <= TOLERANCE:
        return (f"float32 matches the policy within {on_path:.1e} on the states of {RECORDED_SEEDS} recorded "
                f"episodes, but {names[j]} differs by {worst:.2g} elsewhere in the sensor box (e.g. {where})")
    inputs = ", ".join(f"s{i}={R[prow, i]:.4g}" for i in sorted(low.inputs))[:160]
    raise FspgenError(f"the float32 C form of {names[pj]} = {low.simplified_equations[pj][:80]} differs from the "
                      f"float64 policy by {on_path:.3g} (tolerance {TOLERANCE:g}) on a state it reaches ({inputs}); "
                      "the expression is too ill-conditioned for float32 (export --lang python keeps float64)")


def network_float32_actions(policy, X: np.ndarray) -> np.ndarray:
    """(rows, outputs) finished actions of a network computed in float32, as its C export computes them."""
    return spec.finish(policy.forward(X, np.float32).astype(np.float64))


def check_network_float32(policy) -> str | None:
    """``check_float32`` for a network (``NNPolicy``): its float32 forward pass against the float64 one on the
    sensor box, then on recorded states; None, a note, or a FspgenError naming the output and the size."""
    names = spec.action_names(policy.dimx, policy.legs)
    big = max(float(np.max(np.abs(np.concatenate([w.ravel(), b.ravel()]))))
              for w, b in zip(policy.weights, policy.biases))
    if big > float(np.finfo(np.float32).max):
        raise FspgenError(f"the network has a weight of magnitude {big:.3g}, beyond float32 (3.4e38): its C form "
                          "cannot hold it (export --lang python keeps float64)")

    def worst(X: np.ndarray) -> tuple[float, int]:
        ref = spec.finish(policy.forward(X))
        err = np.abs(network_float32_actions(policy, X) - ref)
        return float(err.max()), int(np.unravel_index(int(err.argmax()), err.shape)[1])

    box, _ = worst(sample_inputs(policy.dimx, policy.legs, policy.input_dim))
    if box <= TOLERANCE:
        return None
    on_path, j = worst(recorded_inputs(policy))
    if on_path <= TOLERANCE:
        return (f"float32 matches the network within {on_path:.1e} on the states of {RECORDED_SEEDS} recorded "
                f"episodes, but differs by up to {box:.2g} elsewhere in the sensor box")
    raise FspgenError(f"the float32 C form of the network's {names[j]} differs from the float64 network by "
                      f"{on_path:.3g} (tolerance {TOLERANCE:g}) on a state it reaches; its weights are too large "
                      "for float32 (export --lang python keeps float64)")
