"""Trainers. ``fspgen train`` dispatches on --method."""

from __future__ import annotations

import argparse

METHODS = ("fsp", "fsp-dimx", "dsp", "dsp-dimx", "nn", "nn-dimx")


def add_train_arguments(p: argparse.ArgumentParser) -> None:
    from .fsp import add_arguments

    p.add_argument("--method", choices=METHODS, default="fsp-dimx")
    p.add_argument("--legs", type=int, default=4)
    p.add_argument("-o", "--output", default="runs/train", help="run directory")
    p.add_argument("--resume", action="store_true", help="continue the run in --output from its checkpoint")
    add_arguments(p)


def run_training(args: argparse.Namespace) -> int:
    from ..errors import FspgenError

    if args.method in ("fsp", "fsp-dimx"):
        from .fsp import train

        return train(args)
    raise FspgenError(f"--method {args.method} is not available in this version (only fsp and fsp-dimx are)")
