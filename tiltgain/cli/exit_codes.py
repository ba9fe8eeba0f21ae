"""The exit codes of every ``tiltgain`` command: one table, here and in the README.

====  =========================================================================================
code  meaning
====  =========================================================================================
0     success
1     the run completed but failed what it was asked to meet (``--strict``; ``check``)
2     bad input: a file, a key, an option, an output folder or the environment (an
      environment variable, an optional package, a scheduler); one line names it
3     a model or solver failure, or an internal error; one line names what failed
130   interrupted (Ctrl-C, or SIGTERM); the output folder is whole: the previous one, or
      the new one if the interrupt came while it was being published
====  =========================================================================================

A reader that closes standard output early changes no code (:mod:`.stdout`); a standard
output that cannot be written is 2.

No command prints a traceback unless asked to with ``tiltgain --debug`` or the environment
variable ``TILTGAIN_DEBUG=1``.
"""

from __future__ import annotations

from enum import IntEnum

from ..errors import InputError, ModelError

__all__ = ["ExitCode", "exit_code_for"]


class ExitCode(IntEnum):
    """Exit status of a ``tiltgain`` process."""

    OK = 0
    NOT_MET = 1
    BAD_INPUT = 2
    FAILURE = 3
    INTERRUPTED = 130


def exit_code_for(error: BaseException) -> ExitCode:
    """The exit code of an exception that reached the command line: every
    :class:`~tiltgain.errors.InputError` (``ConfigError``, ``OutputError``,
    ``EnvironmentSetupError``) is bad input, every :class:`~tiltgain.errors.ModelError` a
    failure."""
    if isinstance(error, InputError):
        return ExitCode.BAD_INPUT
    if isinstance(error, ModelError):
        return ExitCode.FAILURE
    if isinstance(error, KeyboardInterrupt):
        return ExitCode.INTERRUPTED
    return ExitCode.FAILURE
