"""The one exception base of the Python tools (the CLI turns it into a message and an exit code),
and the one way the tools warn."""

from __future__ import annotations

import sys


class StillpointError(Exception):
    """A user-facing failure: the message says what is wrong and, where it helps, what to do."""


def warn(message: str) -> None:
    """A warning for the user, on stderr: something was accepted that they may not expect."""
    print(f"stillpoint: warning: {message}", file=sys.stderr)
