"""The one domain exception of tiltgain.

Everything that is the user's to fix (a bad vehicle file, an option out of range, a vehicle
whose linear model is unstable) raises a :class:`TiltgainError`. The command-line layer turns it
into a single line on standard error and exit code 2; nothing else in the package prints.
"""

from __future__ import annotations


class TiltgainError(Exception):
    """A problem with the user's input, worded so it can be shown as one line."""


class ConfigError(TiltgainError):
    """A vehicle file (or an override of one) that cannot be used.

    Parameters
    ----------
    source : str
        The file the value came from, or ``"--set"`` / an option name for command-line values.
    key : str
        The dotted key, e.g. ``"lateral.sigma_f"``; empty when the whole file is at fault.
    problem : str
        What is wrong, in words a user can act on.
    """

    def __init__(self, source: str, key: str, problem: str):
        self.source = source
        self.key = key
        self.problem = problem
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {problem}")


class ModelError(TiltgainError):
    """A vehicle whose linear model cannot be used at a requested speed (e.g. an unstable mode)."""
