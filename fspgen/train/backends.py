"""Where a run's policies are evaluated: the choice of ``Backend`` (``evaluator.py`` defines the interface and
the local ones, ``ray_backend.py`` the cluster one); here, so that neither of those imports the other."""

from __future__ import annotations

import os

from .evaluator import Backend, InlineBackend, ProcessBackend
from .ray_backend import RayBackend


def make_backend(workers: int | None, kind: str = "pool", address: str | None = None) -> Backend:
    """``pool``: local worker processes (inline for one); ``ray``: Ray actors (``address`` None: a local Ray)."""
    if kind == "ray":
        return RayBackend(workers or 0, address)
    workers = workers or os.cpu_count() or 1
    return InlineBackend() if workers <= 1 else ProcessBackend(workers)
