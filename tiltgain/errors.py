"""The one domain exception family of tiltgain.

Every failure the package foresees raises a :class:`TiltgainError` worded as one line. Its two
branches are the two kinds of failure a user meets, and the command line turns each into its
exit code (the table is in :mod:`tiltgain.cli.exit_codes`):

- :class:`InputError`: the input is at fault. Exit code 2. Its members say which input:
  :class:`ConfigError` a file (vehicle, manoeuvre, study, schedule, a committed table), an
  option or an override; :class:`OutputError` an output folder or file that cannot be used or
  written; :class:`EnvironmentSetupError` what the command runs in (an environment variable,
  an optional package that is not installed, a cluster that cannot be reached).
- :class:`ModelError` (and :class:`SolverError`): the input was accepted but the model or a
  solver cannot give an answer — an unstable linear model, an integrator that fails. Exit
  code 3.

Nothing in the package prints; the command line is the only place that shows errors.
"""

from __future__ import annotations

__all__ = ["TiltgainError", "InputError", "ConfigError", "OutputError", "EnvironmentSetupError",
           "ModelError", "SolverError", "TimeLimitError"]


class TiltgainError(Exception):
    """A foreseen failure, worded so it can be shown as one line."""


class InputError(TiltgainError):
    """Bad input a user can fix: a file, a key, an option or an output folder."""


class ConfigError(InputError):
    """A file (or an option or override) that cannot be used.

    Parameters
    ----------
    source : str
        The file the value came from (with ``:line`` where known), or ``"--set"`` / an option
        name for command-line values.
    key : str
        The dotted key, e.g. ``"lateral.sigma_f"``; empty when the whole file is at fault.
    problem : str
        What is wrong, in words a user can act on.
    """

    def __init__(self, source: str, key: str, problem: str):
        self.source = _clip(source, 200)
        self.key = _clip(key, 80)
        self.problem = _clip(problem, 500)
        where = f"{self.source}: {self.key}" if self.key else self.source
        super().__init__(f"{where}: {self.problem}")


class OutputError(InputError):
    """An output folder or file that cannot be used or written (``--out``, ``--report``, a
    committed table that ``check --update`` rewrites).

    Parameters
    ----------
    where : str
        The option and the folder or file, e.g. ``"--out results"``, or the file's path.
    problem : str
        What is wrong, e.g. ``"exists and is not a folder"``.
    """

    def __init__(self, where: str, problem: str):
        self.where = _clip(where, 200)
        self.problem = _clip(problem, 500)
        super().__init__(f"{self.where}: {self.problem}")


class EnvironmentSetupError(InputError):
    """What a command runs in cannot be used: an environment variable with a bad value
    (``TILTGAIN_TIME_LIMIT``), an optional package that is not installed (``--scheduler``
    without ``tiltgain[dask]``), a scheduler that cannot be reached. The message names the
    variable or option first."""


def _clip(text: object, limit: int) -> str:
    """One line of at most ``limit`` characters: control characters escaped, long text cut."""
    text = "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii")
                   for ch in str(text)[: 4 * limit])
    return text if len(text) <= limit else text[: limit - 3] + "..."


class ModelError(TiltgainError):
    """A model that cannot be used where it was asked (e.g. an unstable mode at a speed)."""


class SolverError(ModelError):
    """A numerical method that failed (an integrator, a root finder)."""


class TimeLimitError(SolverError):
    """An integration stopped at its wall-clock limit (``TILTGAIN_TIME_LIMIT``, default
    :data:`~tiltgain.nonlinear.limits.TIME_LIMIT_S`): a matter of the machine it ran on (its
    load, the limit set), not of the model, so a study does not keep it as a result."""
