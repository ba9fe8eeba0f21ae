"""The canvas every figure is drawn on, and the PNG writers.

matplotlib is imported here (and in the figure modules) only inside functions, through its
object API (no pyplot, no global state), with the Agg canvas: importing :mod:`tiltgain.plots`
costs nothing until a figure is drawn. PNGs are deterministic: the same figure gives the same
bytes, whether it is encoded here or by :class:`PngWriter` on its thread.
"""

from __future__ import annotations

import contextlib
import io
import struct
import threading
import zlib
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

__all__ = ["DPI", "new_figure", "save", "save_figures", "write_png", "rgb_png_bytes", "padded",
           "PngWriter", "InFolder", "own_writer", "wrapped", "CHAR_WIDTH_EM", "legend_above"]

FigureSpec = tuple[Callable[..., Any], tuple[Any, ...], "str | Path", "dict[str, str] | None"]
"""``(draw, args, path, metadata)``: ``draw(*args)`` makes the figure written to ``path``."""

DPI = 110
"""Resolution of every figure [dots per inch]."""

PNG_LEVEL = 3
"""zlib level of the opaque RGB PNGs (:func:`rgb_png_bytes`): as fast as level 1 here and 5 %
smaller; level 4 takes twice as long."""


def new_figure(width: float, height: float, **margins: float) -> Any:
    """An empty figure of ``width`` × ``height`` inches on an Agg canvas, with fixed margins.

    Fixed margins rather than a layout engine: constrained layout costs more than the drawing
    itself, and these figures have a fixed arrangement.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI)
    fig.subplots_adjust(**margins)
    FigureCanvasAgg(fig)
    return fig


CHAR_WIDTH_EM = 0.56
"""Width of an average character of the figures' font (DejaVu Sans) [em], with margin: what
:func:`wrapped` breaks lines by (tests/test_plot_images.py measures the drawn text)."""


def wrapped(text: str, width_in: float, fontsize: float) -> str:
    """``text`` broken at spaces into lines that fit ``width_in`` inches at ``fontsize``
    points (each line of ``text`` on its own)."""
    import textwrap

    chars = max(20, int(width_in * 72.0 / (fontsize * CHAR_WIDTH_EM)))
    return "\n".join(textwrap.fill(line, chars, break_long_words=False)
                     for line in text.splitlines() or [""])


def legend_above(ax: Any, ncol: int, fontsize: float = 7, expand: bool = True) -> Any:
    """The axes' legend just above it, outside the data (the caller leaves room there)."""
    return ax.legend(fontsize=fontsize, loc="lower left", ncol=ncol, frameon=False,
                     bbox_to_anchor=(0.0, 1.01, 1.0, 0.1) if expand else (0.0, 1.01),
                     mode="expand" if expand else None, borderaxespad=0.0)


def padded(lo: float, hi: float) -> tuple[float, float]:
    """Limits with matplotlib's default 5 % margins (``axes.ymargin``)."""
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(lo), 1.0) * 0.05
    return lo - pad, hi + pad


def _savefig_metadata(metadata: dict[str, str] | None) -> dict[str, str | None]:
    # matplotlib's own ``Software`` entry (its version) is dropped unless given, so that equal
    # inputs give byte-identical files.
    meta: dict[str, str | None] = {"Software": None}
    meta.update(metadata or {})
    return meta


def save(fig: Any, path: str | Path, metadata: dict[str, str] | None = None) -> None:
    """Write a figure as PNG.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
    metadata : dict, optional
        PNG text chunks (e.g. :func:`tiltgain.io.provenance.png_metadata`: tool, version and
        the vehicle file's digest). matplotlib's own ``Software`` entry (its version) is
        dropped unless given here, so that equal inputs give byte-identical files.
    """
    fig.savefig(path, format="png", metadata=_savefig_metadata(metadata))


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def _text_chunk(key: str, value: str) -> bytes:
    """A PNG text chunk: ``tEXt`` where ``value`` is Latin-1, else ``iTXt`` (UTF-8,
    uncompressed, no language), as Pillow's ``PngInfo.add_text`` writes them."""
    name = key.encode("latin-1")
    try:
        return _png_chunk(b"tEXt", name + b"\0" + value.encode("latin-1"))
    except UnicodeEncodeError:
        return _png_chunk(b"iTXt", name + b"\0\0\0\0\0" + value.encode("utf-8"))


def rgb_png_bytes(size: tuple[int, int], rgba: bytes, dpi: float,
                  metadata: dict[str, str] | None) -> bytes:
    """An opaque RGB PNG of the RGBA pixels ``rgba`` (rows from the top, as Agg's
    ``buffer_rgba``) of ``size`` (width, height), alpha dropped, with its resolution and the
    text chunks ``metadata``.

    Every row is stored unfiltered (PNG filter type 0) and deflated at :data:`PNG_LEVEL`:
    Pillow tries four filters on each row, which takes two thirds of its time, and on these
    figures (mostly flat colour) gives a file no smaller. Decoders read the same pixels
    (tests/test_plot_worker.py compares them with Pillow's encoding).
    """
    import numpy as np

    width, height = size
    rows = np.zeros((height, 1 + 3 * width), np.uint8)   # a 0 (no filter) before each row
    rows[:, 1:] = np.frombuffer(rgba, np.uint8).reshape(height, width, 4)[:, :, :3].reshape(
        height, 3 * width)
    per_metre = int(dpi / 0.0254 + 0.5)
    return b"".join([b"\x89PNG\r\n\x1a\n",
                     _png_chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)),
                     _png_chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)),
                     *(_text_chunk(k, v) for k, v in (metadata or {}).items()),
                     _png_chunk(b"IDAT", zlib.compress(rows.data, PNG_LEVEL)),
                     _png_chunk(b"IEND", b"")])


def _rgb_png(size: tuple[int, int], rgba: bytes, dpi: float, path: Any,
             metadata: dict[str, str] | None) -> None:
    data = rgb_png_bytes(size, rgba, dpi, metadata)
    if hasattr(path, "write"):
        path.write(data)
    else:
        with open(path, "wb") as fh:
            fh.write(data)


def write_png(canvas: Any, path: str | Path, metadata: dict[str, str] | None) -> None:
    """The canvas as it is now as an opaque RGB PNG with text chunks ``metadata``."""
    _rgb_png(canvas.get_width_height(), bytes(canvas.buffer_rgba()), canvas.figure.dpi, path,
             metadata)


class InFolder(str):
    """A file name whose folder is not known yet: a :class:`PngWriter` encodes the figure at
    once and writes it into the folder :meth:`PngWriter.set_folder` names (e.g. an output
    folder staged only after the computation that feeds the figure)."""


class PngWriter:
    """Encodes PNGs on one worker thread while the caller draws the next figure.

    Drawing stays on the caller's thread (matplotlib is not thread-safe); what is handed over
    is a copy of the finished canvas, so the figure may be changed at once. zlib releases the
    GIL, so encoding runs beside the drawing. The files are the same bytes as :func:`save`
    and :func:`write_png` write. Use as a context manager: leaving it waits for every file and
    raises the first error of any.
    """

    def __init__(self) -> None:
        self._jobs: list[Callable[[], None]] = []
        self._error: BaseException | None = None
        self._folder: Path | None = None
        self._held: list[tuple[str, bytes]] = []
        self._ready = threading.Condition()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="tiltgain-png", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            with self._ready:
                while not self._jobs and not self._closed:
                    self._ready.wait()
                if not self._jobs:
                    return
                job = self._jobs.pop(0)
            try:
                if self._error is None:
                    job()
            except BaseException as exc:   # handed to the caller by close()
                self._error = exc

    def _submit(self, job: Callable[[], None]) -> None:
        with self._ready:
            self._jobs.append(job)
            self._ready.notify()

    def _emit(self, path: str | Path, encode: Callable[[Any], None]) -> None:
        """On the thread: encode into ``path``, or hold the bytes of an :class:`InFolder`
        name until the folder is known."""
        if not isinstance(path, InFolder):
            encode(path)
        elif self._folder is not None:
            encode(self._folder / path)
        else:
            buffer = io.BytesIO()
            encode(buffer)
            self._held.append((path, buffer.getvalue()))

    def set_folder(self, folder: str | Path) -> None:
        """Where :class:`InFolder` names go: those held are written, later ones at once."""
        def job() -> None:
            self._folder = Path(folder)
            for name, data in self._held:
                (self._folder / name).write_bytes(data)
            self._held = []

        self._submit(job)

    def save(self, fig: Any, path: str | Path, metadata: dict[str, str] | None = None) -> None:
        """As :func:`save`: draws now, encodes on the thread."""
        from matplotlib.image import imsave

        canvas = fig.canvas
        canvas.draw()
        pixels = memoryview(bytes(canvas.buffer_rgba())).cast(
            "B", (*reversed(canvas.get_width_height()), 4))
        meta: Any = _savefig_metadata(metadata)      # None drops matplotlib's entry
        dpi = fig.dpi
        self._submit(lambda: self._emit(path, lambda out: imsave(
            out, pixels, format="png", origin="upper", dpi=dpi, metadata=meta)))

    def write(self, canvas: Any, path: str | Path, metadata: dict[str, str] | None) -> None:
        """As :func:`write_png`: copies the canvas now, encodes on the thread."""
        size, rgba, dpi = canvas.get_width_height(), bytes(canvas.buffer_rgba()), canvas.figure.dpi
        self._submit(lambda: self._emit(path, lambda out: _rgb_png(size, rgba, dpi, out,
                                                                     metadata)))

    def close(self) -> None:
        """Wait for every file; raise the first error of any."""
        with self._ready:
            self._closed = True
            self._ready.notify()
        self._thread.join()
        if self._error is not None:
            raise self._error
        if self._held:
            raise RuntimeError(f"no folder was given for {', '.join(n for n, _ in self._held)}")

    def abandon(self) -> None:
        """Drop the files not begun, wait for the one being written, raise nothing: after an
        error or an interrupt of the caller, whose exception goes on (not this writer's
        errors, nor the complaint that held files have no folder), and which must know that
        nothing writes into its folder any more before it removes it."""
        with self._ready:
            self._jobs.clear()
            self._closed = True
            self._ready.notify()
        self._thread.join()

    def __enter__(self) -> PngWriter:
        return self

    def __exit__(self, kind: type[BaseException] | None, *exc: object) -> None:
        if kind is None:
            self.close()
        else:
            self.abandon()


def save_figures(specs: Iterable[FigureSpec], opaque: bool = False,
                 png: PngWriter | None = None) -> None:
    """Draw each figure and write it, encoding on a :class:`PngWriter`.

    Parameters
    ----------
    specs : iterable of (draw, args, path, metadata)
        ``draw(*args)`` returns the figure to write to ``path`` with PNG text ``metadata``.
    opaque : bool
        Write opaque RGB PNGs as :func:`write_png` does (zlib level :data:`PNG_LEVEL`, faster
        to encode) instead of the RGBA PNGs of :func:`save`.
    png : PngWriter, optional
        The writer to use (its caller closes it); a new one, closed on return, by default.
    """
    with own_writer(png) as writer:
        for draw, args, path, metadata in specs:
            fig = draw(*args)
            if opaque:
                fig.canvas.draw()
                writer.write(fig.canvas, path, metadata)
            else:
                writer.save(fig, path, metadata)


@contextlib.contextmanager
def own_writer(png: PngWriter | None) -> Iterator[PngWriter]:
    """``png`` (its caller closes it), or a new writer, closed on leaving (abandoned on an
    exception, which goes on)."""
    if png is not None:
        yield png
        return
    with PngWriter() as writer:
        yield writer
