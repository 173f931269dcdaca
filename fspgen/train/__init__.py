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
from .config import add_arguments, defaults_of, from_namespace


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    """``fspgen train``'s flags: the union of every registered method's config fields."""
    methods = registry.methods()
    add_arguments(parser, list(dict.fromkeys(m.config for m in methods.values())), tuple(methods))


def config_from_args(ns: argparse.Namespace):
    """The typed config of the method named by ``ns.method``."""
    methods = registry.methods()
    info = registry.get(ns.method)
    defaults = defaults_of([m.config for m in methods.values()])
    return from_namespace(info.config, ns, defaults, **info.preset)


def run_training(ns: argparse.Namespace) -> int:
    from .base import run

    config = config_from_args(ns)
    return run(registry.get(config.method).trainer_class(), config)


def config_from_argv(argv: list[str]):
    """The typed config that ``fspgen train ARGV...`` would run (for scripts, benchmarks and tests)."""
    parser = argparse.ArgumentParser(prog="fspgen train")
    add_train_arguments(parser)
    return config_from_args(parser.parse_args(argv))
