"""``fspgen export``: standalone C99 float32 and stdlib-Python controllers (contract 4).

The shape of the generated files lives in ``templates/c`` and ``templates/python``;
this module computes what goes into them: the lowered program (simplified, CSE'd,
split into per-step and per-leg work), the input bindings, the protected-operator
helpers rendered from ``symbolic.tokens`` and the baked phase table.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import jinja2
import sympy as sp

from .. import __version__
from ..errors import FspgenError
from ..policy import Policy
from ..symbolic.syntax import C99, MATH, MATH_PRELUDE, Syntax
from ..symbolic.tokens import OPERATORS
from .lowering import LEG_LOCAL_INPUTS, Lowered, lower
from .printer import ExprPrinter

TEMPLATE_DIR = Path(__file__).resolve().parents[2] / "templates"
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class Language:
    """What differs between the exported languages besides the templates."""

    name: str
    syntax: Syntax
    files: tuple[tuple[str, str], ...]          # (template, output suffix)
    decl: str                                   # "const float {n} = {v};" / "{n} = {v}"
    helper_name: str                            # "{prefix}_{op}" / "_{op}"
    param: str                                  # "float {a}" / "{a}"
    clock: str                                  # leg i's clock, s0 = sin(theta + phi_i)
    clock_shared: tuple[str, ...]               # per-step lines the per-leg clock needs
    clock_global: str                           # a global policy reads the env's own clock, obs[0]
    obs: str                                    # obs[{i}]
    leg_obs: str                                # obs[5u + 5u * leg + {k}u]


C = Language("c", C99, (("c/policy.h.j2", ".h"), ("c/policy.c.j2", ".c")),
             "const float {n} = {v};", "{prefix}_{op}", "float {a}",
             # sin(theta + phi) = sin(theta) cos(phi) + cos(theta) sin(phi): two sinf per step instead of
             # one per leg (about 1,700 cycles each on an AVR); float32 error stays ~1e-7
             "clock_sin * {P}_ROM_FLOAT(&{P}_PHASE_COS[leg]) + clock_cos * {P}_ROM_FLOAT(&{P}_PHASE_SIN[leg])",
             ("const float clock_sin = f32_sin(theta);", "const float clock_cos = f32_cos(theta);"),
             "obs[0]", "obs[{i}]", "obs[5u + 5u * leg + {k}u]")
PYTHON = Language("python", MATH, (("python/policy.py.j2", ".py"),),
                  "{n} = {v}", "_{op}", "{a}", "math.sin(theta + PHASE[leg])", (), "obs[0]",
                  "obs[{i}]", "obs[5 + 5 * leg + {k}]")
LANGUAGES = {"c": C, "python": PYTHON}


def template_environment() -> jinja2.Environment:
    """The jinja2 environment over templates/: strict (a missing variable is an error), byte-stable."""
    return jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)), undefined=jinja2.StrictUndefined,
                              keep_trailing_newline=True, trim_blocks=False, lstrip_blocks=False)


def _input_expr(lang: Language, policy: Policy, i: int, prefix: str) -> str:
    if i == 0:
        return lang.clock.format(P=prefix.upper()) if policy.dimx else lang.clock_global
    if not policy.dimx or i < 5:
        return lang.obs.format(i=i)
    if i < 10:
        return lang.leg_obs.format(k=i - 5)
    return lang.obs.format(i=5 + 5 * policy.legs + (i - 10))


def _helpers(lang: Language, prefix: str) -> list[dict[str, str]]:
    out = []
    for name, op in OPERATORS.items():
        if not op.protected:
            continue
        args = ["a", "b"][: op.arity]
        out.append({"name": lang.helper_name.format(prefix=prefix, op=name),
                    "params": ", ".join(lang.param.format(a=a) for a in args),
                    "body": lang.syntax.render_op(name, args)})
    return out


def table_rows(items: list[str], per_row: int = 6) -> list[str]:
    """Items of a generated array initialiser, ``per_row`` to a line, each line ending in a comma."""
    return [", ".join(items[k:k + per_row]) + "," for k in range(0, len(items), per_row)]


def render(policy: Policy, lang_name: str, prefix: str = "fsp_policy", source: str = "policy.json",
           lowered: Lowered | None = None) -> dict[str, str]:
    """File name -> text of the exported controller (deterministic for a given policy)."""
    if not _IDENT.match(prefix):
        raise FspgenError(f"--prefix must be a C identifier (letters, digits, underscore), got {prefix!r}")
    lang = LANGUAGES[lang_name]
    low = lowered or lower(policy)
    names: dict[sp.Symbol, str] = {}
    printer = ExprPrinter(lang.syntax, lambda s: names[s], lambda op: lang.helper_name.format(prefix=prefix, op=op))

    shared_lines, local_lines = [], []
    if policy.dimx and 0 in low.inputs:
        shared_lines.extend(lang.clock_shared)
    for i in low.inputs:
        sym = sp.Symbol(f"s{i}", real=True)
        names[sym] = f"s{i}"
        per_leg = policy.dimx and i in LEG_LOCAL_INPUTS
        (local_lines if per_leg else shared_lines).append(lang.decl.format(n=f"s{i}", v=_input_expr(lang, policy, i, prefix)))
    for bucket, lines in ((low.shared, shared_lines), (low.local, local_lines)):
        for sym, expr in bucket:
            names[sym] = sym.name
            lines.append(lang.decl.format(n=sym.name, v=printer(expr)))

    ctx = {
        "prefix": prefix, "PREFIX": prefix.upper(), "version": __version__, "source": Path(source).name,
        "digest": low.digest, "legs": policy.legs, "obs_dim": policy.obs_dim, "act_dim": 2 * policy.legs,
        "period": policy.period, "omega": lang.syntax.number(policy.omega), "dimx": policy.dimx,
        "phase_rows": table_rows([lang.syntax.number(p) for p in policy.phases]) if policy.dimx else [],
        "phase_cos_rows": table_rows([lang.syntax.number(math.cos(p)) for p in policy.phases]) if policy.dimx else [],
        "phase_sin_rows": table_rows([lang.syntax.number(math.sin(p)) for p in policy.phases]) if policy.dimx else [],
        "clock_used": 0 in low.inputs,
        "raw_equations": low.raw_equations, "simplified_equations": low.simplified_equations,
        "tokens_before": low.tokens_before, "tokens_after": low.tokens_after,
        "helpers": _helpers(lang, prefix), "prelude": MATH_PRELUDE.strip(),
        "shared_lines": shared_lines, "local_lines": local_lines,
        "outputs": [printer(e) for e in low.outputs],
    }
    env = template_environment()
    return {prefix + suffix: env.get_template(tpl).render(**ctx) for tpl, suffix in lang.files}


def export(policy: Policy, lang_name: str, out_dir: Path, prefix: str = "fsp_policy",
           source: str = "policy.json", lowered: Lowered | None = None) -> list[Path]:
    """Write the controller files into ``out_dir``; returns their paths.

    ``lowered`` lets a caller that exports one policy several times simplify it once.
    """
    files = render(policy, lang_name, prefix, source, lowered)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise FspgenError(f"{out_dir}: cannot create output folder ({err.strerror})") from None
    paths = []
    for name, text in files.items():
        path = out_dir / name
        path.write_text(text)
        paths.append(path)
    return paths
