"""A cell's result: the record every table, figure and results.csv row reads, checked before they read it.

A result.json is a file like any other: a folder restored from docs/, copied between machines or edited by hand.
So a result read from one is held to the types the report relies on (a distance that is text, or a method that is
a list, is refused naming the field, instead of breaking a table or a sort), and the fields a new result takes from
a policy's free-form meta (its iteration count, its timing) are a number or nothing.
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import FspgenError, shown
from ..reading import table_text
from ..spec import check_legs
from ..train import registry

NUMBERS = ("wall_s", "iterations", "time_to_walk_s", "walked_at_env_steps", "s_per_iteration", "env_steps",
           "ns_per_step_c", "train_and_eval_s", "steps", "return_mean", "return_std",
           "effort_mean", "saturated", "weights")
"""Fields that are a finite number or null (a cell that did not record one shows "—")."""
TEXTS = ("budget", "command", "machine", "cut", "s_per_iteration_note")
"""Fields that are text or null; a table shows them through ``reading.table_text``."""
TEXT_CHARS = 2000
"""The longest text field kept (a command with every flag is a few hundred characters)."""


def number_or_none(value: Any) -> float | int | None:
    """A value from a policy's meta as a result keeps it: a finite number, else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return None
    return value


def check_result(result: Any) -> dict:
    """``result`` if it is a cell's result the report can read (its optional fields filled in with null, its text
    as a table shows it); FspgenError naming the first field that is not."""
    if not isinstance(result, dict):
        raise FspgenError("not a result object")
    if not isinstance(result.get("method"), str) or result["method"] not in registry.methods():
        raise FspgenError(f"method: {shown(result.get('method'))} is no method of this version")
    try:
        check_legs(result.get("legs"))
    except FspgenError as err:
        raise FspgenError(f"legs: {err}") from None
    _count(result, "seed")
    episodes = _count(result, "episodes", least=1)
    if _count(result, "falls") > episodes:
        raise FspgenError(f"falls: {result['falls']} in {episodes} episodes")
    for key in ("distance_mean", "distance_std"):
        if number_or_none(result.get(key)) is None:
            raise FspgenError(f"{key}: must be a number, got {shown(result.get(key))}")
    for key in NUMBERS:
        if result.get(key) is not None and number_or_none(result[key]) is None:
            raise FspgenError(f"{key}: must be a number or null, got {shown(result[key])}")
    for key in TEXTS:
        value = result.get(key)
        if value is not None and (not isinstance(value, str) or len(value) > TEXT_CHARS):
            raise FspgenError(f"{key}: must be text of at most {TEXT_CHARS} characters or null, got {shown(value)}")
    tokens = result.get("tokens")
    if tokens is not None and not (isinstance(tokens, list) and tokens and all(_is_count(t) for t in tokens)):
        raise FspgenError(f"tokens: must be a list of counts or null, got {shown(tokens)}")
    overrides = result.get("overrides", {})
    if not isinstance(overrides, dict) or not all(isinstance(v, str) for v in overrides.values()):
        raise FspgenError(f"overrides: must map fields to text, got {shown(overrides)}")
    missing = {key: None for key in (*NUMBERS, *TEXTS) if key not in result}  # every reader may index them
    return result | missing | {key: table_text(result[key], TEXT_CHARS) for key in TEXTS if result.get(key)}


def _is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _count(result: dict, key: str, least: int = 0) -> int:
    value = result.get(key)
    if not _is_count(value) or value < least:
        raise FspgenError(f"{key}: must be a whole number of at least {least}, got {shown(value)}")
    return value
