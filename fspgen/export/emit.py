"""The language-neutral half of an export: lowered program -> template context -> files.

Everything here is the same for every target: the per-step / per-leg split of the lowered
program, the protected-operator helpers rendered from ``symbolic.tokens``, the baked phase
tables and the sizes and rules of ``spec``. The target (``export/targets/<name>/``) supplies
its spelling through ``ExportTarget`` hooks and its templates.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import jinja2
import sympy as sp

from .. import __version__, spec
from ..errors import FspgenError
from ..policy import Policy
from ..symbolic.tokens import OPERATORS
from .lowering import Lowered, lower, phase_table
from .printer import ExprPrinter
from .target import ExportTarget, Layout


_SAFE = re.compile(r"[^A-Za-z0-9._+-]")


def comment_text(text: str, limit: int = 80) -> str:
    """Text from the input (a file name) made safe for any comment or docstring of any target:
    letters, digits and ``._+-`` kept, everything else (quotes, ``*/``, backslashes, newlines,
    non-ASCII) replaced by ``_``, cut to ``limit`` characters. Nothing from a file reaches
    generated code any other way."""
    return _SAFE.sub("_", text)[:limit]


def template_environment(folder: Path) -> jinja2.Environment:
    """A jinja2 environment over one templates folder: strict (a missing variable is an error), byte-stable."""
    return jinja2.Environment(loader=jinja2.FileSystemLoader(str(folder)), undefined=jinja2.StrictUndefined,
                              keep_trailing_newline=True, trim_blocks=False, lstrip_blocks=False)


def table_rows(items: list[str], per_row: int = 6) -> list[str]:
    """Items of a generated array initialiser, ``per_row`` to a line, each line ending in a comma."""
    return [", ".join(items[k:k + per_row]) + "," for k in range(0, len(items), per_row)]


def _helpers(target: ExportTarget, prefix: str) -> list[dict[str, str]]:
    out = []
    for name, op in OPERATORS.items():
        if not op.protected:
            continue
        args = ["a", "b"][: op.arity]
        out.append({"name": target.helper_name(prefix, name),
                    "params": ", ".join(target.param(a) for a in args),
                    "body": target.syntax.render_op(name, args)})
    return out


def _file_context(policy: Policy, target: ExportTarget, prefix: str, source: str, low: Lowered) -> dict:
    """The template variables that describe the controller as a whole: names, sizes, provenance, equations."""
    number = target.syntax.number
    return {
        "prefix": prefix, "PREFIX": prefix.upper(), "version": __version__, "source": comment_text(Path(source).name),
        "digest": low.digest, "legs": policy.legs, "obs_dim": policy.obs_dim, "act_dim": policy.act_dim,
        "joints_per_leg": spec.JOINTS_PER_LEG, "period": policy.period, "omega": number(policy.omega),
        "theta": target.theta(prefix), "action_low": number(spec.ACTION_LOW), "action_high": number(spec.ACTION_HIGH),
        "dimx": policy.dimx, "clock_used": spec.CLOCK in low.inputs,
        "side_used": policy.dimx and spec.SIDE in low.inputs,
        "raw_equations": low.raw_equations, "simplified_equations": low.simplified_equations,
        "tokens_before": low.tokens_before, "tokens_after": low.tokens_after,
        "notes": [f"a{', a'.join(map(str, low.by_terms))}: simplified one additive term at a time (the whole is "
                  "past the rewrite's size bound, fspgen/symbolic/sympy_bridge.py)"] if low.by_terms else []
                 + ([] if low.rewritten else ["folded (factor_terms, expand) but not simplified: the policy is past "
                                              "the rewrite's size bound, SIMPLIFY_POLICY_OPS in fspgen/symbolic/sympy_bridge.py"]),
        "helpers": _helpers(target, prefix),
    }


def context(policy: Policy, target: ExportTarget, prefix: str, source: str, low: Lowered) -> dict:
    """Every template variable of ``target``'s files for ``policy``."""
    number = target.syntax.number
    names: dict[sp.Symbol, str] = {}
    printer = ExprPrinter(target.syntax, lambda s: names[s], lambda op: target.helper_name(prefix, op))
    clock_shared, leg_clock = target.leg_clock(prefix)

    hoisted = bool(low.phase)
    shared_lines, phase_lines, local_lines = [], [], []
    if policy.dimx and spec.CLOCK in low.inputs:
        shared_lines.extend(clock_shared)
    # --math simd reads every per-leg input (observation fields, per-phase values) from a column filled by a
    # loop of its own before the leg loop: column_reads maps a leg-loop line to its column form ("" drops it)
    leg_columns: list[dict[str, str]] = []
    column_reads: dict[str, str] = {}
    distinct, looked_up = phase_table(low) if hoisted else ([], [])
    if looked_up:
        phase_index = f"{prefix.upper()}_ROM_BYTE(&{prefix.upper()}_PHASE_INDEX[leg])"
        local_lines.append(f"const uint32_t leg_phase = {phase_index};")
        column_reads[local_lines[-1]] = ""
    for k, sym in enumerate(looked_up):
        local_lines.append(target.decl(sym.name, target.phase_load(prefix, k)))
        leg_columns.append({"name": f"col_{sym.name}",
                            "read": target.phase_load(prefix, k).replace("[leg_phase]", f"[{phase_index}]")})
        column_reads[local_lines[-1]] = target.decl(sym.name, f"col_{sym.name}[leg]")
    for i in low.inputs:
        names[sp.Symbol(f"s{i}", real=True)] = f"s{i}"
        per_leg = policy.dimx and i in spec.LEG_LOCAL_INPUTS
        if hoisted and i in spec.PHASE_INPUTS:
            phase_read = target.leg_clock(prefix, "phase")[1] if i == spec.CLOCK else target.leg_side(prefix, "phase")
            phase_lines.append(target.decl(f"s{i}", phase_read))
            continue
        read = target.input_expr(policy, i, prefix, leg_clock)
        line = target.decl(f"s{i}", read)
        (local_lines if per_leg else shared_lines).append(line)
        if per_leg and i != spec.CLOCK:
            leg_columns.append({"name": f"col_s{i}", "read": read})
            column_reads[line] = target.decl(f"s{i}", f"col_s{i}[leg]")
    for bucket, lines in ((low.shared, shared_lines), (low.phase, phase_lines), (low.local, local_lines)):
        for sym, expr in bucket:
            names[sym] = sym.name
            lines.append(target.decl(sym.name, printer(expr)))
    phase_stores = [f"phase_values[phase][{k}] = {sym.name};" for k, sym in enumerate(looked_up)]

    phases = list(policy.phases) if policy.dimx else []
    table = distinct if hoisted else phases
    return _file_context(policy, target, prefix, source, low) | {
        "phase_rows": table_rows([number(p) for p in phases]),
        "phase_cos_rows": table_rows([number(spec.leg_side(p)) for p in table]),  # the side input, and the clock's
        "phase_sin_rows": table_rows([number(math.sin(p)) for p in table]),
        "hoisted": hoisted, "n_phases": len(table), "n_phase_values": max(1, len(looked_up)),
        "phase_index_rows": table_rows([f"{distinct.index(p)}u" for p in phases], per_row=16) if hoisted else [],
        "phase_lines": phase_lines, "phase_stores": phase_stores, "shared_lines": shared_lines, "local_lines": local_lines,
        "leg_columns": leg_columns, "column_local_lines": [column_reads.get(line, line) for line in local_lines
                                                      if column_reads.get(line, line)],
        "outputs": [printer(e) for e in low.outputs], **target.extra_context(policy, prefix),
    }


def simd_stack_bytes(policy: Policy, target: ExportTarget, lowered: Lowered) -> int:
    """Bytes of the per-leg arrays the --math simd step keeps on the stack (``templates/simd_step.c.j2``): a column
    per per-leg input and per-phase value, one array per joint, the range flags; none for a global policy."""
    if not policy.dimx:
        return 0
    columns = context(policy, target, "fsp_policy", "", target.prepare(lowered))["leg_columns"]
    return 4 * policy.legs * (len(columns) + spec.JOINTS_PER_LEG + 1)


def math_context(target: ExportTarget, math: str, ctx: dict) -> dict:
    """Template variables of the math library choice (``--math``); the fast tables only for what the code calls."""
    if math not in target.maths:
        raise FspgenError(f"--math {math}: the {target.name} export offers {', '.join(target.maths)}")
    if math == "simd":
        from . import simdmath

        # the leg loop raises a per-leg flag, kept in a column and OR-ed after the loop: a flag carried from
        # leg to leg is a reduction, which gcc 12 does not vectorise beside some selects
        flag = f"{ctx['prefix']}_far"
        leg_flag = "leg_far" if ctx["dimx"] else flag
        lines = {key: [simdmath.flagged(line, leg_flag if key in ("column_local_lines", "outputs") else flag)
                       for line in ctx[key]]
                 for key in ("shared_lines", "phase_lines", "column_local_lines", "outputs")}
        return {"math": math, **simdmath.context(), "simd_flag": flag,
                "simd_fallback": any(a != b for key in lines for a, b in zip(lines[key], ctx[key])),
                **{f"simd_{key}": value for key, value in lines.items()}}
    if math != "fast":
        return {"math": math}
    from . import fastmath

    if spec.ACTION_LOW != -spec.ACTION_HIGH:
        raise FspgenError("--math fast clips on the bits and needs a symmetric action range")
    code = "\n".join([*ctx["shared_lines"], *ctx["phase_lines"], *ctx["local_lines"], *ctx["outputs"]])
    used = fastmath.used_functions(code)
    for h in ctx["helpers"]:  # a protected helper the code calls brings the functions it calls
        if re.search(rf"\b{h['name']}\(", code):
            used |= fastmath.used_functions(h["body"])
    return {"math": math, **fastmath.context(used), "one_bits": f"0x{fastmath.f32_bits(spec.ACTION_HIGH):08X}u"}


def render_files(policy: Policy, target: ExportTarget, prefix: str, source: str,
                 lowered: Lowered | None = None, layout: str = "plain", math: str = "libm") -> dict[str, str]:
    """File name -> text of ``target``'s export of ``policy`` (deterministic for a given policy)."""
    packaging = target.layout(layout)
    target.check_prefix(prefix)
    low = target.prepare(lowered or lower(policy))
    note = target.check(low)
    ctx = context(policy, target, prefix, source, low)
    ctx |= math_context(target, math, ctx)
    if note:
        ctx["notes"].append(note)
    env = template_environment(target.template_dir)
    files = {prefix + suffix: env.get_template(tpl).render(**ctx) for tpl, suffix in target.files}
    return packaged(packaging, files, env, ctx)


def packaged(layout: Layout, files: dict[str, str], env: jinja2.Environment, ctx: dict) -> dict[str, str]:
    """The controller files moved into the layout's source folder, and the layout's own files beside them."""
    return ({layout.place(name): text for name, text in files.items()}
            | {name: env.get_template(tpl).render(**ctx) for tpl, name in layout.extra})
