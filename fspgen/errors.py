"""The one exception type the command line turns into a one-line error, and how its messages repeat input."""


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
