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

__all__ = ["export", "float32_refusal", "render", "targets"]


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


def float32_refusal(policy: "Policy") -> str | None:
    """Why ``export --lang c`` would refuse ``policy``, or None when it would write it.

    The C export is float32 and refuses a program whose float32 form does not act as the float64 policy on the
    states the policy reaches (``fidelity.check_float32``). A trainer asks the same question, with the same
    check, before it hands a policy to the user, so that what training picks is what the C export writes."""
    from ..errors import FspgenError
    from .lowering import lower

    target = targets.get("c")
    try:
        target.check(target.prepare(lower(policy)))
    except FspgenError as err:
        return str(err)
    return None
