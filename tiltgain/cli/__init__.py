"""The ``tiltgain`` command line: a thin typer layer over :mod:`tiltgain.workflows`.

One module per command (:mod:`.validate`, :mod:`.show`, :mod:`.sweep`, :mod:`.bode`,
:mod:`.simulate`, :mod:`.compare_models`, :mod:`.compare`, :mod:`.check`,
:mod:`.sensitivity`, :mod:`.study`): each parses its options, calls one workflow function and
reports. The options several commands share are declared once (:mod:`.options`), what they
print is in :mod:`.report`, progress on a terminal in :mod:`.progress`, the exit-code table in
:mod:`.exit_codes`, the run's standard output in :mod:`.stdout`; :mod:`.app` puts them
together and turns every error into one line and its exit code.

A Ctrl-C while the command line is still being imported (typer, click: a few tenths of a
second) ends with one line and exit 130 like one during the command, not with a traceback.
"""

from __future__ import annotations

import sys

try:
    from .app import app, run
except KeyboardInterrupt:
    print("tiltgain: interrupted (before the command started; nothing was written)",
          file=sys.stderr)
    raise SystemExit(130) from None

__all__ = ["app", "run"]
