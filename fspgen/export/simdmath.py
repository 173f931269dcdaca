"""``--math simd``: branch-free polynomial float32 sin, cos, exp and log for the C export on hosts
with vector units, and the error bounds they are held to.

Why a second fast math: ``--math fast`` reads tables, which suits an 8-bit AVR but not a vector
unit (a table read per lane is a gather, its libm fallbacks are branches), and glibc's ``sinf``
& co. are calls the compiler cannot vectorise without ``-ffast-math`` (which would also drop the
NaN test of the action contract). Here every function is straight-line float and 32-bit integer
arithmetic with selects, inlined into the per-leg loop, so ``gcc -O3 -fno-trapping-math`` with a
SIMD ``-march`` (AVX2, AVX-512, NEON) runs 4–16 legs per instruction. sin, cos and exp use their
Taylor series, truncated where the next term is below 1e-7 on the reduced range; log uses a
least-squares polynomial on Chebyshev nodes, computed here, so that it needs no division (the
slowest vector instruction; against the atanh series with one, no difference showed above the
host's noise at 128 legs, but soft-float cores pay ~10x a multiply for it). The range reductions are Cody–Waite with constants split here so that every
product in them is exact.

Bounds (``MAX_ERROR``), beyond float32's own rounding of the result (½ ulp, as for ``fast``),
checked on dense grids by ``tests/test_simdmath.py``:

* ``sin``, ``cos``: ≤ 1e-6 absolute for |x| ≤ ``TRIG_LIMIT``; beyond it (and for NaN and the
  infinities) the whole step is recomputed with libm's ``sinf``/``cosf`` — the generated step
  function keeps a flag — so the bound holds for every input.
* ``exp``: ≤ 1e-6 relative for results in the normal range (x ≥ −87.3), ≤ 1.2e-38 absolute below;
  +inf from 88.73, NaN for NaN.
* ``log``: ≤ 1e-6 absolute for every positive float, subnormals included; −inf at 0, NaN below 0
  and for NaN, +inf at +inf.
"""

from __future__ import annotations

import math
import re
import struct

import numpy as np

MAX_ERROR = {"sin": ("absolute", 1e-6), "cos": ("absolute", 1e-6), "exp": ("relative", 1e-6),
             "log": ("absolute", 1e-6)}

TRIG_LIMIT = 8192.0
"""|x| up to which sin and cos reduce by pi/2 in float32: the quotient stays below 2^13, so its products
with the 11-bit parts of pi/2 are exact; past it the step falls back to libm."""
PI_HALF_PART_BITS = 11
LN2_HI_BITS = 16   # k * ln2_hi exact for |k| < 2^8 (exp's and log's exponents)
SERIES_REMAINDER = 1e-7


def f32(value: float) -> float:
    """``value`` rounded to float32."""
    return struct.unpack("<f", struct.pack("<f", value))[0]


def literal(value: float) -> str:
    """A C float literal that reads back to exactly the float32 ``value``."""
    text = f"{f32(value):.9g}"
    return (text if any(c in text for c in ".e") else text + ".0") + "F"


def split(value: float, bits: int, parts: int) -> list[float]:
    """``value`` as ``parts`` floats: all but the last with at most ``bits`` significant bits (so their
    products with small integers are exact), the last the float32 of what remains."""
    out, rest = [], value
    for _ in range(parts - 1):
        exponent = math.frexp(rest)[1]
        scale = 2.0 ** (bits - exponent)
        out.append(round(rest * scale) / scale)
        rest -= out[-1]
    return out + [f32(rest)]


def _terms(coefficient, reach: float) -> list[float]:
    """Series coefficients c_n = coefficient(n), n = 0, 1, ..., up to the first term c_n * reach^n below
    ``SERIES_REMAINDER``, which is left out (with the rest, smaller still: the series here alternate or
    shrink geometrically)."""
    out, n = [], 0
    while n < 2 or abs(coefficient(n)) * reach ** n >= SERIES_REMAINDER:
        out.append(coefficient(n))
        n += 1
    return out


LOG_FIT_DEGREE = 6   # max |error| 5.3e-8 over the mantissa range before float32 evaluation
LOG_FIT_NODES = 400


def _log_tail(f: np.ndarray) -> np.ndarray:
    """(log(1 + f) - f + f^2/2) / f^3, the part of log1p the polynomial fits; by its series near 0, where the
    difference would cancel."""
    direct = (np.log1p(f) - f + f * f / 2) / np.where(f == 0, 1.0, f) ** 3
    series = sum((-1) ** (n + 1) * f ** (n - 3) / n for n in range(3, 20))
    return np.where(np.abs(f) < 0.05, series, direct)


def log_fit() -> list[float]:
    """Coefficients of Q with log(1 + f) = f - f^2/2 + f^3 Q(f) for f = m - 1, m in [sqrt(1/2), sqrt(2)): least
    squares on Chebyshev nodes of that interval (deterministic: the same file for the same fspgen)."""
    a, b = math.sqrt(0.5) - 1, math.sqrt(2.0) - 1
    k = np.arange(LOG_FIT_NODES)
    nodes = (a + b) / 2 + (b - a) / 2 * np.cos(np.pi * (k + 0.5) / LOG_FIT_NODES)
    return [float(c) for c in np.polynomial.polynomial.polyfit(nodes, _log_tail(nodes), LOG_FIT_DEGREE)]


def horner(coefficients: list[float], var: str) -> str:
    """C text of sum c_k var^k by Horner's rule."""
    text = literal(coefficients[-1])
    for c in reversed(coefficients[:-1]):
        text = f"{literal(c)} + {var} * ({text})"
    return text


def context() -> dict:
    """Template variables of ``templates/simd_math.c.j2``."""
    quarter = math.pi / 4   # |r| after the reduction by pi/2
    # sin r = r (1 + z * S(z)), cos r = 1 + z * C(z), z = r^2: odd and even Taylor terms in z
    sin_z = _terms(lambda n: (-1) ** (n + 1) / math.factorial(2 * n + 3), quarter ** 2)
    cos_z = _terms(lambda n: (-1) ** (n + 1) / math.factorial(2 * n + 2), quarter ** 2)
    exp_r = _terms(lambda n: 1.0 / math.factorial(n), math.log(2) / 2)
    pi_half = split(math.pi / 2, PI_HALF_PART_BITS, 4)
    ln2 = split(math.log(2), LN2_HI_BITS, 2)
    return {
        "simd_sin_poly": horner(sin_z, "z"), "simd_cos_poly": horner(cos_z, "z"),
        "simd_exp_poly": horner(exp_r, "r"), "simd_log_poly": horner(log_fit(), "f"),
        "simd_pi_half": [literal(p) for p in pi_half], "simd_two_over_pi": literal(2 / math.pi),
        "simd_ln2": [literal(p) for p in ln2], "simd_log2e": literal(1 / math.log(2)),
        "simd_trig_limit": literal(TRIG_LIMIT),
    }


_TRIG_CALL = re.compile(r"\bf32_(sin|cos)\(")


def flagged(line: str, flag: str) -> str:
    """A printed line with every ``f32_sin(x)`` / ``f32_cos(x)`` turned into the polynomial that raises
    ``flag`` when x is out of its range: ``f32_simd_sin(&flag, x)``."""
    return _TRIG_CALL.sub(lambda m: f"f32_simd_{m.group(1)}(&{flag}, ", line)
