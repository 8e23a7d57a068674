"""Exceptions that carry a message meant for the user.

The CLI turns every :class:`SpringblockError` into a one-line message and exit status 2;
anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class SpringblockError(Exception):
    """Base class of the errors a user can cause and fix."""


class ConfigError(SpringblockError, ValueError):
    """An invalid parameter or configuration value.

    Parameters
    ----------
    key:
        The parameter (or configuration key) at fault, as the user wrote it.
    message:
        What is wrong and what is allowed, e.g. ``"must be > 0 Pa, got -3 Pa"``.
    """

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}")


class IncompleteRunError(SpringblockError):
    """A coefficient was asked of a run too short to define it."""


class NumericalError(SpringblockError):
    """The integration went wrong (non-finite values or a runaway). ``result`` holds the run up
    to the last good state, which the run keeps."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result
