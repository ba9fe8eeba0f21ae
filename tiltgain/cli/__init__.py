"""The ``tiltgain`` command line: a thin typer layer over :mod:`tiltgain.workflows`.

One module per command (:mod:`.validate`, :mod:`.show`, :mod:`.sweep`, :mod:`.bode`,
:mod:`.simulate`, :mod:`.compare_models`, :mod:`.compare`, :mod:`.check`,
:mod:`.sensitivity`, :mod:`.study`): each parses its options, calls one workflow function and
reports. The options several commands share are declared once (:mod:`.options`), what they
print is in :mod:`.report`, progress on a terminal in :mod:`.progress`, the exit-code table in
:mod:`.exit_codes`; :mod:`.app` puts them together and turns every error into one line and
its exit code.

:func:`run` (the console script) imports :mod:`.app` itself, so that a Ctrl-C while the
command line is still being imported (typer, click: a few tenths of a second) ends with the
one-line message and exit 130 like one during the command, not with a traceback.
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["app", "run"]

_INTERRUPTED_AT_START = "tiltgain: interrupted (before the command started; nothing was written)"


def _app_module() -> Any:
    import importlib

    return importlib.import_module(f"{__name__}.app")


def run() -> None:
    """The ``tiltgain`` console script: :func:`tiltgain.cli.app.run`."""
    try:
        module = _app_module()
    except KeyboardInterrupt:
        print(_INTERRUPTED_AT_START, file=sys.stderr)
        raise SystemExit(130) from None
    globals()["app"] = module.app     # the Typer app, as ``from .app import app`` gave
    module.run()


def __getattr__(name: str) -> Any:
    if name in ("app", "progress"):
        import importlib

        module = _app_module()
        globals()["app"] = module.app     # the Typer app, not the module
        return module.app if name == "app" else importlib.import_module(".progress", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
