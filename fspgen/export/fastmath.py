"""``--math fast``: table-driven float32 sin, cos, exp and log for the C export, and their error bounds.

Why tables: on an 8-bit AVR every float operation is a ~100-cycle software routine and avr-libc's
``sin`` is ~1,650 cycles, so a 128-leg controller with a ``sin`` and a ``cos`` per leg cannot reach
the simulator's 50 Hz (634,373 cycles per step measured on the ATmega2560). Each fast function does
one float multiply (none for ``log``), one float<->integer conversion and the rest in 32-bit integer
arithmetic: a fixed-point argument indexes a table and interpolates linearly, with a 16 x 16 -> 32 bit
multiply. The same code runs on every target (faster than libm on hosts and Cortex-M too).

Bounds (``MAX_ERROR``), measured against float64 on dense grids by ``tests/test_fastmath.py`` and
stated *beyond* float32's own rounding of the result (½ ulp, which libm also spends):

* ``sin``, ``cos``: ≤ 1e-6 absolute. Fast path for |x| ≤ 2π (quarter-wave table of 1,025 entries,
  step π/2048, interpolation error ≤ 2.9e-7; the product x·2²⁸/2π is rounded to 24 bits, ≤ 3.7e-7
  rad there); beyond 2π, NaN and infinities, libm.
* ``exp``: ≤ 1e-6 relative. Fast path for |x| ≤ 8 (2^f table of 513 entries, step 1/512 in log2,
  interpolation ≤ 2.3e-7; rounding of x·log2(e) costs |x|·6e-8 ≤ 4.8e-7); beyond, libm.
* ``log``: ≤ 1e-6 absolute. Fast path for x in [2⁻¹⁶, 2¹⁷) (log1p table of 1,025 entries over the
  mantissa, ≤ 1.2e-7; ln 2 in Q26 times an exponent of at most 16, ≤ 1.2e-7); else libm.

Everything outside a fast path goes to libm, so the bounds hold for every float input; the speed
holds where policy inputs live (joint angles, the clock, normalised speeds). Tables are emitted
only for the functions a program calls.
"""

from __future__ import annotations

import math
import re
import struct

FUNCTIONS = ("sin", "cos", "exp", "log")
MATHS = ("libm", "fast", "simd")
"""Every --math choice: the platform's libm, these tables, and the polynomials of ``simdmath``."""
MAX_ERROR = {"sin": ("absolute", 1e-6), "cos": ("absolute", 1e-6), "exp": ("relative", 1e-6),
             "log": ("absolute", 1e-6)}

SIN_BITS = 10   # 2^10 intervals per quarter wave
EXP_BITS = 9    # 2^9 intervals per octave
LOG_BITS = 10   # 2^10 intervals over the mantissa [1, 2)
EXP_LIMIT = 8.0
LOG_EXPONENT_LIMIT = 16


def f32_bits(value: float) -> int:
    """The IEEE-754 bits of ``value`` rounded to float32."""
    return struct.unpack("<I", struct.pack("<f", value))[0]


def _q(value: float, bits: int) -> int:
    return int(round(value * 2.0 ** bits))


def tables() -> dict[str, list[int]]:
    """The fixed-point tables (unsigned 32-bit), by function; ``cos`` shares ``sin``'s."""
    n = 1 << SIN_BITS
    sin_q30 = [_q(math.sin(i * (math.pi / 2) / n), 30) for i in range(n + 1)]
    sin_q30.append(sin_q30[-1])  # the mirror of a quadrant's start reads one past the end with weight 0
    m = 1 << EXP_BITS
    exp2_q30 = [_q(2.0 ** (i / m), 30) for i in range(m + 1)]
    k = 1 << LOG_BITS
    log_q30 = [_q(math.log1p(i / k), 30) for i in range(k + 1)]
    return {"sin": sin_q30, "exp": exp2_q30, "log": log_q30}


def used_functions(code: str) -> set[str]:
    """Which of ``FUNCTIONS`` the printed C calls (``f32_sin(`` & co.)."""
    return {name for name in FUNCTIONS if re.search(rf"\bf32_{name}\(", code)}


def context(used: set[str]) -> dict:
    """Template variables of ``templates/fast_math.c.j2`` for the functions in ``used``."""
    t = tables()

    def rows(values: list[int]) -> list[str]:
        items = [f"0x{v:08X}u" for v in values]
        return [", ".join(items[i:i + 6]) + "," for i in range(0, len(items), 6)]

    return {
        "fast": {name: name in used for name in FUNCTIONS},
        "sin_table": "sin" in used or "cos" in used,
        "sin_rows": rows(t["sin"]), "sin_size": len(t["sin"]),
        "exp_rows": rows(t["exp"]), "exp_size": len(t["exp"]),
        "log_rows": rows(t["log"]), "log_size": len(t["log"]),
        "two_pi_bits": f"0x{f32_bits(2 * math.pi):08X}u",
        "turn_scale": repr(float(struct.unpack('<f', struct.pack('<f', 2.0 ** 28 / (2 * math.pi)))[0])) + "F",
        "exp_limit_bits": f"0x{f32_bits(EXP_LIMIT):08X}u",
        "log2e_scale": repr(float(struct.unpack('<f', struct.pack('<f', math.log2(math.e) * 2.0 ** 25))[0])) + "F",
        "ln2_q26": f"{_q(math.log(2.0), 26)}",
        "log_exponent_limit": LOG_EXPONENT_LIMIT,
    }
