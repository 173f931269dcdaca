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


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def replace_atomically(path: Path, content: str | bytes) -> None:
    """Write ``path`` whole or not at all: into a fresh temporary of an unguessable name beside it, created
    exclusively (``mkstemp``: O_CREAT | O_EXCL, so a planted file or symbolic link is never written through),
    then renamed over ``path`` (a rename replaces a link at ``path`` itself, never its target)."""
    path = Path(path)
    data = content.encode("utf-8") if isinstance(content, str) else content
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp's 0600 would hide a policy from the user's group
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def check_output_name(path: str | Path, suffix: str) -> Path:
    """Refuse, before any work, a user-named output file (``--render OUT.gif``) that could not be written: a
    name without ``suffix``, a folder, a nearest existing parent that is not a writable folder."""
    path = Path(path)
    if path.suffix.lower() != suffix or not path.stem:
        raise FspgenError(f"{path}: the output must be a {suffix} file")
    if path.is_dir():
        raise FspgenError(f"{path}: is a folder; name a {suffix} file")
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise FspgenError(f"{path}: cannot write the output ({parent} is not a writable folder)")
    return path


def write_output_file(path: str | Path, content: bytes, suffix: str) -> Path:
    """A user-named output file, whole or not at all (``check_output_name``'s refusals, and any the file
    system gives, as a FspgenError naming the cause)."""
    path = check_output_name(path, suffix)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        replace_atomically(path, content)
    except OSError as err:
        raise FspgenError(f"{path}: cannot write the output ({err.strerror or err})") from None
    return path
