"""The registry of training methods: ``--method`` name -> its package and configuration.

A method is a package ``train/<method>/`` whose ``__init__.py`` (light: no torch) defines
``METHODS``, a dict ``name -> MethodInfo``; its trainer module is imported only when a run
starts. A new method is its folder plus one line in ``PACKAGES``: the CLI's flags, ``--method``
choices and the experiment runner read everything from here (SB3's one package per algorithm
over a common base, rl-zoo's table of aliases).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..errors import FspgenError

if TYPE_CHECKING:
    from .base import Trainer
    from .config import TrainConfig

PACKAGES: tuple[str, ...] = (
    "fspgen.train.fsp",
    "fspgen.train.linear",
    "fspgen.train.nn",
    "fspgen.train.dsp",
)


BUDGETS: tuple[str, ...] = ("demo", "smoke", "default", "paper")
"""The named work budgets every method defines (``MethodInfo.budgets``): ``fspgen train --budget`` and
``fspgen experiment --budget``."""


@dataclass(frozen=True)
class MethodInfo:
    """One ``--method`` value."""

    name: str
    summary: str
    config: type["TrainConfig"]
    trainer: str                                   # "module:Class", imported when a run starts
    preset: dict[str, Any] = field(default_factory=dict)  # config fields the name fixes (e.g. dimx=True)
    budgets: dict[str, dict[str, Any]] = field(default_factory=dict)
    """``--budget NAME`` -> config fields, all of them work (iterations, steps, episodes), never minutes.
    demo: ``make demo``'s; smoke: seconds, a first look; default: the method's own defaults (the README's
    tables are what a user gets); paper: the paper's budget."""
    batch_field: str | None = None                 # the config field that is the batch (s/iteration at 1000)
    anchor_method: str | None = None
    """The method whose run this one can take as ``--anchor`` (DSP's network): an experiment grid that
    holds both trains that one first and hands its cell over, instead of training a second network."""

    def budget(self, name: str) -> dict[str, Any]:
        """The config fields of budget ``name``."""
        if name not in self.budgets:
            raise FspgenError(f"--budget {name}: not defined for --method {self.name} "
                              f"(it has: {', '.join(self.budgets)})")
        return dict(self.budgets[name])

    def trainer_class(self) -> type["Trainer"]:
        module, _, cls = self.trainer.partition(":")
        return getattr(importlib.import_module(module), cls)


def methods() -> dict[str, MethodInfo]:
    """Every registered method, in registry order."""
    out: dict[str, MethodInfo] = {}
    for package in PACKAGES:
        out |= importlib.import_module(package).METHODS
    return out


def get(name: str) -> MethodInfo:
    known = methods()
    if name not in known:
        raise FspgenError(f"unknown --method {name!r}; this version has: {', '.join(known)}")
    return known[name]
