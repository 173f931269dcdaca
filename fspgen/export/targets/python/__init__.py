"""Plain Python 3 using only ``math`` (DESIGN.md contract 4): ``<prefix>.py`` with ``step(t, obs)``.

Loaded as a module from the file it wrote (under a name of our own, never imported by its
prefix) and timed by calling ``step`` over recorded observations.
"""

from __future__ import annotations

import importlib.util
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from ....errors import FspgenError
from ....resources import templates
from ....symbolic.syntax import MATH, MATH_PRELUDE
from ...target import Controller, ExportTarget


def load_module_step(path: Path):
    """The ``step`` function of a generated Python controller file."""
    spec = importlib.util.spec_from_file_location(f"fspgen_export_{abs(hash(str(path)))}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.step


class PythonTarget(ExportTarget):
    name = "python"
    description = "Python 3, standard library only"
    syntax = MATH
    files = (("policy.py.j2", ".py"),)
    template_dir = templates("python")
    bench_label = "Python export"
    bench_key = "python_export"

    def decl(self, name: str, value: str) -> str:
        return f"{name} = {value}"

    def helper_name(self, prefix: str, op: str) -> str:
        return f"_{op}"

    def param(self, name: str) -> str:
        return name

    def obs(self, index: str) -> str:
        return f"obs[{index}]"

    def theta(self, prefix: str) -> str:
        return "OMEGA * (t % PERIOD)"

    def leg_clock(self, prefix: str, index: str = "leg") -> tuple[list[str], str]:
        return [], f"math.sin(theta + PHASE[{index}])"

    def leg_side(self, prefix: str, index: str = "leg") -> str:
        return f"SIDE[{index}]"

    def prepare(self, lowered):
        from ...lowering import hoist_step_invariant

        return hoist_step_invariant(lowered)  # the hull and lidar terms once per step, not once per leg

    def extra_context(self, policy, prefix: str) -> dict:
        return {"prelude": MATH_PRELUDE.strip()}

    def check_prefix(self, prefix: str) -> None:
        super().check_prefix(prefix)
        if prefix in sys.stdlib_module_names:
            raise FspgenError(f"--prefix {prefix!r} would shadow the standard library module of that name")

    def load(self, policy, paths: list[Path], workdir: Path, prefix: str) -> Controller:
        step = load_module_step(paths[0])
        return lambda obs, t: np.asarray(step(t, [float(v) for v in obs]))

    def time_per_step(self, policy, obs: np.ndarray, repeats: int, workdir: Path, lowered,
                      math: str = "libm") -> float:
        from ... import export

        step = load_module_step(export(policy, self.name, workdir, "fsp_policy", lowered=lowered, math=math)[0])
        return time_rows(lambda t, row: step(t, row), obs, repeats)


def time_rows(fn, obs: np.ndarray, repeats: int) -> float:
    """Median ns per call of ``fn(t, row)`` over the rows of ``obs`` (plain lists, as a user would pass)."""
    rows = [list(map(float, o)) for o in obs]
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        for t, row in enumerate(rows):
            fn(t, row)
        per.append((time.perf_counter_ns() - t0) / len(rows))
    return statistics.median(per)


TARGET = PythonTarget()
