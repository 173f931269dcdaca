"""Typed training configurations, and the command-line flags derived from them.

A method's settings are a dataclass (``TrainConfig`` and a subclass per method), not an
argparse Namespace: the trainer reads typed fields, a checkpoint stores ``asdict(config)``, and
the CLI's ``fspgen train`` flags are generated from the fields of every registered method
(``add_arguments``), so a new method's options appear without editing the CLI.

Field metadata (``option(...)``): ``help``; ``choices``; ``flag`` (a short alias such as
``-o``); ``fixed`` (kept from the first start on ``--resume``; a different value given then is
refused); ``cli=False`` (set by the registry, not a flag).

A run's size is counted in work (search iterations, ARS steps, environment steps), never in time, so
the same command gives the same policy on a fast machine and a slow one; ``--time-budget`` is only a
cap, and a run it cuts says so. A flag counts as *given* when it is on the command line (``GIVEN``),
whatever its value: ``--resume`` can then set a field back to its default.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from ..errors import FspgenError
from ..spec import check_legs

MAX_RAY_WORKERS = 4096
"""Ray actors one run may ask for (a cluster's CPUs, not this machine's)."""
FORMER_DEFAULTS: dict[str, Any] = {"side": False, "base_steps": 0, "polish_objective": "", "fit_objective": "steady"}
"""What a run that saved no value for these fields (one started before they existed) ran with: they have
leg-count defaults now, which a resumed older run must not pick up mid-run."""
GIVEN = "_given"
"""The parsed namespace's attribute holding the names of the flags on the command line."""


def option(default: Any, help: str, *, choices: tuple | None = None, flag: str | None = None,  # noqa: A002
           fixed: bool = False, cli: bool = True, metavar: str | None = None) -> Any:
    """A config field with its command-line description."""
    return field(default=default, metadata={"help": help, "choices": choices, "flag": flag, "fixed": fixed,
                                            "cli": cli, "metavar": metavar})


@dataclass
class TrainConfig:
    """Settings every method has: what to train, where, for how long."""

    NOT_APPLICABLE: ClassVar[frozenset[str]] = frozenset()
    """Fields a subclass inherits but does not use: refused when given, hidden from its ``--help``."""

    method: str = option("fsp-dimx", "training method", fixed=True)
    legs: int = option(4, "number of legs (even, 2…128)", fixed=True)
    output: str = option("runs/train", "run directory", flag="-o")
    resume: bool = option(False, "continue the run in --output from its checkpoint")
    seed: int = option(0, "random seed of the run", fixed=True)
    time_budget: float | None = option(None, "a cap on the run's wall time in minutes (default: none). The run's "
                                       "size is its work budget (iterations, steps), so that it finds the same "
                                       "policy on any machine; the cap ends it before an iteration that would "
                                       "end past it (forecast from the last one: the cap holds within one "
                                       "iteration's duration), and the summary and policy.json's meta say it was cut",
                                       metavar="MINUTES")
    workers: int = option(0, "evaluator processes, or Ray actors with --backend ray (0: one per core)")
    backend: str = option("pool", "where policies are evaluated: pool (local processes) or ray (a Ray cluster; "
                          'pip install "fspgen[ray]")', choices=("pool", "ray"))
    address: str = option("", "with --backend ray: the cluster to join (auto, HOST:PORT); empty: start a local Ray")
    checkpoint_every: int = option(1, "iterations between checkpoints; an interrupt inside an iteration "
                                   "resumes from the last one")

    def leg_defaults(self) -> dict[str, Any]:
        """Values of the fields left at ``None`` ("the method's default for this leg count"): a run's settings
        may depend on its size, and a flag the user gave, even one equal to another size's default, wins."""
        return {}

    def resolved(self) -> "TrainConfig":
        """This config with every field left at ``None`` given its ``leg_defaults`` value. A trainer holds, and a
        checkpoint stores, the resolved one; ``--resume`` merges the command line before resolving, so a run
        keeps the budget it started with unless a flag changes it."""
        check_legs(self.legs)  # the defaults are looked up by leg count
        unset = {k: v for k, v in self.leg_defaults().items() if getattr(self, k) is None}
        return dataclasses.replace(self, **unset) if unset else self

    def check(self) -> None:
        """Refuse impossible settings with a FspgenError naming the flag; on a ``resolved`` config."""
        unset = [k for k in self.leg_defaults() if getattr(self, k) is None]
        if unset:
            raise ValueError(f"check() before resolved(): {', '.join(unset)} unset")
        check_legs(self.legs)
        if self.time_budget is not None and not (self.time_budget > 0 and math.isfinite(self.time_budget)):
            raise FspgenError(f"--time-budget must be a positive number of minutes, got {self.time_budget}")
        at_least(self, 0, "workers", "seed")
        if self.seed >= 2 ** 32:
            raise FspgenError(f"--seed must be below 2^32, got {self.seed}")
        cores = os.cpu_count() or 1
        most = MAX_RAY_WORKERS if self.backend == "ray" else 4 * cores
        if self.workers > most:
            raise FspgenError(f"--workers {self.workers}: at most {most} with --backend {self.backend}"
                              + (f" (4 per core; this machine has {cores})" if self.backend == "pool" else ""))
        at_least(self, 1, "checkpoint_every")

    def settings(self) -> dict[str, Any]:
        """The run's settings for policy.json's meta: every scalar (or unset) field but ``resume`` (how this process
        was started, not what the run is, so a resumed run's policy.json equals an uninterrupted one's)."""
        return {k: v for k, v in dataclasses.asdict(self).items()
                if k != "resume" and (v is None or isinstance(v, (int, float, str, bool)))}

    # -- resume ----------------------------------------------------------------------------------
    def merged_with_saved(self, saved: dict[str, Any], given: set[str] | None = None) -> "TrainConfig":
        """The configuration of a resumed run: the run's own settings (``fixed`` fields) from its first
        start, every other field from this command line where it was given (``given``: the flags on it;
        None: those that differ from their defaults), else as saved. A fixed field given with another
        value is refused: silently training a different run than the user asked for is worse than an error."""
        known = {f.name: f for f in fields(self)}
        out = {}
        for name, f in known.items():
            mine = getattr(self, name)
            was_given = name in given if given is not None else mine != _default(f)
            if name in ("resume", "output"):
                out[name] = mine
            elif name not in saved:
                out[name] = mine if was_given or name not in FORMER_DEFAULTS else FORMER_DEFAULTS[name]
            elif f.metadata.get("fixed"):
                if f.metadata.get("cli", True) and was_given and mine != saved[name]:
                    raise FspgenError(f"--resume: {flag_name(name)} {mine} contradicts the run in {self.output} "
                                      f"({flag_name(name)} {saved[name]}); drop the flag or train into another -o")
                out[name] = saved[name]
            else:
                out[name] = mine if was_given else saved[name]
        return dataclasses.replace(self, **out)


def _default(f: dataclasses.Field) -> Any:
    return f.default_factory() if f.default is dataclasses.MISSING else f.default  # type: ignore[misc]


def flag_name(name: str) -> str:
    return "--" + name.replace("_", "-")


def at_least(config: Any, low: float, *names: str) -> None:
    for name in names:
        value = getattr(config, name)
        if value < low:
            raise FspgenError(f"{flag_name(name)} must be at least {low:g}, got {value}")


def _arg_type(f: dataclasses.Field) -> type:
    value = _default(f)
    if isinstance(value, bool) or f.type == "bool | None":
        return bool
    for t in (int, float, str):
        if f.type in (t, t.__name__) or isinstance(value, t):
            return t
    if f.type in ("float | None", "int | None"):
        return float if f.type.startswith("float") else int
    return str


class _Given(argparse.Action):
    """Store the value and remember that the flag was on the command line (see ``GIVEN``)."""

    def __call__(self, parser, namespace, values, option_string=None):  # noqa: ARG002 (argparse's signature)
        setattr(namespace, self.dest, self.const if self.nargs == 0 else values)
        given = set(getattr(namespace, GIVEN, ()))
        setattr(namespace, GIVEN, given | {self.dest})


def given_flags(ns: argparse.Namespace) -> set[str]:
    """The fields whose flags were on the command line that made ``ns``."""
    return set(getattr(ns, GIVEN, ()))


def add_arguments(parser: argparse.ArgumentParser, classes: list[type[TrainConfig]], methods: tuple[str, ...],
                  hidden: frozenset[str] = frozenset()) -> None:
    """One flag per field of every config class (a shared field once), grouped by the class that declares it;
    ``hidden`` fields get none (a method's ``--help`` leaves out what it does not use)."""
    seen: set[str] = set()
    for cls in classes:  # a flag shared by several methods must mean the same for all of them
        for f in fields(cls):
            first = next(f2 for c in classes for f2 in fields(c) if f2.name == f.name)
            if _default(first) != _default(f):
                raise TypeError(f"{cls.__name__}.{f.name}: default {_default(f)!r} differs from "
                                f"{_default(first)!r} of the same flag in another method; rename one")
    owners: list[type] = []
    for cls in classes:
        owners += [k for k in reversed(cls.__mro__) if dataclasses.is_dataclass(k) and k not in owners]
    for owner in owners:
        declared = [f for f in fields(owner) if f.name in owner.__dict__.get("__annotations__", {})]
        title = "run" if owner is TrainConfig else owner.__name__.removesuffix("Config")
        group = parser.add_argument_group(f"{title} options", (owner.__doc__ or "").strip().splitlines()[0])
        for f in declared:
            if f.name in seen or not f.metadata.get("cli", True) or f.name in hidden:
                continue
            seen.add(f.name)
            names = [flag_name(f.name)] + ([f.metadata["flag"]] if f.metadata.get("flag") else [])
            kind = _arg_type(f)
            kwargs: dict[str, Any] = {"dest": f.name, "default": _default(f), "help": f.metadata.get("help")}
            if f.name == "method":
                kwargs["choices"] = methods
            elif f.metadata.get("choices"):
                kwargs["choices"] = f.metadata["choices"]
            if f.metadata.get("metavar"):
                kwargs["metavar"] = f.metadata["metavar"]
            if kind is bool:
                group.add_argument(*names, action=_Given, nargs=0, const=True, **kwargs)
                if kwargs["default"] is None:  # on or off by leg count: the user can say either
                    group.add_argument(flag_name("no_" + f.name), action=_Given, nargs=0, const=False, dest=f.name,
                                       default=None, help=f"turn {names[0]} off")
            else:
                group.add_argument(*names, action=_Given, type=kind, **kwargs)


def from_namespace(cls: type[TrainConfig], ns: argparse.Namespace, defaults: dict[str, Any],
                   **preset: Any) -> TrainConfig:
    """The config of ``cls`` from parsed flags. A flag that belongs to another method and was given
    is refused: it would be silently ignored otherwise."""
    mine = {f.name for f in fields(cls)}
    for name in sorted(given_flags(ns)):
        if (name not in mine and name in defaults) or name in cls.NOT_APPLICABLE:
            raise FspgenError(f"{flag_name(name)} does not apply to --method {ns.method}")
        if name in preset and getattr(ns, name) != preset[name]:
            raise FspgenError(f"{flag_name(name)} is fixed to {preset[name]!r} by --method {ns.method}")
    return cls(**{name: getattr(ns, name) for name in mine if hasattr(ns, name) and name not in preset}, **preset)


def defaults_of(classes: list[type[TrainConfig]]) -> dict[str, Any]:
    """Field name -> default over several config classes (the command line's defaults)."""
    return {f.name: _default(f) for cls in classes for f in fields(cls) if f.metadata.get("cli", True)}
