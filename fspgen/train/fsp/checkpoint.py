"""The FSP checkpoint's format and its one upgrade step.

Version 2 holds one object per part of the run: ``run`` (the run loop's clock and counters), ``context``
(the best, the held-out judge's caches), ``search``, ``polish`` and ``audit``. Version 1 (a flat dict, before
the phases were objects) is read by ``upgrade`` into the same shape, so the trainers' restore code knows one
format only.
"""

from __future__ import annotations

from typing import Any

from ..objectives import FALL_COST_M

CHECKPOINT_VERSION = 2


def upgrade(state: dict[str, Any]) -> dict[str, Any]:
    """A checkpoint of any known version as a version-2 one."""
    version = state.get("version", 1)
    if version == CHECKPOINT_VERSION:
        return state
    if version != 1:
        raise ValueError(f"checkpoint version {version} is newer than this fspgen's {CHECKPOINT_VERSION}")
    return _from_v1(state)


def _best_from_v1(best: dict[str, Any] | None) -> dict[str, Any] | None:
    """The flat best-policy dict of version 1 as ``records.Best.state()``."""
    if best is None:
        return None
    held = None
    if "validation_score" in best:
        d, score = best["validation_distance"], best["validation_score"]
        falls = best.get("validation_falls")
        if falls is None:  # before the falls were kept: from the search's score
            falls = (d - score) / (d + FALL_COST_M) if d + FALL_COST_M > 0 else 0.0
        held = {"score": score, "ret": best["validation_return"], "distance": d, "falls": float(falls),
                "episodes": int(best.get("validation_episodes", 0))}
    return {"expressions": best["expressions"], "phases": best["phases"], "pattern": best["pattern"],
            "score": best["score"], "ret": best["return"], "distance": best["distance"],
            "iteration": best["iteration"], "held_out": held, "fit": best.get("fit")}


def _from_v1(s: dict[str, Any]) -> dict[str, Any]:
    best = s["best"]
    if "polish_runs" in s:
        runs = s["polish_runs"]
    elif s.get("polisher") is not None:  # before --polish-structures: one fitter, on the best's phases
        runs = [{"fitter": s["polisher"], "id": s["polish_id"], "phases": best["phases"], "pattern": best["pattern"],
                 "score": float("-inf"), "feedback": None}]
    else:
        runs = []
    audit = s.get("audit")
    audit_upgraded = audit is not None and "audit_seeds_used" not in s
    return {
        "format": "fspgen-fsp-checkpoint", "version": CHECKPOINT_VERSION, "config": s["config"], "phase": s["phase"],
        "run": s.get("run") or {"wall": s["wall"], "walked_at": s["walked_at"], "rows_written": s["rows_written"]},
        "context": {"best": _best_from_v1(best), "iteration": s["iteration"], "fits": s["fits"], "fit_env_steps": s["fit_env_steps"],
                    "confirmed": s.get("confirmed", 0), "validation_cache": s["validation_cache"],
                    "confirm_cache": s.get("confirm_cache", "[]")},
        "search": {k: s[k] for k in ("generator", "phase_logits", "optim", "torch_rng", "sample_rng", "cache",
                                     "validated_train_scores", "fitted")}
                  | {"contenders": s.get("contenders", []), "queue": s.get("queue", [])},
        "polish": {"runs": runs, "steps": s["polish_steps"], "moments": s.get("polish_moments"),
                   "finalists": s.get("finalists", [])},
        "audit": {"record": audit,
                  "seeds_used": int(audit["episodes"]) if audit_upgraded else int(s.get("audit_seeds_used", 0)),
                  "at_step": s["polish_steps"] if audit_upgraded else int(s.get("audited_at_step", -1))},
        "audit_upgraded": audit_upgraded, "extra": s["extra"],
    }
