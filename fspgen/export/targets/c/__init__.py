"""C99 float32 for microcontrollers and hosts (DESIGN.md contract 4).

Writes ``<prefix>.h`` and ``<prefix>.c``: ``<prefix>_step(t, obs, act)``, only ``<math.h>`` and
``<stdint.h>``, no heap, constant tables in flash on AVR. Loaded on the host by compiling a
shared library with the strict flags and calling it through ctypes; timed by a C driver
(``templates/bench_main.c.j2``) so that no Python call overhead is counted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .... import spec

from ....errors import FspgenError
from ....resources import templates
from ....harness.toolchain import STRICT_FLAGS, HostController, build_shared, require, run
from ....symbolic.syntax import C99
from ...target import Controller, ExportTarget, Layout

RESERVED = frozenset("""auto break case char const continue default do double else enum extern float for goto if
inline int long register restrict return short signed sizeof static struct switch typedef union unsigned void
volatile while main""".split())


CLOCK_TABLE_MAX_PERIOD = 256
"""Periods up to this get the clock's sin and cos as two tables (2 KB at most); longer ones call sinf."""
FINISH_PASS_MIN_ACT = 16
"""From this many actions the finish runs as its own loop over ``act`` (vectorised: 128 legs 460 -> 313 ns on
the host, clock table included); below it, inline (a 4-float pass stalls on store forwarding: 2 legs 11 vs 21 ns)."""


SIMD_FLAGS = ["-O3", "-fno-trapping-math", "-ffp-contract=fast", "-march=native"]
"""How ``fspgen bench`` compiles a --math simd export: the vectoriser (-O3), selects of values whose computation
could raise a floating-point exception (-fno-trapping-math; nothing here reads the exception flags), fused
multiply-adds in the polynomials (-ffp-contract=fast, off by default under -std=c99: 128 legs ~1,180 -> ~950 ns;
``tests/test_simdmath.py`` holds the bounds with and without) and this machine's vector unit."""


class CTarget(ExportTarget):
    name = "c"
    description = "C99 float32 (gcc, arm-none-eabi-gcc, avr-gcc)"
    syntax = C99
    files = (("policy.h.j2", ".h"), ("policy.c.j2", ".c"))
    template_dir = templates("c")
    bench_label = "C (gcc -O2)"
    bench_key = "c_host_O2"
    maths = ("libm", "fast", "simd")
    layouts = {"cmake": Layout((("CMakeLists.txt.j2", "CMakeLists.txt"),
                                ("cmake/arm-none-eabi.cmake.j2", "cmake/arm-none-eabi.cmake"))),
               "arduino": Layout((("arduino/library.properties.j2", "library.properties"),
                                  ("arduino/Walk.ino.j2", "examples/Walk/Walk.ino")), source_dir="src")}

    def math_label(self, math: str) -> str:
        return "C (gcc -O3 -march=native, --math simd)" if math == "simd" else super().math_label(math)

    def decl(self, name: str, value: str) -> str:
        return f"const float {name} = {value};"

    def helper_name(self, prefix: str, op: str) -> str:
        return f"{prefix}_{op}"

    def param(self, name: str) -> str:
        return f"float {name}"

    def index(self, value: int) -> str:
        return f"{value}u"

    def obs(self, index: str) -> str:
        return f"obs[{index}]"

    def theta(self, prefix: str) -> str:
        return f"(float)(t % {prefix.upper()}_PERIOD) * {prefix.upper()}_OMEGA"

    def leg_clock(self, prefix: str, index: str = "leg") -> tuple[list[str], str]:
        # sin(theta + phi) = sin(theta) cos(phi) + cos(theta) sin(phi): the clock's sin and cos once per
        # step (a table read, see extra_context) instead of a sinf per leg; float32 error stays ~1e-7
        P = prefix.upper()
        return ([f"const float clock_sin = {prefix}_clock_sin(t);", f"const float clock_cos = {prefix}_clock_cos(t);"],
                f"clock_sin * {P}_ROM_FLOAT(&{P}_PHASE_COS[{index}]) + "
                f"clock_cos * {P}_ROM_FLOAT(&{P}_PHASE_SIN[{index}])")

    def leg_side(self, prefix: str, index: str = "leg") -> str:
        P = prefix.upper()
        return f"{P}_ROM_FLOAT(&{P}_PHASE_COS[{index}])"

    def prepare(self, lowered):
        from ...lowering import hoist_phases, hoist_step_invariant

        return hoist_phases(hoist_step_invariant(lowered))

    def phase_load(self, prefix: str, value: int) -> str:
        return f"phase_values[leg_phase][{value}]"

    def extra_context(self, policy, prefix: str) -> dict:
        from ...emit import table_rows

        table = policy.period <= CLOCK_TABLE_MAX_PERIOD
        angles = [spec.clock_angle(k, policy.period) for k in range(policy.period)] if table else []
        return {"strict_flags": " ".join(STRICT_FLAGS), "clock_table": table,
                "clock_sin_rows": table_rows([self.syntax.number(math.sin(a)) for a in angles]),
                "clock_cos_rows": table_rows([self.syntax.number(math.cos(a)) for a in angles]),
                "finish_pass": policy.act_dim >= FINISH_PASS_MIN_ACT,
                "finish_open": f"{prefix.upper()}_INLINE_FINISH(" if policy.act_dim >= FINISH_PASS_MIN_ACT
                else f"{prefix}_finish(", "finish_close": ")"}

    def check(self, lowered) -> str | None:
        from ...fidelity import check_float32

        return check_float32(lowered)

    def check_prefix(self, prefix: str) -> None:
        super().check_prefix(prefix)
        if prefix in RESERVED:
            raise FspgenError(f"--prefix {prefix!r} is a C keyword")
        if prefix.startswith("_"):
            raise FspgenError(f"--prefix {prefix!r}: identifiers starting with an underscore are reserved in C")
        if prefix == "f32":
            raise FspgenError("--prefix 'f32' collides with the generated float32 math wrappers (f32_sin, ...)")

    def load(self, policy, paths: list[Path], workdir: Path, prefix: str) -> Controller:
        c_file = next(p for p in paths if p.suffix == ".c")
        return HostController(build_shared(c_file, workdir / f"lib{prefix}.so"), prefix, policy.act_dim)

    def time_per_step(self, policy, obs: np.ndarray, repeats: int, workdir: Path, lowered,
                      math: str = "libm") -> float:
        from ... import export

        export(policy, self.name, workdir, "fsp_policy", lowered=lowered, math=math)
        return self._time(workdir, obs, repeats, SIMD_FLAGS if math == "simd" else ("-O2",))

    def floor_per_step(self, policy, obs: np.ndarray, repeats: int, workdir: Path) -> float:
        """ns per step of the same interface and loop with every expression replaced by a load and a
        store (``templates/floor.c.j2``): what memory traffic and the call cost before any arithmetic."""
        from ...emit import template_environment

        ctx = {"prefix": "fsp_policy", "PREFIX": "FSP_POLICY", "legs": policy.legs, "obs_dim": policy.obs_dim,
               "act_dim": policy.act_dim, "dimx": policy.dimx, "legs_start": spec.LEGS_START, "leg_dim": spec.LEG_DIM,
               "joints_per_leg": spec.JOINTS_PER_LEG, "period": policy.period, "version": "floor",
               "source": "floor", "digest": "floor"}
        env = template_environment(self.template_dir)
        workdir.mkdir(parents=True, exist_ok=True)
        (workdir / "fsp_policy.h").write_text(env.get_template("policy.h.j2").render(**ctx))
        (workdir / "fsp_policy.c").write_text(env.get_template("floor.c.j2").render(**ctx))
        return self._time(workdir, obs, repeats)

    def _time(self, workdir: Path, obs: np.ndarray, repeats: int, optimise: Sequence[str] = ("-O2",)) -> float:
        """Median ns per step of ``workdir/fsp_policy.c`` over ``obs``, by the C driver (gcc -O2 unless told)."""
        from ...emit import template_environment

        require("gcc", "gcc")
        prefix = "fsp_policy"
        driver = template_environment(self.template_dir).get_template("bench_main.c.j2").render(
            prefix=prefix, PREFIX=prefix.upper())
        (workdir / "bench_main.c").write_text(driver)
        exe = workdir / "bench"
        run(["gcc", *STRICT_FLAGS, *optimise, "-I", str(workdir), str(workdir / "bench_main.c"),
             str(workdir / f"{prefix}.c"), "-o", str(exe), "-lm"], "gcc bench driver")
        data = workdir / "obs.f32"
        obs.astype(np.float32).tofile(data)
        # enough passes for a stable median of a ~100 ns controller, but no more than ~2 s for a big network
        probe = float(run([str(exe), str(data), str(len(obs)), "1"], "C bench").strip())
        reps = max(3, min(max(repeats, 3) * max(1, 20000 // len(obs)), int(2e9 / max(probe * len(obs), 1.0))))
        return float(run([str(exe), str(data), str(len(obs)), str(reps)], "C bench").strip())


TARGET = CTarget()
