"""Reading input files as hostile: bounded, strict, one-line refusals.

Every file fspgen reads from a user (policy.json, a checkpoint's JSON, a torch checkpoint) goes through here:

* only regular files (a FIFO or ``/dev/zero`` would never end), at most ``limit`` bytes;
* strict UTF-8 (a UTF-16 or Latin-1 file is refused, not guessed);
* JSON with duplicate keys refused (``{"legs": 2, "legs": 128}`` has no meaning), numbers
  bounded in length before conversion (a 5,000-digit integer is refused, not converted),
  ``NaN``/``Infinity`` refused, nesting bounded (``MAX_JSON_DEPTH``).
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

from .errors import FspgenError

MAX_POLICY_BYTES = 4 << 20
"""A policy.json is a few KB; a 128-leg global linear law is ~0.5 MB."""
MAX_JSON_DEPTH = 64
MAX_NUMBER_CHARS = 40


def read_bounded(path: str | Path, limit: int = MAX_POLICY_BYTES, what: str = "file") -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes, or a FspgenError naming the reason."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise FspgenError(f"{path}: no such {what}") from None
    except OSError as err:
        raise FspgenError(f"{path}: cannot read ({err.strerror})") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise FspgenError(f"{path}: not a regular file")
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(limit + 1)
    except OSError as err:
        raise FspgenError(f"{path}: cannot read ({err.strerror})") from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise FspgenError(f"{path}: larger than {limit // (1 << 20)} MB, not a {what}")
    return data


def decode_utf8(data: bytes, where: str) -> str:
    try:
        return data.decode("utf-8", errors="strict")
    except UnicodeDecodeError as err:
        raise FspgenError(f"{where}: not UTF-8 text (byte {err.start})") from None


def _pairs(pairs: list[tuple[str, Any]]) -> dict:
    out: dict = {}
    for key, value in pairs:
        if key in out:
            raise FspgenError(f"duplicate key {key!r}")
        out[key] = value
    return out


def _number(kind: type):
    def parse(text: str):
        if len(text) > MAX_NUMBER_CHARS:
            raise FspgenError(f"number {text[:12]}… has {len(text)} characters, at most {MAX_NUMBER_CHARS}")
        return kind(text)

    return parse


def _constant(name: str):
    raise FspgenError(f"{name} is not a JSON number")


def _depth(text: str) -> int:
    """Deepest nesting of [ and { outside strings (a linear scan, no recursion)."""
    depth = best = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            best = max(best, depth)
        elif ch in "]}":
            depth -= 1
    return best


def parse_json(text: str, where: str) -> Any:
    """Strict JSON (see the module docstring); a FspgenError names ``where`` and the reason."""
    if text.startswith("\ufeff"):
        raise FspgenError(f"{where}: starts with a byte-order mark; save it as plain UTF-8")
    depth = _depth(text)
    if depth > MAX_JSON_DEPTH:
        raise FspgenError(f"{where}: JSON nested {depth} deep, at most {MAX_JSON_DEPTH}")
    try:
        return json.loads(text, object_pairs_hook=_pairs, parse_int=_number(int), parse_float=_number(float),
                          parse_constant=_constant)
    except json.JSONDecodeError as err:
        raise FspgenError(f"{where}: not valid JSON (line {err.lineno}, column {err.colno}: {err.msg})") from None
    except FspgenError as err:
        raise FspgenError(f"{where}: {err}") from None


def load_json_file(path: str | Path, limit: int = MAX_POLICY_BYTES, what: str = "policy file") -> Any:
    return parse_json(decode_utf8(read_bounded(path, limit, what), str(path)), str(path))


def table_text(value: object, limit: int) -> str:
    """Text read from a file (a policy's meta) as a table cell shows it: one line, at most ``limit`` characters, no
    column separator and no backquote, so that no file can break the table it is shown in."""
    return " ".join(str(value).split())[:limit].replace("|", "/").replace("`", "'")


MAX_CHECKPOINT_BYTES = 8 << 30
"""The largest checkpoint.pt a resume reads. The biggest a default run writes is a 128-leg TD3 run's: its full
replay buffer is 200,000 transitions of 2 x 655 observations, 256 actions and 3 flags in float32, about 1.3 GB;
an FSP checkpoint (the generator and its evaluation cache) is tens of MB. Six times the largest leaves room for
a bigger ``--buffer-size`` and refuses a file no run wrote before torch maps it into memory."""


def read_torch_checkpoint(path: Path, kind: str, limit: int = MAX_CHECKPOINT_BYTES) -> dict[str, Any]:
    """A torch checkpoint loaded without unpickling code (``weights_only``), from a regular file of at most
    ``limit`` bytes; a missing, oversized, truncated, tampered or foreign file is refused in one line."""
    import torch

    if not path.exists():
        raise FspgenError(f"--resume: no {path.name} in {path.parent}")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO must not block the open
        with os.fdopen(fd, "rb") as f:
            info = os.fstat(fd)
            if not stat.S_ISREG(info.st_mode):
                raise FspgenError(f"{path}: not a regular file")
            if info.st_size > limit:
                raise FspgenError(f"{path}: {info.st_size / (1 << 30):.1f} GB, larger than any checkpoint "
                                  f"fspgen writes (at most {limit / (1 << 30):g} GB)")
            state = torch.load(f, weights_only=True)
    except FspgenError:
        raise
    except OSError as err:
        raise FspgenError(f"{path}: cannot read ({err.strerror})") from None
    except Exception as err:  # noqa: BLE001 (whatever torch raises, the file is not ours)
        raise FspgenError(f"{path}: not a readable fspgen checkpoint ({type(err).__name__}); "
                          "it may be truncated or tampered with") from None
    if not isinstance(state, dict) or not isinstance(state.get("config"), dict):
        raise FspgenError(f"{path}: not an fspgen {kind} checkpoint")
    return state
