"""The ``tiltgain`` command line: a thin typer layer over :mod:`tiltgain.workflows`.

One module per command (:mod:`.validate`, :mod:`.show`, :mod:`.sweep`, :mod:`.bode`,
:mod:`.simulate`, :mod:`.compare_models`, :mod:`.compare`, :mod:`.check`,
:mod:`.sensitivity`, :mod:`.study`): each parses its options, calls one workflow function and
reports. The options several commands share are declared once (:mod:`.options`), what they
print is in :mod:`.report`, progress on a terminal in :mod:`.progress`, the exit-code table in
:mod:`.exit_codes`; :mod:`.app` puts them together and turns every error into one line and
its exit code.
"""

from __future__ import annotations

from .app import app, run

__all__ = ["app", "run"]
