"""``fspgen verify``: does the exported controller do what the trained policy did?

Open loop: observations recorded from real rollouts of the reference
(``Policy.act``, float64), several seeds, falls included, each replayed at its
own step counter and again near t = 2^32 - 1 (where a float clock would have
lost all precision). The max abs action error must stay within
``OPEN_LOOP_TOLERANCE``: float32 rounding is ~1e-6, a larger error means a
branch or a formula differs.

Closed loop: 1000 steps with the exported controller in the loop next to the
reference from the same seed. float32 and float64 trajectories separate (contacts
amplify 1e-7 differences; a falling gait is chaotic), so the check is on the
outcome, against the reference's own spread under 1e-6 action noise: see
``closed_loop``. The first step where observations differ by more than 1e-4 is
reported.
"""

from __future__ import annotations

import importlib.util
import json
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..export import export
from ..policy import Policy
from ..rollout import rollout
from .toolchain import HostController, build_shared

OPEN_LOOP_TOLERANCE = 1e-4
CLOSED_LOOP_TOLERANCE = 0.10
T_MAX = 2 ** 32 - 1
PREFIX = "fsp_policy"


def load_python_export(path: Path) -> Callable[[np.ndarray, int], np.ndarray]:
    spec = importlib.util.spec_from_file_location(f"fspgen_export_{abs(hash(str(path)))}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return lambda obs, t: np.asarray(module.step(t, [float(v) for v in obs]))


def build_controller(policy: Policy, lang: str, workdir: Path) -> Callable[[np.ndarray, int], np.ndarray]:
    """Export ``policy`` into ``workdir`` and load it as a callable (obs, t) -> action."""
    paths = export(policy, lang, workdir, PREFIX)
    if lang == "python":
        return load_python_export(paths[0])
    c_file = next(p for p in paths if p.suffix == ".c")
    return HostController(build_shared(c_file, workdir / f"lib{PREFIX}.so"), PREFIX, 2 * policy.legs)


def record(policy: Policy, seeds: int, steps: int = 1000) -> tuple[np.ndarray, np.ndarray]:
    """Observations and step counters from reference rollouts (falls included)."""
    env = policy.make_env()
    obs, ts = [], []
    for seed in range(seeds):
        ep = rollout(env, policy.act, seed=seed, steps=steps, record=True)
        obs.extend(ep.observations)
        ts.extend(range(len(ep.observations)))
    return np.array(obs), np.array(ts, dtype=np.int64)


def open_loop(policy: Policy, controller, obs: np.ndarray, ts: np.ndarray) -> dict:
    errors = []
    for o, t in zip(obs, ts):
        for tt in (int(t), T_MAX - int(t)):
            errors.append(np.max(np.abs(controller(o, tt) - policy.act(o, tt))))
    err = float(np.max(errors))
    return {"samples": len(errors), "max_abs_error": err, "pass": err <= OPEN_LOOP_TOLERANCE}


def closed_loop(policy: Policy, controller, seed: int = 0, steps: int = 1000, probes: int = 4) -> dict:
    """Export in the loop vs reference in the loop, judged against the reference's own sensitivity.

    A walker's contacts amplify any difference, so a float32 controller may end metres away from
    the float64 reference without a single wrong formula. The reference is therefore also run
    ``probes`` times with uniform action noise of 1e-6 (float32's rounding at 1); the export passes
    when its distance lies in that envelope widened by ``CLOSED_LOOP_TOLERANCE`` (1 m floor) and it
    falls only if some perturbed reference fell too.
    """
    env_ref, env_exp = policy.make_env(), policy.make_env()
    ref = rollout(env_ref, policy.act, seed=seed, steps=steps, record=True)
    exp = rollout(env_exp, controller, seed=seed, steps=steps, record=True)
    rng = np.random.default_rng(seed)

    def noisy(obs, t):
        act = policy.act(obs, t)
        return act + rng.uniform(-1e-6, 1e-6, size=act.shape)

    envelope = [ref] + [rollout(env_ref, noisy, seed=seed, steps=steps) for _ in range(probes)]
    lo, hi = min(e.distance for e in envelope), max(e.distance for e in envelope)
    first = next((k for k, (a, b) in enumerate(zip(ref.observations, exp.observations))
                  if np.max(np.abs(a - b)) > 1e-4), None)
    if first is None and ref.steps != exp.steps:
        first = min(ref.steps, exp.steps)
    slack = max(1.0, CLOSED_LOOP_TOLERANCE * abs(ref.distance))
    ok = lo - slack <= exp.distance <= hi + slack and (not exp.fell or any(e.fell for e in envelope))
    return {"ref_distance": ref.distance, "export_distance": exp.distance, "ref_return": ref.ret,
            "export_return": exp.ret, "ref_steps": ref.steps, "export_steps": exp.steps,
            "ref_envelope": [lo, hi], "first_divergence_step": first, "pass": bool(ok)}


def verify(policy: Policy, lang: str = "all", as_json: bool = False, seeds: int = 3,
           targets: tuple[str, ...] = ()) -> int:
    """Run every check; print a table (or JSON); exit status 0 only if all pass.

    ``targets`` adds the on-target check of ``fspgen mcu`` for each named microcontroller.
    """
    from .mcu import describe, project, run_project, target  # mcu builds on this module's recorder

    for name in targets:
        target(name)  # unknown names fail before any work
    langs = ["c", "python"] if lang == "all" else [lang]
    obs, ts = record(policy, seeds)
    report: dict = {"legs": policy.legs, "recorded_observations": len(obs), "checks": {}}
    with tempfile.TemporaryDirectory(prefix="fspgen-verify-") as tmp:
        for name in langs:
            controller = build_controller(policy, name, Path(tmp) / name)
            report["checks"][name] = {"open_loop": open_loop(policy, controller, obs, ts),
                                      "closed_loop": closed_loop(policy, controller)}
        for name in targets:
            folder = Path(tmp) / name
            project(policy, name, folder)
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
            elif check == "open_loop":
                detail = f"max |Δa| = {r['max_abs_error']:.2e} over {r['samples']} (tolerance {OPEN_LOOP_TOLERANCE:g})"
            else:
                lo, hi = r["ref_envelope"]
                detail = (f"distance ref {r['ref_distance']:.2f} m (noise envelope {lo:.2f}..{hi:.2f}) / "
                          f"export {r['export_distance']:.2f} m, "
                          f"return {r['ref_return']:.1f} / {r['export_return']:.1f}, "
                          f"first divergence (>1e-4) at step {r['first_divergence_step'] or 'none'}")
            lines.append(f"{name:16s} {check:12s} {'PASS' if r['pass'] else 'FAIL':6s}  {detail}")
    lines.append("all checks passed" if report["pass"] else "SOME CHECKS FAILED")
    return "\n".join(lines)
