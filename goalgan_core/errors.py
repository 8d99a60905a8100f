"""Exceptions for bad user input.

Every error a user can cause (a wrong config value, an unknown env, a malformed maze file, a
corrupt results directory) is one of these. The CLI prints ``str(err)`` on one line and exits
non-zero; the message says what is wrong, the value seen and how to fix it.
"""


class GoalGANError(Exception):
    """Base class of all user-facing errors."""


class ConfigError(GoalGANError, ValueError):
    """A configuration value is unknown, of the wrong type or out of range."""


class MazeFileError(GoalGANError, ValueError):
    """A maze description is malformed (names the file, the line and the problem)."""


class ResultsError(GoalGANError):
    """A run directory cannot be written, resumed or read."""
