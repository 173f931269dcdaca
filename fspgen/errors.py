"""The one exception type the command line turns into a one-line error, and how its messages repeat input."""

from __future__ import annotations

import sys
from typing import Callable


class FspgenError(Exception):
    """Bad input or a missing tool: the message names the cause, the CLI exits non-zero."""


SHOWN_CHARS = 60
"""The most of a value read from a file that an error message repeats (a 4 MB token would be a 4 MB message)."""


def shown(value: object, limit: int = SHOWN_CHARS) -> str:
    """``repr(value)`` as an error message repeats a value read from a file: one line (repr escapes control
    characters) and at most ``limit`` characters, the cut marked."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def one_line(message: str) -> str:
    """A message as the command line prints it: control characters (a newline or a terminal escape in a file's
    name) written as escapes, so that the error stays one line and writes nothing to the terminal but text."""
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii") for ch in message)


def guarded(prog: str, body: Callable[[], int | None]) -> int:
    """Run a command's ``body`` and return its exit status, bad input and a Ctrl-C turned into one line on stderr
    (2 and 130): the one place where ``fspgen`` and the ``bench/`` scripts decide what a user sees when a run
    cannot go on, so that none of them shows a traceback for an error it named."""
    try:
        return body() or 0
    except FspgenError as err:
        print(f"{prog}: error: {one_line(str(err))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0
