"""Ctrl-C and SIGTERM at any moment of a run: exit 130, one line, the output folder whole.

The rule (README, docs/outputs.md "Reliability"): an interrupted run exits 130 with the one
"interrupted" line and leaves the previous output folder whole (or the new one, whole, if it
was already published) and no hidden ``.OUT.partial-*`` staging folder. The fast tests here
put the interrupt exactly at the moments that once broke the rule; the slow one interrupts
real sweeps with plots at many moments, to the process and to its process group (as a
terminal's Ctrl-C does), often enough to catch a race that hits one run in three.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tiltgain.io.staging import MANIFEST, staged_output
from tiltgain.io.staging import publish as publish_module
from tiltgain.io.staging.output_folder import file_sha256, read_manifest

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


@pytest.mark.parametrize("where", ["import", "command"])
def test_an_interrupt_caught_after_passing_through_exec_still_exits_130(tmp_path, where):
    """An interrupt that passes through an ``exec()`` of a string (dataclasses build their
    methods so while modules are imported: where an early Ctrl-C lands) and is then caught
    and reported must end ``python -m tiltgain`` with 130, not killed by SIGINT (-2, which
    CPython does after such an interrupt unless the flag it left is cleared)."""
    hook = ("import tiltgain.workflows.vehicle as w\n"
            "def boom(*args, **kwargs):\n"
            "    exec('raise KeyboardInterrupt')\n"
            "w.validate_vehicle = boom\n") if where == "command" else (
            "import builtins\n"
            "real = builtins.__import__\n"
            "def hooked(name, *args, **kwargs):\n"
            "    if name == 'typer':\n"
            "        builtins.__import__ = real\n"
            "        exec('raise KeyboardInterrupt')\n"
            "    return real(name, *args, **kwargs)\n"
            "builtins.__import__ = hooked\n")
    (tmp_path / "sitecustomize.py").write_text(hook, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(tmp_path), *filter(None, [os.environ.get("PYTHONPATH")])])}
    proc = subprocess.run([sys.executable, "-m", "tiltgain", "validate", str(CLEVER)],
                          capture_output=True, text=True, env=env, timeout=120)
    lines = [line for line in proc.stderr.splitlines() if line.startswith("tiltgain:")]
    assert proc.returncode == 130, (proc.returncode, proc.stderr[-400:])
    assert len(lines) == 1 and "interrupted" in lines[0], proc.stderr[-400:]
    assert "Traceback" not in proc.stderr


def _hidden_siblings(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


def _whole(folder: Path) -> dict[str, str]:
    """The folder's files by SHA-256, asserting it is whole: exactly what its manifest
    records, each file with the recorded size and digest."""
    recorded = read_manifest(folder)
    assert recorded is not None, f"{folder} has no manifest"
    names = sorted(p.name for p in folder.iterdir() if p.name != MANIFEST)
    assert names == sorted(recorded), f"{folder}: {names} is not what it records"
    digests = {}
    for name in names:
        size, digest = file_sha256(folder / name)
        assert (size, digest) == (recorded[name]["bytes"], recorded[name]["sha256"]), name
        digests[name] = digest
    return digests


# --------------------------------------------------------------------------------------------
# The moments that broke the rule, reached exactly.


def test_an_interrupt_the_moment_the_staging_folder_appears_removes_it(tmp_path, monkeypatch):
    """The staging folder exists, its mark not yet written: an interrupt there (what a
    harness that signals as soon as it sees the folder hits) leaves nothing behind."""
    (tmp_path / "out").mkdir()

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(publish_module, "open", interrupted, raising=False)
    with pytest.raises(KeyboardInterrupt):
        with staged_output(tmp_path / "out"):
            pytest.fail("the block ran")              # pragma: no cover
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_writers_of_the_staging_folder_are_stopped_before_it_is_removed(tmp_path):
    seen = []
    with pytest.raises(KeyboardInterrupt):
        with staged_output(tmp_path / "out",
                           stop_writers=lambda: seen.append(
                               [p.name for p in tmp_path.iterdir()])) as stage:
            (stage / "schedule.csv").write_text("x")
            raise KeyboardInterrupt
    assert len(seen) == 1 and seen[0][0].startswith(".out.partial-")   # it was still there
    assert list(tmp_path.iterdir()) == []


def test_a_failing_stop_writers_still_removes_the_staging_folder(tmp_path):
    def broken() -> None:
        raise RuntimeError("cannot stop")

    with pytest.raises(RuntimeError, match="cannot stop"):
        with staged_output(tmp_path / "out", stop_writers=broken):
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_while_typer_builds_the_commands_is_exit_130(monkeypatch, capsys):
    """Before the edge's main runs, typer inspects every command's signature (a tenth of a
    second): a Ctrl-C there ends as one during the command does, not as a traceback killed
    by SIGINT."""
    import importlib

    import typer.main

    app_module = importlib.import_module("tiltgain.cli.app")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(typer.main, "get_command", interrupted)
    monkeypatch.setattr(sys, "argv", ["tiltgain", "validate", str(CLEVER)])
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with pytest.raises(SystemExit) as info:
            try:
                app_module.run()
            except KeyboardInterrupt:
                pytest.fail("the interrupt escaped the command line (a traceback, killed by "
                            "SIGINT)")
        # the run has ended: a late signal, while Python shuts down, cannot change its code
        left = [signal.getsignal(sig) for sig in handlers]
    finally:
        for sig, handler in handlers.items():   # this process goes on (pytest)
            signal.signal(sig, handler)
    assert info.value.code == 130
    assert left == [signal.SIG_IGN, signal.SIG_IGN]
    err = capsys.readouterr().err
    assert [line for line in err.splitlines() if line] == [app_module._INTERRUPTED]


def test_a_png_writer_left_by_an_interrupt_lets_the_interrupt_through(tmp_path):
    """An interrupt (or error) inside a PngWriter block goes on as itself: not replaced by
    the writer's complaint that held files have no folder (exit 3 instead of 130), and the
    writer's thread has ended (it writes nothing more) when it does."""
    from tiltgain.plots._canvas import InFolder, PngWriter, new_figure, save_figures

    fig = new_figure(1, 1)
    writer = PngWriter()
    with pytest.raises(KeyboardInterrupt):
        with writer:
            writer.save(fig, InFolder("held.png"))
            raise KeyboardInterrupt
    assert not writer._thread.is_alive()

    def draw_then_interrupt(n: int):
        if n:
            raise KeyboardInterrupt
        return fig

    with pytest.raises(KeyboardInterrupt):
        save_figures([(draw_then_interrupt, (0,), InFolder("a.png"), None),
                      (draw_then_interrupt, (1,), tmp_path / "b.png", None)])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_drawing_children_have_ended_when_the_staging_folder_is_removed(tmp_path, monkeypatch):
    """An interrupt while the sweep waits for its plots: the children that write PNGs into
    the staging folder are ended before it is removed (else one may write a file between the
    removal's listing and its rmdir, and the folder stays)."""
    from tiltgain.plots import worker as worker_module
    from tiltgain.workflows.sweep import write_sweep

    children: list = []
    real_init = worker_module.PlotWorker.__init__

    def init(self, *args, **kwargs):
        real_init(self, *args, **kwargs)
        children.append(self._process)   # it ends its sibling before it ends itself

    import multiprocessing.connection as connection

    parent, real_recv = os.getpid(), connection.Connection.recv

    def recv_interrupted(conn):          # finish() waiting for a child's answer
        if os.getpid() != parent:        # the children read their jobs as they are
            return real_recv(conn)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not list(tmp_path.glob(".out.partial-*/*.png")):
            time.sleep(0.01)             # the children are writing into the staging folder
        raise KeyboardInterrupt          # Ctrl-C while waiting for them

    alive_at_removal: list[bool] = []
    real_rmtree = publish_module.shutil.rmtree

    def rmtree(path, *args, **kwargs):
        alive_at_removal.append(any(p.is_alive() for p in children))
        return real_rmtree(path, *args, **kwargs)

    monkeypatch.setattr(worker_module.PlotWorker, "__init__", init)
    monkeypatch.setattr(connection.Connection, "recv", recv_interrupted)
    monkeypatch.setattr(publish_module.shutil, "rmtree", rmtree)
    with pytest.raises(KeyboardInterrupt):
        write_sweep(CLEVER, tmp_path / "out", formats=("csv",), bode_plots=2)
    assert children and alive_at_removal == [False]
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------
# Real runs, interrupted at many moments.

_MOMENTS = ("appears", "tables", "appears", "plots", "appears", "random")
"""When the signal is sent, run after run: the moment the staging folder appears (every other
run: the moment a harness hits most); once it holds a table; once it holds a plot; a random
time up to 1.5 s after it appears."""
_RUNS = 24


def _wait_for(parent: Path, moment: str, proc: subprocess.Popen, rng: random.Random) -> None:
    prefix = ".out.partial-"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        staged = [p for p in parent.iterdir() if p.name.startswith(prefix)]
        if staged:
            if moment == "appears":
                return
            if moment == "random":
                time.sleep(rng.uniform(0.0, 1.5))
                return
            try:
                names = [p.name for p in staged[0].iterdir()]
            except OSError:
                names = []
            if (moment == "tables" and "schedule.csv" in names) or \
                    (moment == "plots" and any(n.endswith(".png") for n in names)):
                return
        time.sleep(0.002)


@pytest.mark.slow
@pytest.mark.parametrize("to_group", [False, True], ids=["process", "group"])
def test_sweeps_with_plots_interrupted_at_many_moments(tmp_path, to_group):
    """24 sweeps with plots, each signalled (SIGINT) at one of the moments, one folder
    reused as a harness would: every run exits 130 with the one line (or 0 if it finished
    first), the output folder is whole (the previous one, or the new one if it was
    published) and no staging folder is left. A race that breaks one run in three at the
    moment the staging folder appears passes all twelve such runs once in 130 tries (the
    fast test above reaches that moment exactly)."""
    out = tmp_path / "out"
    base = ["sweep", str(CLEVER), "--out", str(out), "--format", "csv,h", "--bode", "3"]
    subprocess.run([sys.executable, "-m", "tiltgain", *base, "--speeds", "30", "-q"],
                   check=True, capture_output=True, timeout=120)
    previous = _whole(out)
    rng = random.Random(20110601)
    codes = []
    for run in range(_RUNS):
        moment = _MOMENTS[run % len(_MOMENTS)]
        speeds = "20,40,60" if run % 2 else "30,50,70"
        proc = subprocess.Popen([sys.executable, "-m", "tiltgain", *base, "--speeds", speeds],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=to_group)
        _wait_for(tmp_path, moment, proc, rng)
        try:
            if to_group:
                os.killpg(proc.pid, signal.SIGINT)
            else:
                proc.send_signal(signal.SIGINT)
        except ProcessLookupError:   # pragma: no cover - it had ended
            pass
        _, err = proc.communicate(timeout=120)
        codes.append(proc.returncode)
        where = f"run {run} ({moment}): exit {proc.returncode}, stderr {err[-400:]!r}"
        lines = [line for line in err.splitlines() if line.startswith("tiltgain:")]
        assert codes[-1] in (0, 130), where
        if codes[-1] == 130:
            assert len(lines) == 1 and "interrupted" in lines[0], where
            assert "Traceback" not in err, where
        now = _whole(out)
        if proc.returncode == 0:                        # it finished first: the new folder
            assert _speeds(out) == speeds, where
        else:                                           # the previous one, or the new one
            assert now == previous or _speeds(out) == speeds, where
        assert _hidden_siblings(tmp_path) == [], where
        previous = now
    assert codes.count(130) >= _RUNS - 4, codes    # the signals came while the runs ran


def _speeds(out: Path) -> str:
    lines = (out / "schedule.csv").read_text().splitlines()[1:]
    return ",".join(f"{float(line.split(',')[0]):g}" for line in lines)
