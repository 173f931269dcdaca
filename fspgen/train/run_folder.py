"""A run folder that one run writes, and nobody else steers.

A run folder may sit on a shared file system (``--backend ray`` needs one) or in a world-writable scratch
folder, so every file of a run is written through ``writing.replace_atomically`` (an exclusive temporary of
an unguessable name, renamed into place), a run refuses a folder whose run files are symbolic links, and an
advisory lock (``fcntl.flock`` on ``run.lock``) is held for the run's life: a second writer (a second
``--resume`` into one ``-o``, two fresh runs into one folder) is refused, naming the holder's pid. The lock
file's text is also the run's handshake: ``pid N`` while it starts, ``pid N running`` once its Ctrl-C /
SIGTERM handling is in place (what a supervisor, or a test, waits for before it signals).
"""

from __future__ import annotations

import csv
import errno
import fcntl
import io
import os
from pathlib import Path

from ..errors import FspgenError
from ..reading import decode_utf8, read_bounded

LOCK = "run.lock"
MAX_LOCK_BYTES = 256


MAX_METRICS_BYTES = 64 << 20
"""A metrics.csv row is ~300 bytes: 64 MiB is ~200k iterations or chunks, far past any budget."""


def metrics_text(path: Path) -> str:
    """A metrics.csv's text, read with its size bound like any input (a resume, an adoption, the tables)."""
    return decode_utf8(read_bounded(path, MAX_METRICS_BYTES, "metrics.csv"), str(path))


def metrics_rows(folder: Path) -> list[dict[str, str]]:
    """The rows of a run folder's metrics.csv (none if it has none yet), read with a size bound like any input:
    the record a resume recounts its work from and an experiment draws its curves and timings from."""
    path = folder / "metrics.csv"
    if not path.exists():
        return []
    return list(csv.DictReader(io.StringIO(metrics_text(path), newline="")))


STAGE_DONE = "done"
"""The marker a finished stage leaves in its folder: a run another run trains first, inside that run's folder
(``base.run_stage``: FSP's ``RUN/base`` law, DSP's ``RUN/anchor`` network)."""


def stage_folders(folder: Path) -> list[Path]:
    """The finished stages inside a run folder, in name order: their work is part of the run's."""
    return sorted(p for p in folder.iterdir() if (p / STAGE_DONE).is_file()) if folder.is_dir() else []


def refuse_links(folder: Path, names: tuple[str, ...]) -> None:
    """A run file that is a symbolic link would be written where it points: refused."""
    for name in names + (LOCK,):
        if (folder / name).is_symlink():
            raise FspgenError(f"{folder / name} is a symbolic link; a run folder holds its own files only")


class RunLock:
    """``run.lock`` held exclusively for as long as the ``with`` block runs."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / LOCK
        self.fd: int | None = None

    def __enter__(self) -> "RunLock":
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
        try:
            fd = os.open(self.path, flags, 0o644)
        except OSError as err:
            why = "is a symbolic link" if err.errno == errno.ELOOP else (err.strerror or str(err))
            raise FspgenError(f"{self.path}: cannot open the run's lock ({why})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, MAX_LOCK_BYTES).decode("ascii", "replace").split()
            os.close(fd)
            pid = holder[1] if len(holder) > 1 and holder[1].isdigit() else "unknown"
            raise FspgenError(f"{self.path.parent} is in use by another fspgen run (pid {pid}); wait for it or "
                              "pick another -o") from None
        self.fd = fd
        self._say(f"pid {os.getpid()}")
        return self

    def running(self) -> None:
        """The handshake: the run's signal handling is in place and it is about to train."""
        self._say(f"pid {os.getpid()} running")

    def _say(self, text: str) -> None:
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, (text + "\n").encode("ascii"), 0)

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None:
            os.ftruncate(self.fd, 0)
            os.close(self.fd)  # closing releases the lock
            self.fd = None
