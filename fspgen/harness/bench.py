"""``fspgen bench``: nanoseconds per control step (the paper's Table III), per backend.

Every backend runs the same recorded observations: each registered export target, timed
the way that target is used (the C export inside a C driver, so no Python call overhead is
counted; the Python export through its ``step``), and the in-package evaluator
(``Policy.act``). Medians of ``repeats`` passes over the recorded steps.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np

from ..export import targets
from ..export.lowering import lower
from ..export.targets.python import time_rows
from ..policy import Policy
from ..host import describe as machine
from .recording import record


def torch_actor_ns(policy, obs: np.ndarray, repeats: int) -> float:
    """ns per step of the policy's MLP as a torch module, one observation at a time (the Dim-X actor
    runs its legs as one batch of rows, as during training)."""
    import time

    import torch

    layers = []
    for k, (w, b) in enumerate(zip(policy.weights, policy.biases)):
        lin = torch.nn.Linear(w.shape[1], w.shape[0])
        with torch.no_grad():
            lin.weight.copy_(torch.from_numpy(w))
            lin.bias.copy_(torch.from_numpy(b))
        layers += [lin, torch.nn.Tanh() if k == len(policy.weights) - 1 else torch.nn.ReLU()]
    net = torch.nn.Sequential(*layers).float()
    index = None
    if policy.dimx:
        from ..spec import leg_gather_index

        index = torch.from_numpy(leg_gather_index(policy.legs))
    rows = torch.from_numpy(obs.astype(np.float32))
    per = []
    with torch.no_grad():
        for _ in range(repeats):
            t0 = time.perf_counter_ns()
            for r in rows:
                net(r[index] if index is not None else r[None, :])
            per.append((time.perf_counter_ns() - t0) / len(rows))
    return float(np.median(per))


def bench(policy: Policy, repeats: int = 7, as_json: bool = False) -> str:
    obs, _ = record(policy, seeds=1)
    timings: dict[str, float] = {}
    labels: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="fspgen-bench-") as tmp:
        low = lower(policy) if hasattr(policy, "program") else None  # symbolic: simplified once
        for name in targets.names():
            target = targets.get(name)
            key = target.bench_key
            timings[key] = target.time_per_step(policy, obs, repeats, Path(tmp) / name, low)
            labels[key] = target.bench_label
            for math in target.maths[1:] if low is not None else ():  # the choices beside libm
                timings[f"{key}_{math}"] = target.time_per_step(policy, obs, repeats, Path(tmp) / f"{name}-{math}",
                                                                low, math=math)
                labels[f"{key}_{math}"] = target.math_label(math)
        c = targets.get("c")
        timings["c_floor"] = c.floor_per_step(policy, obs, repeats, Path(tmp) / "floor")
        labels["c_floor"] = "C floor (loads+stores)"
    timings["in_package"] = time_rows(lambda t, row: policy.act(np.asarray(row), t), obs, repeats)
    labels["in_package"] = "in-package (numpy)"
    if hasattr(policy, "weights"):  # a neural network: also its actor in torch, batch 1 (Table III's NN rows)
        timings["torch_actor"] = torch_actor_ns(policy, obs, repeats)
        labels["torch_actor"] = "TD3 actor in torch (batch 1)"
    result = {"machine": machine(), "legs": policy.legs, "steps": len(obs), "ns_per_step": timings}
    if as_json:
        return json.dumps(result)
    return "\n".join([f"machine: {result['machine']}",
                      f"{policy.legs} legs, {len(obs)} recorded steps, median of {repeats} passes",
                      f"{'backend':40s} {'ns/step':>12s}",
                      *(f"{labels[k]:40s} {v:12.1f}" for k, v in timings.items())])
