"""``fspgen verify``: does the exported controller do what the trained policy did?

Open loop: observations recorded from real rollouts of the reference
(``Policy.act``, float64), several seeds, falls included, each replayed at its
own step counter and again near t = 2^32 - 1 (where a float clock would have
lost all precision). The max abs action error must stay within
``OPEN_LOOP_TOLERANCE``: float32 rounding is ~1e-6, a larger error means a
branch or a formula differs.

Closed loop: a whole episode with the exported controller in the loop next to the
reference from the same seed. It must give the reference's action in every state
of its own trajectory; the distances, the reference's spread under 1e-6 action
noise and the first step where observations differ by more than 1e-4 are reported
(float32 and float64 trajectories separate: contacts amplify 1e-7 differences and a
falling gait is chaotic, see ``closed_loop``).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..export import targets
from ..export.lowering import lower
from ..errors import FspgenError
from ..policy import Policy
from ..rollout import rollout
from ..spec import MAX_EPISODE_STEPS
from .mcu.project import describe, project, run_project
from .mcu.targets import target
from .recording import OPEN_LOOP_TOLERANCE, T_MAX, build_controller, record

CLOSED_LOOP_TOLERANCE = 0.10


def open_loop(policy: Policy, controller, obs: np.ndarray, ts: np.ndarray) -> dict:
    errors = []
    for o, t in zip(obs, ts):
        for tt in (int(t), T_MAX - int(t)):
            errors.append(np.max(np.abs(controller(o, tt) - policy.act(o, tt))))
    err = float(np.max(errors))
    return {"samples": len(errors), "max_abs_error": err, "pass": err <= OPEN_LOOP_TOLERANCE}


def closed_loop(policy: Policy, controller, seed: int = 0, steps: int = MAX_EPISODE_STEPS, probes: int = 4) -> dict:
    """The export in the loop: right actions in every state it visits, and how far it walks.

    Pass/fail is on correctness: along the export's own closed-loop trajectory, its action at
    every step must match the reference's action for that same observation and t (within
    ``OPEN_LOOP_TOLERANCE``), so states the reference never visits are checked too.
    The outcome is reported, not judged: a walker's contacts amplify float32-vs-float64
    differences of 1e-7 into metres (a falling gait is chaotic), so the reference is also run
    ``probes`` times under 1e-6 uniform action noise, and the report says whether the export's
    distance lies in that envelope (widened by ``CLOSED_LOOP_TOLERANCE``, 1 m floor).
    """
    env_ref, env_exp = policy.make_env(), policy.make_env()
    ref = rollout(env_ref, policy.act, seed=seed, steps=steps, record=True)
    exp = rollout(env_exp, controller, seed=seed, steps=steps, record=True)
    along = max(float(np.max(np.abs(a - policy.act(o, t))))
                for t, (o, a) in enumerate(zip(exp.observations, exp.actions)))
    rng = np.random.default_rng(seed)

    def noisy(obs, t):
        act = policy.act(obs, t)
        return act + rng.uniform(-1e-6, 1e-6, size=act.shape)

    envelope = [ref] + [rollout(env_ref, noisy, seed=seed, steps=steps) for _ in range(probes)]
    lo, hi = min(e.distance for e in envelope), max(e.distance for e in envelope)
    slack = max(1.0, CLOSED_LOOP_TOLERANCE * abs(ref.distance))
    first = next((k for k, (a, b) in enumerate(zip(ref.observations, exp.observations))
                  if np.max(np.abs(a - b)) > 1e-4), None)
    if first is None and ref.steps != exp.steps:
        first = min(ref.steps, exp.steps)
    return {"ref_distance": ref.distance, "export_distance": exp.distance, "ref_return": ref.ret,
            "export_return": exp.ret, "ref_steps": ref.steps, "export_steps": exp.steps,
            "max_abs_error_along_trajectory": along, "ref_envelope": [lo, hi], "envelope_slack": slack,
            "in_envelope": bool(lo - slack <= exp.distance <= hi + slack),
            "first_divergence_step": first, "pass": along <= OPEN_LOOP_TOLERANCE}


from ..spec import EVAL_SEED  # distribution episodes use the evaluation seeds of ``fspgen eval``


def _summary(distances: list[float], falls: int) -> dict:
    d = np.array(distances)
    half = 1.96 * d.std(ddof=1) / np.sqrt(len(d)) if len(d) > 1 else float("inf")
    return {"mean": float(d.mean()), "std": float(d.std()), "falls": falls, "ci95": [float(d.mean() - half),
                                                                                    float(d.mean() + half)]}


def distribution(policy: Policy, controller, episodes: int, steps: int = MAX_EPISODE_STEPS) -> dict:
    """The export and the reference each walk ``episodes`` episodes on the same seeds.

    Pass/fail is on correctness, as in ``closed_loop``: along every episode of the export, its action
    must be the reference's for the same observation and t. The outcome is reported: both distance
    distributions, and whether the export's mean lies in the reference's 95 % confidence interval
    (a chaotic walker makes single trajectories differ; the averages should not).
    """
    env_ref, env_exp = policy.make_env(), policy.make_env()
    ref_d, exp_d, ref_f, exp_f, along = [], [], 0, 0, 0.0
    for k in range(episodes):
        ref = rollout(env_ref, policy.act, seed=EVAL_SEED + k, steps=steps)
        exp = rollout(env_exp, controller, seed=EVAL_SEED + k, steps=steps, record=True)
        along = max(along, max(float(np.max(np.abs(a - policy.act(o, t))))
                               for t, (o, a) in enumerate(zip(exp.observations, exp.actions))))
        ref_d.append(ref.distance)
        exp_d.append(exp.distance)
        ref_f += ref.fell
        exp_f += exp.fell
    r, e = _summary(ref_d, ref_f), _summary(exp_d, exp_f)
    return {"episodes": episodes, "reference": r, "export": e, "max_abs_error_along_trajectories": along,
            "export_mean_in_reference_ci95": bool(r["ci95"][0] <= e["mean"] <= r["ci95"][1]),
            "pass": along <= OPEN_LOOP_TOLERANCE}


def verify(policy: Policy, lang: str = "all", as_json: bool = False, seeds: int = 3,
           mcu_targets: tuple[str, ...] = (), episodes: int = 0, math: str = "libm") -> int:
    """Run every check; print a table (or JSON); exit status 0 only if all pass.

    ``mcu_targets`` adds the on-target check of ``fspgen mcu`` for each named microcontroller;
    ``episodes`` > 0 adds the closed-loop ``distribution`` check over that many episodes; ``math``
    is the C export's math library (a language without that choice is checked with its own, and
    the rows of a ``fast`` export are named ``<lang>+fast``).
    """
    for name in mcu_targets:
        target(name)  # unknown names fail before any work
    langs = list(targets.names()) if lang == "all" else [targets.get(lang).name]
    if lang != "all" and math not in targets.get(lang).maths:
        raise FspgenError(f"--math {math}: the {lang} export offers {', '.join(targets.get(lang).maths)}")
    obs, ts = record(policy, seeds)
    low = lower(policy) if hasattr(policy, "program") else None  # symbolic: simplified once for every backend
    report: dict = {"legs": policy.legs, "recorded_observations": len(obs), "checks": {}}
    with tempfile.TemporaryDirectory(prefix="fspgen-verify-") as tmp:
        for name in langs:
            lib = math if math in targets.get(name).maths else "libm"
            row = name if lib == "libm" else f"{name}+{lib}"
            controller = build_controller(policy, name, Path(tmp) / name, low, math=lib)
            report["checks"][row] = {"open_loop": open_loop(policy, controller, obs, ts),
                                     "closed_loop": closed_loop(policy, controller)}
            if episodes:
                report["checks"][row]["distribution"] = distribution(policy, controller, episodes)
        for name in mcu_targets:
            folder = Path(tmp) / name
            project(policy, name, folder, lowered=low, recording=(obs, ts), math=math)
            result = run_project(folder, name)
            result["details"] = describe(result)
            report["checks"][f"mcu:{name}"] = {"on_target": result}
    ok = all(c["pass"] for checks in report["checks"].values() for c in checks.values())
    report["pass"] = ok
    if as_json:
        print(json.dumps(report, indent=2))
    else:
        print(_table(report))
    sys.stdout.flush()
    return 0 if ok else 1


def _table(report: dict) -> str:
    lines = [f"verify: {report['legs']} legs, {report['recorded_observations']} recorded observations",
             f"{'backend':16s} {'check':12s} {'result':6s}  details"]
    for name, checks in report["checks"].items():
        for check, r in checks.items():
            if check == "on_target":
                detail = r["details"]
            elif check == "distribution":
                ref, exp = r["reference"], r["export"]
                inside = "inside" if r["export_mean_in_reference_ci95"] else "OUTSIDE"
                detail = (f"{r['episodes']} episodes: reference {ref['mean']:.2f} ± {ref['std']:.2f} m "
                          f"({ref['falls']} falls), export {exp['mean']:.2f} ± {exp['std']:.2f} m ({exp['falls']} "
                          f"falls), export mean {inside} the reference's 95% CI "
                          f"{ref['ci95'][0]:.2f}..{ref['ci95'][1]:.2f} m; max |Δa| along its episodes "
                          f"{r['max_abs_error_along_trajectories']:.2e}")
            elif check == "open_loop":
                detail = f"max |Δa| = {r['max_abs_error']:.2e} over {r['samples']} (tolerance {OPEN_LOOP_TOLERANCE:g})"
            else:
                lo, hi = r["ref_envelope"]
                inside = "inside" if r["in_envelope"] else "OUTSIDE"
                detail = (f"max |Δa| along its own trajectory {r['max_abs_error_along_trajectory']:.2e}; "
                          f"distance ref {r['ref_distance']:.2f} m, export {r['export_distance']:.2f} m "
                          f"({inside} the reference's 1e-6-noise envelope {lo:.2f}..{hi:.2f} m "
                          f"± {r['envelope_slack']:.2f} m), "
                          f"return {r['ref_return']:.1f} / {r['export_return']:.1f}, "
                          f"first divergence (>1e-4) at step {r['first_divergence_step'] or 'none'}")
            lines.append(f"{name:16s} {check:12s} {'PASS' if r['pass'] else 'FAIL':6s}  {detail}")
    lines.append("all checks passed" if report["pass"] else "SOME CHECKS FAILED")
    return "\n".join(lines)
