"""The registry of export targets: ``--lang`` name -> the module that defines its ``TARGET``.

A new language is a folder ``export/targets/<name>/`` (``__init__.py`` with an ``ExportTarget``
subclass instance named ``TARGET``), its templates in ``templates/<name>/`` at the top of the repository,
plus one line here. The CLI's
``--lang`` choices, ``fspgen verify``, ``fspgen bench`` and the shipped exports all iterate
over this table, so nothing else changes. Modules are imported on first use, so listing the
names costs nothing (``fspgen --help`` does not import jinja2 or sympy).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ...errors import FspgenError

if TYPE_CHECKING:
    from ..target import ExportTarget

TARGETS: dict[str, str] = {
    "c": "fspgen.export.targets.c",
    "python": "fspgen.export.targets.python",
}


def names() -> tuple[str, ...]:
    return tuple(TARGETS)


def get(name: str) -> "ExportTarget":
    """The target registered as ``name``, or a FspgenError listing the known ones."""
    module = TARGETS.get(name)
    if module is None:
        raise FspgenError(f"unknown language {name!r}; choose one of: {', '.join(TARGETS)}")
    return importlib.import_module(module).TARGET
