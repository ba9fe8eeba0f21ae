"""The ``tiltgain`` application: the commands, the global options and the exit-code edge.

Every exception that reaches the command line is turned here, and only here, into one line
on standard error and an exit code from :mod:`.exit_codes`. Heavy packages (numpy, scipy,
control, matplotlib) are imported inside the commands so that ``tiltgain --help`` stays fast.
"""

from __future__ import annotations

import sys
import traceback
from typing import Annotated, Any, NoReturn

import typer
from typer.core import TyperGroup

from .. import __version__
from ..errors import TiltgainError
from ..switches import switched_on
from . import (
    bode,
    check,
    compare,
    compare_models,
    design_report,
    linearise,
    sensitivity,
    show,
    simulate,
    study,
    sweep,
    tables,
    validate,
)
from .exit_codes import ExitCode, exit_code_for
from .stdout import RunOutput, escape_unencodable

try:  # newer typer (0.29 here) carries its own copy of click and does not install click
    from typer._click import echo
    from typer._click.exceptions import ClickException
    from typer.exceptions import Abort
except ImportError:  # pragma: no cover - older typer runs on click
    from click import ClickException, echo  # type: ignore[assignment]
    from click.exceptions import Abort  # type: ignore[assignment]

__all__ = ["app", "run"]

_DEBUG = {"on": False}


def _debug() -> bool:
    return _DEBUG["on"] or switched_on("TILTGAIN_DEBUG")


_INTERRUPTED = ("tiltgain: interrupted; the output folder is whole: the previous one, or this "
                "run's if the interrupt came after it was published")


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class _Edge(TyperGroup):
    """The click group of the app, whose ``main`` is the exit-code edge of the program."""

    def main(self, args: Any = None, prog_name: Any = None,  # type: ignore[override]
             complete_var: Any = None, standalone_mode: bool = True, **extra: Any) -> Any:
        _DEBUG["on"] = False
        _SAID["interrupted"] = False
        argv = list(sys.argv[1:] if args is None else args)
        end = argv.index("--") if "--" in argv else len(argv)
        if "--debug" in argv[:end]:        # --debug anywhere before "--": before or after
            _DEBUG["on"] = True             # the command name
            argv = [a for a in argv[:end] if a != "--debug"] + argv[end:]
        args = argv
        restore = _terminate_as_interrupt()
        stdout = sys.stdout
        plain = escape_unencodable(sys.stdout, sys.stderr)
        sys.stdout = RunOutput(stdout)
        try:
            result = super().main(args, prog_name, complete_var, standalone_mode=False,
                                  **extra)
            sys.stdout.flush()           # a full standard output fails here, not at exit
        except Abort:
            _interrupted()
        except ClickException as exc:
            if type(exc).__name__ == "NoArgsIsHelpError":   # bare `tiltgain`: the help, as is
                echo(exc.format_message())
                sys.exit(ExitCode.OK)
            where = ""
            ctx = getattr(exc, "ctx", None)
            if ctx is not None:
                where = f" (see {ctx.command_path} --help)"
            echo(f"tiltgain: error: {_one_line(exc.format_message())}{where}", err=True)
            sys.exit(ExitCode.BAD_INPUT)
        except TiltgainError as exc:
            if _debug():
                traceback.print_exc()
            echo(f"tiltgain: error: {_one_line(str(exc))}", err=True)
            sys.exit(exit_code_for(exc))
        except KeyboardInterrupt:
            _interrupted()
        except Exception as exc:  # noqa: BLE001 - the edge: a bug becomes one line and exit 3
            if _debug():
                traceback.print_exc()
            echo(f"tiltgain: internal error: {type(exc).__name__}: "
                 f"{_one_line(str(exc))[:300]} (run with --debug or TILTGAIN_DEBUG=1 "
                 "for the traceback)", err=True)
            sys.exit(ExitCode.FAILURE)
        finally:
            restore()
            _flush_quietly()
            sys.stdout = stdout
            plain()
        if result == ExitCode.INTERRUPTED:  # typer turns KeyboardInterrupt into Exit(130)
            _interrupted()
        sys.exit(result if isinstance(result, int) else ExitCode.OK)


def _flush_quietly() -> None:
    """Flush standard output at the end of a run whatever it ends with: a reader that has
    gone is nothing to report then, and an error was reported already."""
    try:
        sys.stdout.flush()
    except (OSError, TiltgainError):
        pass


def _interrupted() -> NoReturn:
    """End an interrupted run: the one line (once, whatever the number of Ctrl-C), exit 130."""
    if not _SAID["interrupted"]:
        _SAID["interrupted"] = True
        echo(_INTERRUPTED, err=True)
    sys.exit(ExitCode.INTERRUPTED)


_SAID = {"interrupted": False}


def _terminate_as_interrupt() -> Any:
    """SIGTERM (``kill``, a CI runner's cancel) ends a command as Ctrl-C does: the output
    folder is left whole and the staging folder removed, exit 130. Returns what restores the
    previous handler (a no-op off the main thread, where no handler can be set)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    return lambda: signal.signal(signal.SIGTERM, previous)


app = typer.Typer(
    name="tiltgain",
    cls=_Edge,
    help="Gain scheduling of the combined steer-tilt controller (SDTC) of a narrow tilting "
         "vehicle, after Berote, Darling & Plummer (2011). A YAML vehicle file feeds the "
         "paper's linear model; `sweep` finds at each speed the smallest steering gain "
         "Kδθ that keeps |ay/ayd| from rising and writes it as a look-up table.\n\n"
         "Exit codes: 0 success; 1 completed but failed what was asked (--strict, check); 2 bad "
         "input (file, key, option); 3 model or solver failure, or an internal error.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help: units in [brackets] are text, not rich markup
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"tiltgain {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
    debug: Annotated[bool, typer.Option(
        "--debug", help="Show the traceback of an error; also after the command name, or "
                        "TILTGAIN_DEBUG=1.")] = False,
) -> None:
    """Gain scheduling of the SDTC tilt controller (Berote, Darling & Plummer 2011)."""
    if debug:
        _DEBUG["on"] = True


app.command("validate", help=validate.HELP)(validate.command)
app.command("sweep", help=sweep.HELP)(sweep.command)
app.command("bode", help=bode.HELP)(bode.command)
app.command("simulate", help=simulate.HELP)(simulate.command)
app.command("compare-models", help=compare_models.HELP)(compare_models.command)
app.command("linearise", help=linearise.HELP)(linearise.command)
app.command("show", help=show.HELP)(show.command)
app.command("compare", help=compare.HELP)(compare.command)
app.command("check", help=check.HELP)(check.command)
app.command("sensitivity", help=sensitivity.HELP)(sensitivity.command)
app.command("study", help=study.HELP)(study.command)
app.command("report", help=design_report.HELP)(design_report.command)
app.command("tables", help=tables.HELP)(tables.command)


def run() -> None:
    """Console-script entry point: the app, and an interrupt that comes before its edge
    (:meth:`_Edge.main`) is reached, while typer builds the commands from their signatures,
    or after it, while a first interrupt is being reported, ends as one there does.

    Once the command has ended (its exit code decided, its output folder published or left
    as it was), SIGINT and SIGTERM are ignored: a signal in the last milliseconds, while
    Python shuts down, would otherwise end the process killed by it (status -2) instead of
    with the code the run earned.
    """
    try:
        try:
            app(prog_name="tiltgain")
        except KeyboardInterrupt:
            _interrupted()
    except SystemExit:
        _ignore_exit_signals()
        raise


def _ignore_exit_signals() -> None:
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
