"""Drawing in a child process, PNG encoding on a thread, and what the commands import."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tiltgain import load_config
from tiltgain.design.bode import bode_data, with_dtc
from tiltgain.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"


@pytest.fixture(scope="module")
def sweep_data():
    from tiltgain import sweep

    cfg = load_config(CLEVER)
    schedule = sweep(cfg)
    items = [(with_dtc(cfg, bode_data(cfg, row.speed_ms, (0.0, row.K_dtheta))),
              f"{row.speed_kmh:g} km/h ({row.status})") for row in schedule.rows[:3]]
    return schedule, items


def _draw_all(worker, folder: Path, schedule, items) -> dict[str, bytes]:
    from tiltgain.plots import save_bode_series, save_figures, schedule_figure

    folder.mkdir()
    worker.submit(save_figures, [(schedule_figure, (schedule,), folder / "schedule.png",
                                  {"Source": "test"})])
    worker.submit(save_bode_series, items, [(folder / f"{k}.png", {"k": str(k)})
                                            for k in range(len(items))], "the same on all")
    worker.finish()
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.slow
def test_the_child_process_writes_the_same_bytes_as_one_process(sweep_data, tmp_path,
                                                                 monkeypatch):
    from tiltgain.plots.worker import PlotWorker, plot_worker

    schedule, items = sweep_data
    forked = PlotWorker()
    monkeypatch.setenv("TILTGAIN_PLOT_WORKER", "0")
    here = plot_worker()
    assert not isinstance(here, PlotWorker)
    a = _draw_all(forked, tmp_path / "a", schedule, items)
    b = _draw_all(here, tmp_path / "b", schedule, items)
    assert a == b and len(a) == 4


@pytest.mark.slow
def test_two_processes_share_the_sweep_and_write_the_same_bytes(sweep_data, tmp_path,
                                                               monkeypatch):
    from tiltgain.plots import submit_sweep_figures
    from tiltgain.plots.worker import PlotWorker, plot_worker

    schedule, items = sweep_data

    def draw(worker, folder: Path) -> dict[str, bytes]:
        folder.mkdir()
        submit_sweep_figures(worker, schedule, (folder / "schedule.png", None), items,
                             [(folder / f"{k}.png", None) for k in range(len(items))], "sub")
        worker.finish()
        return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}

    two = PlotWorker(2)
    assert two.processes == 2
    monkeypatch.setenv("TILTGAIN_PLOT_WORKER", "0")
    assert draw(two, tmp_path / "two") == draw(plot_worker(2), tmp_path / "one")


@pytest.mark.slow
def test_the_thread_writer_writes_what_savefig_writes(sweep_data, tmp_path):
    from tiltgain.plots import PngWriter, save, schedule_figure

    schedule, _ = sweep_data
    save(schedule_figure(schedule), tmp_path / "direct.png", {"Source": "x"})
    with PngWriter() as png:
        png.save(schedule_figure(schedule), tmp_path / "thread.png", {"Source": "x"})
    assert (tmp_path / "direct.png").read_bytes() == (tmp_path / "thread.png").read_bytes()


@pytest.mark.slow
def test_an_error_in_the_child_is_raised_in_the_parent(sweep_data, tmp_path):
    from tiltgain.plots import save_figures, schedule_figure
    from tiltgain.plots.worker import PlotWorker

    schedule, _ = sweep_data
    worker = PlotWorker()
    worker.submit(save_figures, [(schedule_figure, (schedule,),
                                  tmp_path / "missing" / "schedule.png", None)])
    with pytest.raises(FileNotFoundError):
        worker.finish()


def _imported(*args: str) -> set[str]:
    """Modules a tiltgain process imports (its own and any child's), by ``-X importtime``."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "tiltgain", *args],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return {line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines()
            if line.startswith("import time:")}


@pytest.mark.parametrize("args", [["--help"], ["validate", str(CLEVER)],
                                  ["simulate", "--help"]])
@pytest.mark.slow
def test_help_and_validate_import_neither_matplotlib_nor_scipy_integrate(args):
    modules = _imported(*args)
    assert "matplotlib" not in modules and "scipy.integrate" not in modules, args


@pytest.mark.slow
def test_simulate_and_compare_models_import_no_scipy_integrate(tmp_path):
    man = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"
    modules = _imported("simulate", str(CLEVER), str(man), "--speed", "30", "--gain", "0.4",
                        "--out", str(tmp_path / "s"), "-q", "--no-plots")
    assert not {m for m in modules if m.startswith(("scipy", "matplotlib", "control"))}
    modules = _imported("compare-models", str(CLEVER), "--length", "2", "--out",
                        str(tmp_path / "c"), "-q")
    assert "matplotlib" in modules          # drawn, in the child
    assert not {m for m in modules if m.startswith(("scipy", "control"))}


@pytest.mark.slow
def test_a_figure_drawn_before_its_folder_is_known_is_written_there(sweep_data, tmp_path):
    from tiltgain.plots import save_figures, schedule_figure
    from tiltgain.plots._canvas import InFolder
    from tiltgain.plots.worker import PlotWorker

    schedule, _ = sweep_data
    worker = PlotWorker(2)
    worker.submit(save_figures, [(schedule_figure, (schedule,), InFolder("a.png"), None)],
                  process=1)
    save_figures([(schedule_figure, (schedule,), tmp_path / "direct.png", None)])
    (tmp_path / "late").mkdir()
    worker.finish(tmp_path / "late")
    assert (tmp_path / "late" / "a.png").read_bytes() == (tmp_path / "direct.png").read_bytes()
    worker = PlotWorker()
    worker.submit(save_figures, [(schedule_figure, (schedule,), InFolder("b.png"), None)])
    with pytest.raises(RuntimeError, match="no folder was given for b.png"):
        worker.finish()


@pytest.mark.slow
@pytest.mark.parametrize("args", [
    ["sweep", str(CLEVER)],
    ["compare-models", str(CLEVER), "--length", "4"],
    ["simulate", str(CLEVER), str(ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"),
     "--speed", "30", "--gain", "0.4"]])
def test_commands_draw_the_same_bytes_in_child_processes_as_in_one(tmp_path, args):
    """Whole processes: the children import matplotlib their own (faster) way and share the
    figures; what they write equals what one process draws."""
    import os

    files = {}
    for mode in ("1", "0"):
        out = tmp_path / mode
        subprocess.run([sys.executable, "-m", "tiltgain", *args, "--out", str(out), "-q"],
                       check=True, cwd=tmp_path, timeout=120,
                       env={**os.environ, "TILTGAIN_PLOT_WORKER": mode})
        files[mode] = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
    assert files["1"] == files["0"]
    assert any(name.endswith(".png") for name in files["1"])


@pytest.mark.slow
def test_two_drawing_processes_import_matplotlib_once(tmp_path):
    """The first drawing child imports matplotlib and forks the second once it is warm: a
    sweep with plots (two drawing processes) imports it in one process only."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "tiltgain", "sweep",
                           str(CLEVER), "--out", str(tmp_path / "o"), "-q"],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = [line for line in proc.stderr.splitlines()
             if line.startswith("import time:") and line.rsplit("|", 1)[-1].strip() ==
             "matplotlib"]
    assert len(lines) == 1, lines
    assert len(list((tmp_path / "o").glob("bode_*.png"))) == 12


def _alive(pid: int) -> bool:
    status = Path(f"/proc/{pid}/status")
    try:
        return "zombie" not in status.read_text(errors="replace")
    except OSError:
        return False


def _forked_by(pid: int, timeout: float = 60.0) -> list[int]:
    """The children of ``pid`` once it has some (the drawing child forks its sibling when
    matplotlib is imported)."""
    import time

    path = Path(f"/proc/{pid}/task/{pid}/children")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = [int(p) for p in path.read_text().split()]
        if found:
            return found
        time.sleep(0.02)
    raise AssertionError(f"process {pid} forked no sibling in {timeout} s")


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux's /proc")
def test_closing_the_worker_ends_both_drawing_processes():
    from tiltgain.plots.worker import PlotWorker

    worker = PlotWorker(2)
    first = worker._process.pid
    siblings = _forked_by(first)
    assert len(siblings) == 1 and _alive(siblings[0])
    worker.close()
    assert not _alive(first) and not _alive(siblings[0])


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux's /proc")
def test_the_drawing_processes_end_when_the_parent_closes_its_pipes():
    """The children hold only their own ends of the pipes (the fork copied the parent's, and
    they close them): when the parent closes its ends, both read the end and exit, so no
    wait of the parent for the first child can hang on a sibling still waiting for a job."""
    import os
    import time

    from tiltgain.plots.worker import PlotWorker

    def sockets(pid: int) -> int:
        ends = [os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")]
        return sum(e.startswith("socket:") for e in ends)

    worker = PlotWorker(2)
    try:
        first = worker._process.pid
        sibling = _forked_by(first)[0]
        for pid in (first, sibling):   # the copies are closed just after the fork: wait for it
            deadline = time.monotonic() + 10
            while sockets(pid) != 1 and time.monotonic() < deadline:
                time.sleep(0.01)
            assert sockets(pid) == 1, pid   # its own end only
        for conn in worker._conns:
            conn.close()
        worker._process.join(30)
        assert worker._process.exitcode is not None
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and _alive(sibling):
            time.sleep(0.02)
        assert not _alive(sibling)
    finally:
        worker.close()


_KILLED_PARENT = """
import sys, time
from tiltgain.plots.worker import PlotWorker
worker = PlotWorker(2)
print(worker._process.pid, flush=True)
time.sleep(600)
"""


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux's /proc")
def test_drawing_processes_end_when_their_parent_is_killed():
    """SIGKILL on the command (which cannot pass it on): the first drawing child notices, and
    so does the sibling it forked."""
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-c", _KILLED_PARENT], stdout=subprocess.PIPE,
                            text=True)
    first = int(proc.stdout.readline())
    siblings = _forked_by(first)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while (_alive(first) or _alive(siblings[0])) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(first) and not _alive(siblings[0])


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux's /proc")
@pytest.mark.parametrize("which", ["first", "sibling"])
def test_a_drawing_process_killed_is_an_error_of_finish(which):
    import os
    import signal

    from tiltgain.plots.worker import PlotWorker

    worker = PlotWorker(2)
    first = worker._process.pid
    sibling = _forked_by(first)[0]
    os.kill(first if which == "first" else sibling, signal.SIGKILL)
    import time

    with pytest.raises(RuntimeError, match="a drawing process ended unexpectedly"):
        worker.finish()
    deadline = time.monotonic() + 10     # the other one ends as soon as it notices
    while (_alive(first) or _alive(sibling)) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not _alive(first) and not _alive(sibling)


@pytest.mark.slow
def test_sweep_jobs_unpickle_in_a_warm_child_without_importing(sweep_data, tmp_path):
    """``tiltgain sweep`` starts its drawing processes before it imports the model; they import
    matplotlib and ``FIGURE_MODULES`` while it computes. Unpickling the jobs it sends then
    imports no module: the list names every module the jobs' functions and data come from."""
    import pickle

    from tiltgain.cli.sweep import FIGURE_MODULES
    from tiltgain.plots import submit_sweep_figures

    schedule, items = sweep_data
    jobs = []

    class Recorder:
        processes = 2

        def submit(self, func, *args, process=0):
            jobs.append((func, args))

    submit_sweep_figures(Recorder(), schedule, (tmp_path / "schedule.png", {"k": "v"}), items,
                         [(tmp_path / f"{k}.png", None) for k in range(len(items))], "sub")
    assert len(jobs) == 2
    (tmp_path / "jobs.pickle").write_bytes(pickle.dumps(jobs))
    child = (
        "import pickle, sys\n"
        "import tiltgain.cli.app\n"          # the command line, as when the children fork
        "from tiltgain.plots.worker import _warm\n"
        f"_warm({FIGURE_MODULES!r})\n"
        "before = set(sys.modules)\n"
        f"pickle.loads(open({str(tmp_path / 'jobs.pickle')!r}, 'rb').read())\n"
        "print(sorted(set(sys.modules) - before))\n")
    proc = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "[]"


def test_an_input_error_after_the_drawing_processes_started_ends_them(cli, tmp_path):
    """The sweep command starts its drawing processes first: an option refused afterwards
    (exit 2) ends them before the command returns."""
    import multiprocessing

    result = cli("sweep", CLEVER, "--out", tmp_path / "o", "--bode", "many")
    assert result.exit_code == 2 and "--bode" in result.output
    assert multiprocessing.active_children() == []
    assert not (tmp_path / "o").exists()


def test_write_sweep_refuses_a_plotter_without_plots(tmp_path):
    from tiltgain.plots.worker import InProcessPlotter
    from tiltgain.workflows.sweep import write_sweep

    with pytest.raises(ConfigError, match="^plotter: is given with plots=False"):
        write_sweep(CLEVER, tmp_path / "o", plots=False, plotter=InProcessPlotter())
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_write_sweep_draws_with_a_plotter_started_before_and_closes_it(tmp_path, monkeypatch):
    from tiltgain.plots.worker import PlotWorker
    from tiltgain.workflows.sweep import write_sweep

    worker = PlotWorker(2, ("tiltgain.design.sweep", "tiltgain.design.bode"))
    run = write_sweep(CLEVER, tmp_path / "early", bode_plots=2, plotter=worker)
    assert worker._process.exitcode == 0          # finished and joined
    monkeypatch.setenv("TILTGAIN_PLOT_WORKER", "0")
    write_sweep(CLEVER, tmp_path / "here", bode_plots=2)
    assert [n for n in run.written if n.endswith(".png")] == [
        "schedule.png", "bode_010kmh.png", "bode_120kmh.png"]
    for name in run.written:
        assert (tmp_path / "early" / name).read_bytes() == (tmp_path / "here" / name).read_bytes()


@pytest.mark.parametrize("metadata", [None, {"Software": "tiltgain", "Title": "60 km/h"},
                                      {"Comment": "vehicle «Grünweg» — 30 km/h, Kδθ"}])
def test_opaque_pngs_hold_the_pixels_text_and_resolution_pillow_writes(tmp_path, metadata):
    """The opaque writer's own encoding (unfiltered rows) against Pillow's of the same canvas:
    the same pixels, text chunks (Latin-1 as tEXt, other text as iTXt) and dpi."""
    import numpy as np
    from PIL import Image
    from PIL.PngImagePlugin import PngInfo

    from tiltgain.plots._canvas import new_figure, write_png

    fig = new_figure(3.0, 2.0, left=0.2, bottom=0.2)
    ax = fig.add_subplot()
    ax.plot([0, 1, 2], [0, 1, 0.5], color="C1")
    ax.set_title("Kδθ 0.39 rad/rad")
    fig.canvas.draw()
    write_png(fig.canvas, tmp_path / "ours.png", metadata)
    info = PngInfo()
    for key, value in (metadata or {}).items():
        info.add_text(key, value)
    rgba = np.asarray(fig.canvas.buffer_rgba())
    Image.fromarray(rgba).convert("RGB").save(tmp_path / "pillow.png", pnginfo=info,
                                              dpi=(fig.dpi, fig.dpi))
    with Image.open(tmp_path / "ours.png") as ours, Image.open(tmp_path / "pillow.png") as ref:
        ours.load()
        ref.load()
        assert ours.mode == ref.mode == "RGB" and ours.size == ref.size == (330, 220)
        assert np.array_equal(np.asarray(ours), np.asarray(ref))
        assert np.array_equal(np.asarray(ours), rgba[:, :, :3])
        assert ours.text == ref.text == (metadata or {})
        assert ours.info["dpi"] == ref.info["dpi"]
    with Image.open(tmp_path / "ours.png") as again:
        again.verify()                          # the chunks' CRCs


_CLOSED_AT_ONCE = """
import os, signal, sys, time

def interrupt(signum, frame):          # as the command line's SIGTERM handler does
    raise KeyboardInterrupt

signal.signal(signal.SIGTERM, interrupt)
os.register_at_fork(after_in_child=lambda: time.sleep(0.05))   # the child is slow to start
from tiltgain.plots.worker import PlotWorker

me = os.getpid()
for _ in range(5):
    worker = PlotWorker(2)
    time.sleep(0.01)                   # the SIGTERM arrives while the child starts
    worker.close()
print("parent" if os.getpid() == me else "ESCAPED", flush=True)
"""


@pytest.mark.skipif(not hasattr(__import__("signal"), "pthread_sigmask"),
                    reason="needs pthread_sigmask")
def test_drawing_processes_closed_at_once_end_quietly():
    """A command that refuses an option closes the drawing processes it has just started: the
    SIGTERM arrives before the child has its own handlers, so the parent's (which raises
    KeyboardInterrupt) must never run there: no traceback, and no child that goes on running
    the parent's code (fails before: the parent's handler raised KeyboardInterrupt in the
    starting child, here in a fork handler that stands for a slow start; in _serve_first it
    printed a traceback; raised before multiprocessing's try, the child went on as a copy of
    the parent: a pytest run hung so)."""
    proc = subprocess.run([sys.executable, "-c", _CLOSED_AT_ONCE], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0
    assert proc.stdout == "parent\n"
    assert proc.stderr == ""
