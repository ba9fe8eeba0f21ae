"""The ``tiltgain`` command line: a thin typer layer over the package's functions.

One module per command (:mod:`.validate`, :mod:`.sweep`, :mod:`.bode`, :mod:`.simulate`,
:mod:`.compare_models`), the options they share (:mod:`.options`), what they print
(:mod:`.report`) and the exit-code table (:mod:`.exit_codes`); :mod:`.app` puts them together.
"""

from __future__ import annotations

from .app import app, run

__all__ = ["app", "run"]
