"""Exporting neural-network policies: the same targets, their ``nn_policy`` templates.

A symbolic policy is lowered and printed expression by expression; an MLP is data, so its export
is its weight tables (float32, each written so that it reads back to the same float32) and a loop
per layer. The layouts, the clock rule, the finish rule and the file names are those of the
symbolic export; ``verify`` and ``bench`` treat both kinds the same way.
"""

from __future__ import annotations

import math
from pathlib import Path

from .. import __version__, spec
from ..errors import FspgenError
from ..nn_policy import NNPolicy
from .emit import comment_text, packaged, table_rows, template_environment
from .target import ExportTarget

NN_TEMPLATES = {"c": (("policy.h.j2", ".h"), ("nn_policy.c.j2", ".c")), "python": (("nn_policy.py.j2", ".py"),)}


def activation_buffers(policy: NNPolicy) -> list[str]:
    """The forward pass's ping-pong activation buffers: the first layer reads the input row, the last writes the
    output row, the hidden ones alternate ``a``/``b``; one hidden layer needs ``a`` alone, none needs none
    (a buffer declared and never used fails ``-Werror``)."""
    return ["a", "b"][: min(2, len(policy.weights) - 1)]


def stack_bytes(policy: NNPolicy) -> int:
    """RAM the C step keeps on the stack: its input and output rows and the activation buffers."""
    width = max(w.shape[0] for w in policy.weights)
    return 4 * (policy.input_dim + policy.output_dim + width * len(activation_buffers(policy)))


def context(policy: NNPolicy, target: ExportTarget, prefix: str, source: str) -> dict:
    number = target.syntax.number
    layers = []
    for k, (w, b) in enumerate(zip(policy.weights, policy.biases)):
        last = k == len(policy.weights) - 1
        layers.append({"in": w.shape[1], "out": w.shape[0],
                       "weight_rows": table_rows([number(v) for v in w.ravel()], per_row=8),
                       "bias_rows": table_rows([number(v) for v in b], per_row=8),
                       "src": "x" if k == 0 else ("a" if k % 2 else "b"),
                       "dst": "out" if last else ("a" if k % 2 == 0 else "b")})
    phases = list(policy.phases) if policy.dimx else []
    return {
        "prefix": prefix, "PREFIX": prefix.upper(), "version": __version__, "source": comment_text(Path(source).name),
        "digest": policy.digest(), "legs": policy.legs, "obs_dim": policy.obs_dim, "act_dim": policy.act_dim,
        "period": policy.period, "omega": number(policy.omega), "theta": target.theta(prefix), "dimx": policy.dimx,
        "action_low": number(spec.ACTION_LOW), "action_high": number(spec.ACTION_HIGH),
        "sizes": [policy.input_dim] + [w.shape[0] for w in policy.weights], "parameters": policy.parameters,
        "weight_bytes": 4 * policy.parameters, "max_width": max(w.shape[0] for w in policy.weights),
        "buffers": activation_buffers(policy),
        "layers": layers, "input_dim": policy.input_dim, "output_dim": policy.output_dim,
        "phase_rows": table_rows([number(p) for p in phases]),
        "phase_cos_rows": table_rows([number(math.cos(p)) for p in phases]),
        "phase_sin_rows": table_rows([number(math.sin(p)) for p in phases]),
        "hull_start": spec.HULL_START, "hull_dim": spec.HULL_DIM, "legs_start": spec.LEGS_START,
        "leg_dim": spec.LEG_DIM, "lidar_start": spec.lidar_start(policy.legs), "lidar_dim": spec.LIDAR_DIM,
        "leg_obs_hull": spec.LEG_OBS_HULL, "leg_obs_leg": spec.LEG_OBS_LEG, "leg_obs_lidar": spec.LEG_OBS_LIDAR,
    }


def render_nn(policy: NNPolicy, target: ExportTarget, prefix: str, source: str, layout: str) -> dict[str, str]:
    files = NN_TEMPLATES.get(target.name)
    if files is None:
        raise FspgenError(f"the {target.name} target cannot export neural-network policies")
    packaging = target.layout(layout)
    target.check_prefix(prefix)
    ctx = context(policy, target, prefix, source)
    if target.name == "c":  # float32: the same fidelity check as the symbolic C export
        from .fidelity import check_network_float32

        note = check_network_float32(policy)
        ctx["notes"] = [] if note is None else [note]  # our own words and numbers, like the symbolic notes
    env = template_environment(target.template_dir)
    out = {prefix + suffix: env.get_template(tpl).render(**ctx) for tpl, suffix in files}
    return packaged(packaging, out, env, ctx | target.extra_context(policy, prefix))
