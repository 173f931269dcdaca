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

from . import targets

if TYPE_CHECKING:
    from ..policy import Policy
    from .lowering import Lowered

__all__ = ["export", "render", "targets"]


def render(policy: "Policy", lang: str, prefix: str = "fsp_policy", source: str = "policy.json",
           lowered: "Lowered | None" = None, layout: str = "plain", math: str = "libm") -> dict[str, str]:
    """File name -> text of the ``lang`` export of ``policy`` (deterministic for a given policy)."""
    from ..nn_policy import NNPolicy

    if isinstance(policy, NNPolicy):
        from .nn import render_nn

        if math != "libm":
            from ..errors import FspgenError

            raise FspgenError(f"--math {math} is for symbolic policies; a network's C export uses libm")
        return render_nn(policy, targets.get(lang), prefix, source, layout)
    from .emit import render_files

    return render_files(policy, targets.get(lang), prefix, source, lowered, layout, math)


def export(policy: "Policy", lang: str, out_dir: Path, prefix: str = "fsp_policy",
           source: str = "policy.json", lowered: "Lowered | None" = None, layout: str = "plain",
           math: str = "libm") -> list[Path]:
    """Write the controller files into ``out_dir``; returns their paths.

    ``lowered`` lets a caller that exports one policy several times simplify it once.
    """
    from ..writing import write_files

    return write_files(Path(out_dir), render(policy, lang, prefix, source, lowered, layout, math))
