"""The part of a policy file both kinds share: the ``env`` object (which walker, which clock, which reward).

policy.json (``policy.py``) and NN policy files (``nn_policy.py``) are two formats with one envelope; the
envelope's reader lives here so that neither format module imports the other.
"""

from __future__ import annotations

import math

from .errors import FspgenError
from .spec import ENV_ID, FILE_TORQUE_COST, MAX_PERIOD, TORQUE_COSTS, check_legs, period_from_omega


def read_env_fields(doc: dict) -> tuple[int, int, str]:
    """(legs, period, torque_cost) from a policy file's ``env`` object, each field checked."""
    env = doc.get("env")
    if not isinstance(env, dict):
        raise FspgenError("env: must be an object")
    if env.get("id", ENV_ID) != ENV_ID:
        raise FspgenError(f"env.id: unknown environment {env.get('id')!r}, expected {ENV_ID!r}")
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
            raise FspgenError(f"env.period: must be a whole number of steps from 2 to {MAX_PERIOD}, got {p!r}")
        if period is not None and p != period:
            raise FspgenError(f"env.period: {p} disagrees with env.omega (2*pi/omega = {2 * math.pi / env['omega']:g})")
        period = p
    torque_cost = env.get("torque_cost", FILE_TORQUE_COST)
    if torque_cost not in TORQUE_COSTS:
        raise FspgenError(f"env.torque_cost: must be one of {TORQUE_COSTS}, got {torque_cost!r}")
    return legs, period, torque_cost
