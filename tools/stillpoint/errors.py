"""The one exception base of the Python tools; the CLI turns it into a message and an exit code."""


class StillpointError(Exception):
    """A user-facing failure: the message says what is wrong and, where it helps, what to do."""
