"""``python -m tiltgain`` runs the command line."""

from .cli import run

run()
