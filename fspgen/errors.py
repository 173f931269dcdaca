"""The one exception type the command line turns into a one-line error."""


class FspgenError(Exception):
    """Bad input or a missing tool: the message names the cause, the CLI exits non-zero."""
