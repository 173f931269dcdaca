"""Training: one package per method over a common base, found through a registry.

``registry.py`` lists the methods; ``config.py`` the typed settings and the flags derived from
them; ``base.py`` the ``Trainer`` interface and the run loop (budget, checkpoints, signals,
metrics); ``generator.py`` (the RNN over expressions), ``evaluator.py`` (batched rollouts on a
process pool), ``priors.py`` and ``fitting.py`` (ARS on constants) are shared by the methods;
``fsp/`` is FSP and FSP with Dim-X. Importing this package imports neither torch nor Box2D.
"""

from __future__ import annotations

import argparse

from . import registry
from .config import GIVEN, add_arguments, defaults_of, from_namespace, given_flags


def add_train_arguments(parser: argparse.ArgumentParser, only: str | None = None) -> None:
    """``fspgen train``'s flags: the union of every registered method's config fields, and ``--budget``;
    ``only``: that method's alone (``fspgen train --method M --help``)."""
    methods = registry.methods()
    parser.add_argument("--budget", choices=registry.BUDGETS, default=None,
                        help="a named work budget of the method (flags given beside it win): demo (make demo's), "
                        "smoke (seconds, a first look), default (the method's own defaults), paper (the paper's "
                        "1000 iterations of batch 1000); see each method's BUDGETS")
    if only in methods:
        config = methods[only].config
        add_arguments(parser, [config], tuple(methods), config.NOT_APPLICABLE | frozenset(methods[only].preset))
    else:
        add_arguments(parser, list(dict.fromkeys(m.config for m in methods.values())), tuple(methods))


def apply_budget(ns: argparse.Namespace) -> None:
    """Fill the fields of ``--budget NAME`` that were not given; they count as given from then on (a resumed
    run with ``--budget`` takes them, as it takes any flag)."""
    name = getattr(ns, "budget", None)
    if not name:
        return
    fields = registry.get(ns.method).budget(name)
    given = given_flags(ns)
    for key, value in fields.items():
        if key not in given:
            setattr(ns, key, value)
    setattr(ns, GIVEN, given | set(fields))


def config_from_args(ns: argparse.Namespace):
    """The typed config of the method named by ``ns.method`` (after ``--budget``)."""
    methods = registry.methods()
    info = registry.get(ns.method)
    apply_budget(ns)
    defaults = defaults_of([m.config for m in methods.values()])
    return from_namespace(info.config, ns, defaults, **info.preset)


def _method_of_run(ns: argparse.Namespace) -> None:
    """``fspgen train --resume -o DIR`` without ``--method``: the method of the run in DIR (its config.json)."""
    from pathlib import Path

    from ..errors import FspgenError
    from ..reading import load_json_file

    if not getattr(ns, "resume", False) or "method" in given_flags(ns):
        return
    path = Path(ns.output) / "config.json"
    if not path.is_file():
        return  # the trainer says what is missing
    try:
        method = load_json_file(path, 1 << 20, "config.json").get("method")
    except (ValueError, AttributeError):
        raise FspgenError(f"{path}: not a readable run configuration") from None
    if method not in registry.methods():
        raise FspgenError(f"{path}: names no method of this version ({method!r})")
    ns.method = method


def run_training(ns: argparse.Namespace) -> int:
    from .base import run

    _method_of_run(ns)
    config = config_from_args(ns)
    return run(registry.get(config.method).trainer_class(), config, given_flags(ns))


def parse_train_argv(argv: list[str]):
    """(the typed config, the fields given on the command line) of ``fspgen train ARGV...``."""
    parser = argparse.ArgumentParser(prog="fspgen train")
    add_train_arguments(parser)
    ns = parser.parse_args(argv)
    config = config_from_args(ns)
    return config, given_flags(ns)


def config_from_argv(argv: list[str]):
    """The typed config that ``fspgen train ARGV...`` would run (for scripts, benchmarks and tests)."""
    return parse_train_argv(argv)[0]


def train_argv(command: str) -> list[str]:
    """The arguments of a written ``fspgen train ...`` command line (a README's, an experiment cell's), shell
    quoting undone and a trailing ``# comment`` dropped."""
    import shlex

    words = shlex.split(command, comments=True)
    if words[:2] != ["fspgen", "train"]:
        raise ValueError(f"not an fspgen train command: {command[:80]!r}")
    return words[2:]
