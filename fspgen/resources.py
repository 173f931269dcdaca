"""Where the templates are: one folder, ``templates/`` (``c/``, ``python/``, ``mcu/``), beside the package in a
source checkout and inside it (``fspgen/templates``, mapped by setuptools' ``package-dir``) in a wheel.

Templates hold the shape of generated code; keeping them in one top-level folder lets a reader find every
generated file's shape in one place, and the mapping lets an installed wheel export from anywhere.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


@lru_cache(maxsize=1)
def template_root() -> Path:
    """``fspgen/templates`` when installed from a wheel, else the checkout's ``templates/``."""
    for root in (PACKAGE / "templates", PACKAGE.parent / "templates"):
        if (root / "c").is_dir():
            return root
    raise FileNotFoundError(f"no templates beside {PACKAGE}: a broken installation (reinstall fspgen)")


def templates(name: str) -> Path:
    """The template folder of one target or harness: ``c``, ``python`` or ``mcu``."""
    return template_root() / name
