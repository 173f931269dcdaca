"""``fspgen bench``: nanoseconds per control step (the paper's Table III), per backend.

Every backend runs the same recorded observations: the exported C (host gcc -O2,
timed inside a C driver so no Python call overhead is counted), the exported
Python module, and the in-package evaluator (``Policy.act``). Medians of
``repeats`` passes over the recorded steps.
"""

from __future__ import annotations

import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from ..export import export, template_environment
from ..export.lowering import Lowered, lower
from ..policy import Policy
from .toolchain import STRICT_FLAGS, require, run
from .verify import PREFIX, load_python_export, record


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {platform.system()} {platform.release()}, Python {platform.python_version()}"


def _time_python(fn, obs: np.ndarray, repeats: int) -> float:
    rows = [list(map(float, o)) for o in obs]
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        for t, o in enumerate(rows):
            fn(t, o)
        per.append((time.perf_counter_ns() - t0) / len(rows))
    return statistics.median(per)


def bench_c(policy: Policy, obs: np.ndarray, repeats: int, workdir: Path, lowered: Lowered | None = None) -> float:
    require("gcc", "gcc")
    export(policy, "c", workdir, PREFIX, lowered=lowered)
    (workdir / "bench_main.c").write_text(template_environment().get_template("c/bench_main.c.j2").render(
        prefix=PREFIX, PREFIX=PREFIX.upper()))
    exe = workdir / "bench"
    run(["gcc", *STRICT_FLAGS, "-O2", "-I", str(workdir), str(workdir / "bench_main.c"), str(workdir / f"{PREFIX}.c"),
         "-o", str(exe), "-lm"], "gcc bench driver")
    data = workdir / "obs.f32"
    obs.astype(np.float32).tofile(data)
    reps = max(repeats, 3) * max(1, 20000 // len(obs))
    return float(run([str(exe), str(data), str(len(obs)), str(reps)], "C bench").strip())


def bench(policy: Policy, repeats: int = 7, as_json: bool = False) -> str:
    obs, _ = record(policy, seeds=1, steps=1000)
    with tempfile.TemporaryDirectory(prefix="fspgen-bench-") as tmp:
        tmp = Path(tmp)
        low = lower(policy)
        c_ns = bench_c(policy, obs, repeats, tmp / "c", low)
        py_path = export(policy, "python", tmp / "py", PREFIX, lowered=low)[0]
        module_step = load_python_export(py_path)
        py_ns = _time_python(lambda t, o: module_step(o, t), obs, repeats)
        pkg_ns = _time_python(lambda t, o: policy.act(np.asarray(o), t), obs, repeats)
    result = {"machine": machine(), "legs": policy.legs, "steps": len(obs),
              "ns_per_step": {"c_host_O2": c_ns, "python_export": py_ns, "in_package": pkg_ns}}
    if as_json:
        return json.dumps(result)
    return "\n".join([
        f"machine: {result['machine']}",
        f"{policy.legs} legs, {len(obs)} recorded steps, median of {repeats} passes",
        f"{'backend':22s} {'ns/step':>12s}",
        f"{'C (gcc -O2)':22s} {c_ns:12.1f}",
        f"{'Python export':22s} {py_ns:12.1f}",
        f"{'in-package (numpy)':22s} {pkg_ns:12.1f}",
    ])


