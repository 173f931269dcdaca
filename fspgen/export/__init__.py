"""``fspgen export``: standalone controllers in every registered target language (contract 4).

``export`` and ``render`` are the entry points; ``targets/`` holds one folder per language
(its spelling, its templates, how to build, load and time what it wrote), ``emit.py`` the
language-neutral context, ``lowering.py`` the simplified, CSE'd program all targets print,
``printer.py`` the expression printer. This module imports nothing heavy at import time, so
a command that only names the languages stays fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import FspgenError
from . import targets

if TYPE_CHECKING:
    from ..policy import Policy
    from .lowering import Lowered

__all__ = ["export", "render", "targets"]


def render(policy: "Policy", lang: str, prefix: str = "fsp_policy", source: str = "policy.json",
           lowered: "Lowered | None" = None) -> dict[str, str]:
    """File name -> text of the ``lang`` export of ``policy`` (deterministic for a given policy)."""
    from .emit import render_files

    return render_files(policy, targets.get(lang), prefix, source, lowered)


def export(policy: "Policy", lang: str, out_dir: Path, prefix: str = "fsp_policy",
           source: str = "policy.json", lowered: "Lowered | None" = None) -> list[Path]:
    """Write the controller files into ``out_dir``; returns their paths.

    ``lowered`` lets a caller that exports one policy several times simplify it once.
    """
    files = render(policy, lang, prefix, source, lowered)
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise FspgenError(f"{out_dir}: cannot create output folder ({err.strerror})") from None
    paths = []
    for name, text in files.items():
        path = out_dir / name
        path.write_text(text)
        paths.append(path)
    return paths
