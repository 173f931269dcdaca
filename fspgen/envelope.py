"""The part of a policy file both kinds share: the ``env`` object (which walker, which clock, which reward)
and the ``dimx`` object (Dim-X on or off, one phase per leg).

policy.json (``policy.py``) and NN policy files (``nn_policy.py``) are two formats with one envelope; the
envelope (``PolicyFile``: its reader, its writer, the env it names) and the format registry live here, so
that neither format module imports the other and a reader needs no list of them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .errors import FspgenError, shown
from . import spec
from .spec import ENV_ID, FILE_TORQUE_COST, MAX_PERIOD, TORQUE_COSTS, check_legs, period_from_omega

if TYPE_CHECKING:
    from .envs import MultiLegWalker


def read_env_fields(doc: dict) -> tuple[int, int, str]:
    """(legs, period, torque_cost) from a policy file's ``env`` object, each field checked."""
    env = doc.get("env")
    if not isinstance(env, dict):
        raise FspgenError("env: must be an object")
    if env.get("id", ENV_ID) != ENV_ID:
        raise FspgenError(f"env.id: unknown environment {shown(env.get('id'))}, expected {ENV_ID!r}")
    try:
        legs = check_legs(env.get("legs"))
    except FspgenError as err:
        raise FspgenError(f"env.legs: {err}") from None
    if "omega" not in env and "period" not in env:
        raise FspgenError("env.omega: required field is missing")
    try:
        period = period_from_omega(env["omega"]) if "omega" in env else None
    except FspgenError as err:
        raise FspgenError(f"env.omega: {err}") from None
    if "period" in env:
        p = env["period"]
        if isinstance(p, bool) or not isinstance(p, int) or not 2 <= p <= MAX_PERIOD:
            raise FspgenError(f"env.period: must be a whole number of steps from 2 to {MAX_PERIOD}, got {shown(p)}")
        if period is not None and p != period:
            raise FspgenError(f"env.period: {p} disagrees with env.omega (2*pi/omega = {2 * math.pi / env['omega']:g})")
        period = p
    torque_cost = env.get("torque_cost", FILE_TORQUE_COST)
    if torque_cost not in TORQUE_COSTS:
        raise FspgenError(f"env.torque_cost: must be one of {TORQUE_COSTS}, got {shown(torque_cost)}")
    return legs, period, torque_cost


MAX_PHASE = 1000.0
"""The largest phase magnitude in radians: a larger one swamps the clock's angle in floating point."""


def check_phases(phases: Any, legs: int) -> list[float]:
    """One phase per leg, each a finite real number within ``MAX_PHASE``; the rule of both policy kinds."""
    if not isinstance(phases, (list, tuple, np.ndarray)) or isinstance(phases, str):
        raise FspgenError(f"dimx.phases: must be a list of {legs} numbers (radians), one per leg")
    values = list(phases)
    if not all(isinstance(p, (int, float, np.floating, np.integer)) and not isinstance(p, bool) for p in values):
        raise FspgenError("dimx.phases: every phase must be a number (radians)")
    if len(values) != legs:
        raise FspgenError(f"dimx.phases: {len(values)} phases for {legs} legs, need one per leg")
    out = [float(p) for p in values]
    if not all(math.isfinite(p) for p in out):
        raise FspgenError("dimx.phases: every phase must be a finite number")
    if any(abs(p) > MAX_PHASE for p in out):
        raise FspgenError(f"dimx.phases: every phase must lie within ±{MAX_PHASE:g} rad (reduce it modulo 2*pi): a "
                          "larger one swamps the clock's angle in floating point")
    return out


def read_dimx(doc: dict, legs: int) -> tuple[bool, list[float] | None]:
    """(enabled, phases) from a policy file's ``dimx`` object, every field checked, none unknown."""
    dimx = doc.get("dimx")
    if not isinstance(dimx, dict) or not isinstance(dimx.get("enabled"), bool):
        raise FspgenError("dimx.enabled: must be true or false")
    unknown = set(dimx) - {"enabled", "phases"}
    if unknown:
        raise FspgenError(f"dimx.{sorted(unknown)[0]}: unknown field")
    if not dimx["enabled"]:
        if dimx.get("phases") not in (None, []):
            raise FspgenError("dimx.phases: a policy without Dim-X has no phases")
        return False, None
    return True, check_phases(dimx.get("phases"), legs)


class PolicyFile(spec.PolicyShape):
    """What both policy kinds are as files: the env and dimx blocks, the walker they name, and a whole-or-nothing
    save. A kind adds its ``FORMAT``, its body (``body``) and ``from_dict``, and registers itself (``register``)."""

    FORMAT: ClassVar[str]
    JSON_INDENT: ClassVar[int | None] = 2
    torque_cost: str
    phases: Any

    def envelope(self) -> dict[str, Any]:
        return {"env": {"id": ENV_ID, "legs": self.legs, "omega": self.omega, "period": self.period,
                        "torque_cost": self.torque_cost},
                "dimx": {"enabled": self.dimx, "phases": list(self.phases) if self.dimx else []}}

    def make_env(self, **kwargs) -> "MultiLegWalker":
        from .envs import MultiLegWalker

        return MultiLegWalker(legs=self.legs, period=self.period, torque_cost=self.torque_cost, **kwargs)

    def save(self, path: str | Path) -> None:
        from .writing import replace_atomically

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        replace_atomically(path, json.dumps(self.to_dict(), indent=self.JSON_INDENT) + "\n")

    def to_dict(self) -> dict[str, Any]:  # pragma: no cover - each kind's
        raise NotImplementedError


FORMATS: dict[str, type] = {}
"""``format`` field -> the policy kind that reads it (filled by ``register``)."""


def register(cls: type) -> type:
    """A class decorator: files whose ``format`` is ``cls.FORMAT`` are read by ``cls.from_dict``."""
    FORMATS[cls.FORMAT] = cls
    return cls


def policy_from_dict(doc: Any):
    """The policy of a parsed policy file, of whichever registered kind its ``format`` names."""
    if not isinstance(doc, dict):
        raise FspgenError("policy: top level must be a JSON object")
    kind = format_kind(doc)
    if kind is None:
        raise FspgenError(f"format: expected one of {sorted(FORMATS)!r}, got {shown(doc.get('format'))}")
    return kind.from_dict(doc)


def format_kind(doc: dict) -> type | None:
    """The registered kind a parsed file's ``format`` names; None for anything else (a file's ``format`` may be
    a list or an object, which no dictionary lookup takes)."""
    fmt = doc.get("format")
    return FORMATS.get(fmt) if isinstance(fmt, str) else None
