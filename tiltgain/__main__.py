"""``python -m tiltgain`` runs the command line.

CPython (3.11 to at least 3.13) remembers a KeyboardInterrupt that passed through any
``exec()`` or ``eval()`` of a string, even when it was caught afterwards: ``dataclasses`` and
``namedtuple`` build their methods that way while modules are imported. When the run then
ends with ``SystemExit``, ``python -m`` kills itself with SIGINT (status -2) instead of
exiting with the run's code: an interrupt during the imports, caught and reported as exit
130 with its one line, ended as -2. The next ``exec()`` of a string forgets it, so one runs
last. (The ``tiltgain`` console script, a script file, exits through ``sys.exit`` and was
never affected.)
"""

try:
    from .cli import run

    run()
finally:
    exec("")  # noqa: S102 - forgets a caught interrupt (module docstring)
