"""The project's one error type for bad input: every module raises it, the entry points
turn it into one line (``cli.one_line_errors``) and exit code 2."""

from __future__ import annotations


class ConfigError(ValueError):
    """A config value, file or command that is not allowed; the message is one line that
    names the key (or file) and what is allowed."""


class RunError(RuntimeError):
    """A run that cannot go on (a dead worker, a full disk, a policy that emits NaN); the
    message is one line that names the process, file or key. Entry points exit with 1."""


class NonFiniteError(RunError):
    """A policy, an update or a state that produced NaN or infinity."""
