"""The TD3 engines ``--engine`` chooses from (what one is: ``engine.py``)."""

from __future__ import annotations

from ...errors import FspgenError
from .engine import ENGINES, Engine

__all__ = ["ENGINES", "engine_class"]


def engine_class(name: str) -> type[Engine]:
    """The engine called ``name``, its library imported; a one-line error where it is not installed."""
    if name == "sbx":
        from .engine_sbx import SBXEngine as cls
    elif name == "sb3":
        from .engine_sb3 import SB3Engine as cls
    else:
        raise FspgenError(f"--engine: unknown engine {name!r}; use one of {', '.join(ENGINES)}")
    try:
        cls.load_library()
    except ImportError:
        raise FspgenError(f"--engine {name} needs {cls.package}: pip install \"fspgen[{cls.extra}]\"") from None
    return cls
