"""An output folder of ``sweep``, ``compare`` or ``study`` read back, for its report
(``tiltgain report``).

:func:`read_output_folder` reads the documents the command wrote (schedule.json with its
sidecar schedule.meta.json and robust.json, compare.json, or study.json) and the PNGs beside
them, and
checks that they are tiltgain's; each problem is one line naming the file
(:class:`~tiltgain.errors.ConfigError`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ...errors import ConfigError

__all__ = ["OutputFolder", "read_output_folder", "KINDS"]

KINDS = {"sweep": "schedule.json", "compare": "compare.json", "study": "study.json"}
"""The kind of an output folder by the document that names it."""

_DOCUMENTS = {"sweep": ("schedule.json", "schedule.meta.json", "robust.json"),
              "compare": ("compare.json",), "study": ("study.json",)}
_IMAGES = {"sweep": ("schedule.png", "bode_*kmh.png"), "compare": ("compare_*.png",),
           "study": ("study.png", "checks.png")}

MAX_DOCUMENT_BYTES = 256 * 2 ** 20
"""Largest JSON document read (a study of 10 000 vehicles writes 4.8 MB of study.json)."""


@dataclass(frozen=True)
class OutputFolder:
    """What a command wrote into a folder, as read back.

    Attributes
    ----------
    kind : {"sweep", "compare", "study"}
    documents : dict
        ``{file name: parsed JSON}`` of the documents present.
    images : dict
        ``{file name: PNG bytes}`` of the PNGs present, by name.
    files : tuple of str
        The names of the documents and images read, in order.
    """

    kind: str
    documents: Mapping[str, Any]
    images: Mapping[str, bytes] = field(default_factory=dict)
    files: tuple[str, ...] = ()


def _document(path: Path, text: str) -> Any:
    """A document of the folder, read by the one strict JSON reader
    (:func:`~tiltgain.io.formats.table_values.load_json`: bounded finite numbers, bounded
    nesting, an object), and written by tiltgain."""
    from ..formats.table_values import load_json

    doc = load_json(text, str(path))
    if doc.get("tool") != "tiltgain":
        raise ConfigError(str(path), "tool", "is not a document tiltgain wrote (no "
                                             "\"tool\": \"tiltgain\")")
    return doc


def read_output_folder(folder: str | Path, texts: Mapping[str, str] | None = None
                       ) -> OutputFolder:
    """Read the documents and plots of a ``sweep`` or ``compare`` output folder.

    Parameters
    ----------
    folder : str or Path
        The folder.
    texts : mapping, optional
        ``{file name: text}`` of documents not (yet) in the folder, used in their place (a
        sweep written without ``--format json`` gives its schedule.json text here).

    Raises
    ------
    ConfigError
        The folder does not exist, holds neither schedule.json nor compare.json, or a
        document is not valid JSON written by tiltgain.
    """
    folder = Path(folder)
    texts = dict(texts or {})
    if not folder.is_dir():
        raise ConfigError(str(folder), "", "is not a folder (give the output folder of "
                                           "`tiltgain sweep` or `tiltgain compare`)")
    kinds = [k for k, name in KINDS.items() if name in texts or (folder / name).is_file()]
    if not kinds:
        raise ConfigError(str(folder), "", "holds neither schedule.json (`tiltgain sweep`; "
                                           "its default --format writes it), compare.json "
                                           "(`tiltgain compare`) nor study.json (`tiltgain "
                                           "study`)")
    if len(kinds) > 1:
        raise ConfigError(str(folder), "", f"holds {' and '.join(KINDS[k] for k in kinds)}: "
                                           "not one command's output folder")
    kind = kinds[0]
    documents: dict[str, Any] = {}
    files = []
    for name in _DOCUMENTS[kind]:
        path = folder / name
        if name in texts:
            text = texts[name]
        elif path.is_file():
            if path.stat().st_size > MAX_DOCUMENT_BYTES:
                raise ConfigError(str(path), "", f"is larger than {MAX_DOCUMENT_BYTES} bytes")
            try:
                text = path.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as exc:
                raise ConfigError(str(path), "", f"cannot be read ({exc})") from None
        else:
            continue
        documents[name] = _document(path, text)
        files.append(name)
    images = {}
    for path in sorted(p for pattern in _IMAGES[kind] for p in folder.glob(pattern)):
        data = path.read_bytes()
        if data[:8] == b"\x89PNG\r\n\x1a\n":
            images[path.name] = data
            files.append(path.name)
    return OutputFolder(kind, documents, images, tuple(files))
