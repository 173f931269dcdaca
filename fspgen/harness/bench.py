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
from .recording import machine, record


def bench(policy: Policy, repeats: int = 7, as_json: bool = False) -> str:
    obs, _ = record(policy, seeds=1)
    timings: dict[str, float] = {}
    labels: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="fspgen-bench-") as tmp:
        low = lower(policy)  # simplified once for every target
        for name in targets.names():
            target = targets.get(name)
            key = target.bench_key
            timings[key] = target.time_per_step(policy, obs, repeats, Path(tmp) / name, low)
            labels[key] = target.bench_label
    timings["in_package"] = time_rows(lambda t, row: policy.act(np.asarray(row), t), obs, repeats)
    labels["in_package"] = "in-package (numpy)"
    result = {"machine": machine(), "legs": policy.legs, "steps": len(obs), "ns_per_step": timings}
    if as_json:
        return json.dumps(result)
    return "\n".join([f"machine: {result['machine']}",
                      f"{policy.legs} legs, {len(obs)} recorded steps, median of {repeats} passes",
                      f"{'backend':22s} {'ns/step':>12s}",
                      *(f"{labels[k]:22s} {v:12.1f}" for k, v in timings.items())])
