"""What an export target is: a language's spelling of the lowered program, its templates, and
how to build, load and time what it wrote.

``render`` (``export/emit.py``) does the language-neutral work once: lowering, the split into
per-step and per-leg lines, the helper list, the common template context. A target supplies only
what differs between languages, as methods of one ``ExportTarget`` subclass in
``export/targets/<name>/__init__.py`` with its templates in ``templates/<name>/`` (m2cgen's shape: one
interpreter per language over a shared AST). The harness never asks which language it holds:
``verify`` loads every target's output with ``load``, ``bench`` times it with ``time_per_step``.
"""

from __future__ import annotations

import keyword
import re
from abc import ABC, abstractmethod
from dataclasses import dataclass
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import spec
from ..errors import FspgenError
from ..symbolic.syntax import Syntax

if TYPE_CHECKING:
    from ..policy import Policy
    from .lowering import Lowered

Controller = Callable[[np.ndarray, int], np.ndarray]
"""(raw observation, step counter t) -> global action, as ``Policy.act``."""

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
MAX_PREFIX = 40


@dataclass(frozen=True)
class Layout:
    """How a ``--layout`` packages an export: extra files rendered from templates, and the folder the
    controller files go in (an Arduino library keeps its sources in ``src/``)."""

    extra: tuple[tuple[str, str], ...] = ()   # (template in templates/, file name)
    source_dir: str = ""

    def place(self, name: str) -> str:
        return f"{self.source_dir}/{name}" if self.source_dir else name


PLAIN = Layout()


class ExportTarget(ABC):
    """One output language. Subclasses set the class attributes and implement the hooks."""

    name: str                                  # the --lang value
    description: str
    syntax: Syntax                             # how operators and numbers are spelled
    files: tuple[tuple[str, str], ...]         # (template in templates/, suffix of the written file)
    template_dir: Path
    bench_label: str                           # the row name in ``fspgen bench``
    bench_key: str                             # its key in ``fspgen bench --json``
    maths: tuple[str, ...] = ("libm",)
    """--math choices: the language's own math library, and for C the fast tables (``export/fastmath.py``)."""
    layouts: dict[str, "Layout"] = {}
    """--layout name -> what that layout adds (``plain``, the controller files alone, is always offered)."""

    def math_label(self, math: str) -> str:
        """The ``fspgen bench`` row name of this target's export with ``--math math`` (a choice beside libm)."""
        return self.bench_label.replace(")", f", --math {math})")

    def layout(self, name: str) -> Layout:
        """The ``--layout`` called ``name``, or a one-line error naming the ones offered."""
        offered = {"plain": PLAIN, **self.layouts}
        if name not in offered:
            raise FspgenError(f"--layout {name}: the {self.name} export offers {', '.join(offered)}")
        return offered[name]

    # -- spelling hooks ---------------------------------------------------------------------------
    @abstractmethod
    def decl(self, name: str, value: str) -> str:
        """One statement binding ``name`` to the expression ``value``."""

    @abstractmethod
    def helper_name(self, prefix: str, op: str) -> str:
        """Name of the generated helper function of protected operator ``op``."""

    @abstractmethod
    def param(self, name: str) -> str:
        """One parameter of a helper function."""

    @abstractmethod
    def obs(self, index: str) -> str:
        """Read of the raw observation at ``index`` (an expression in the target language)."""

    @abstractmethod
    def leg_clock(self, prefix: str, index: str = "leg") -> tuple[list[str], str]:
        """(per-step lines, expression) of the clock sin(theta + phi) of the phase at ``index`` in the phase
        tables (per leg, or per distinct phase when the program is hoisted)."""

    @abstractmethod
    def leg_side(self, prefix: str, index: str = "leg") -> str:
        """The side input ``cos(phi)`` of the phase at ``index`` (per leg, or per distinct phase when hoisted): a
        read of the baked table, never a cosine computed on the target."""

    def prepare(self, lowered: "Lowered") -> "Lowered":
        """Target-specific rewriting of the lowered program before it is checked and printed (default: none)."""
        return lowered

    def phase_load(self, prefix: str, value: int) -> str:
        """Per-leg read of value ``value`` of the leg's row in the per-step phase table (hoisted programs)."""
        raise NotImplementedError(f"the {self.name} target does not hoist phases")

    @abstractmethod
    def theta(self, prefix: str) -> str:
        """The clock angle at step ``t``: the language's spelling of ``spec.clock_angle``."""

    def check(self, lowered: "Lowered") -> str | None:
        """Refuse (FspgenError) a program this target cannot print faithfully, or return a note for the
        file's header comment; the default accepts every program."""
        return None

    def extra_context(self, policy: "Policy", prefix: str) -> dict[str, Any]:
        """Template variables only this target uses."""
        return {}

    def check_prefix(self, prefix: str) -> None:
        if len(prefix) > MAX_PREFIX:
            raise FspgenError(f"--prefix is {len(prefix)} characters long; at most {MAX_PREFIX}")
        if not _IDENT.match(prefix):
            raise FspgenError(f"--prefix must be an identifier (letters, digits, underscore), got {prefix!r}")
        if keyword.iskeyword(prefix):
            raise FspgenError(f"--prefix {prefix!r} is a reserved word")

    # -- inputs -----------------------------------------------------------------------------------
    def index(self, value: int) -> str:
        """An integer literal in the per-leg index arithmetic (C writes unsigned ones)."""
        return str(value)

    def input_expr(self, policy: "Policy", i: int, prefix: str, leg_clock: str) -> str:
        """The expression that reads policy input ``s{i}`` from the raw observation (``spec``'s layout)."""
        if not policy.dimx:
            return self.obs(str(i))
        kind, where = spec.leg_input_source(i, policy.legs)
        if kind == "clock":
            return leg_clock
        if kind == "side":
            return self.leg_side(prefix)
        if kind == "shared":
            return self.obs(str(where))
        return self.obs(f"{self.index(spec.LEGS_START)} + {self.index(spec.LEG_DIM)} * leg + {self.index(where)}")

    # -- what to do with the written files ------------------------------------------------------
    @abstractmethod
    def load(self, policy: "Policy", paths: list[Path], workdir: Path, prefix: str) -> Controller:
        """Build (if needed) and load an export written by this target as a Controller."""

    @abstractmethod
    def time_per_step(self, policy: "Policy", obs: np.ndarray, repeats: int, workdir: Path,
                      lowered: "Lowered", math: str = "libm") -> float:
        """Nanoseconds per control step of this target's export (with ``math``, one of ``maths``) over
        recorded observations."""
