"""Writing outputs all or nothing: a command that fails leaves no half-written export behind."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from .errors import FspgenError


def write_files(out_dir: Path, files: dict[str, str | bytes]) -> list[Path]:
    """Write ``files`` (name -> content) into ``out_dir``, atomically as a set.

    Everything is first written into a temporary folder beside ``out_dir`` (same file system), then
    each file is renamed into place; if any write fails, nothing is renamed, the temporary folder
    is removed, and a folder this call created is removed too.
    """
    out_dir = Path(out_dir)
    created = not out_dir.exists()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise FspgenError(f"{out_dir}: cannot create output folder ({err.strerror or err})") from None
    if not out_dir.is_dir():
        raise FspgenError(f"{out_dir}: exists and is not a folder")
    try:
        staging = Path(tempfile.mkdtemp(prefix=".fspgen-", dir=out_dir))
    except OSError as err:
        if created:
            shutil.rmtree(out_dir, ignore_errors=True)
        raise FspgenError(f"{out_dir}: cannot write there ({err.strerror or err})") from None
    try:
        for name, content in files.items():
            target = staging / name
            target.parent.mkdir(parents=True, exist_ok=True)
            if isinstance(content, bytes):
                target.write_bytes(content)
            else:
                target.write_text(content, encoding="utf-8")
        for name in files:  # what would make a rename fail, checked before the first one
            if (out_dir / name).is_dir():
                raise IsADirectoryError(21, f"{name} is a folder")
        paths = []
        for name in files:
            (out_dir / name).parent.mkdir(parents=True, exist_ok=True)
            os.replace(staging / name, out_dir / name)
            paths.append(out_dir / name)
        return paths
    except OSError as err:
        if created:
            shutil.rmtree(out_dir, ignore_errors=True)
        raise FspgenError(f"{out_dir}: cannot write the output ({err.strerror or err})") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def replace_atomically(path: Path, content: str | bytes) -> None:
    """Write ``path`` whole or not at all: into a fresh temporary of an unguessable name beside it, created
    exclusively (``mkstemp``: O_CREAT | O_EXCL, so a planted file or symbolic link is never written through),
    then renamed over ``path`` (a rename replaces a link at ``path`` itself, never its target)."""
    path = Path(path)
    data = content.encode("utf-8") if isinstance(content, str) else content
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
