"""The machine a run trained on or a timing was taken on, named the same way in every report.

Work budgets make what a run finds the same on every machine; its minutes are not. A table that puts minutes
beside each other (an experiment's budgets, a timing report) therefore names the machine beside them, from one
definition here.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

MAX_MACHINES, MACHINE_CHARS = 16, 160
"""A run names at most this many machines, each in at most this many characters: a checkpoint or a policy file
that names them is read as hostile, and a table shows them."""
CPUINFO_BYTES = 1 << 20
"""/proc/cpuinfo is read only this far: the model name is in its first lines, and a file is bounded before it is
read, a system file too."""


def cpu_name() -> str:
    """The CPU model as /proc/cpuinfo names it (``platform.processor()`` is often empty on Linux)."""
    try:
        with Path("/proc/cpuinfo").open(errors="replace") as f:
            text = f.read(CPUINFO_BYTES)
    except OSError:
        text = ""
    for line in text.splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()[:120] or "unknown CPU"
    return platform.processor() or platform.machine() or "unknown CPU"


def machine_label() -> str:
    """The CPU and how many cores this process may use: what a training run's minutes depend on."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return f"{cpu_name()}, {cores} core{'s' if cores != 1 else ''}"


def describe() -> str:
    """CPU, OS and Python: the header of every timing report."""
    return f"{cpu_name()}, {platform.system()} {platform.release()}, Python {platform.python_version()}"
