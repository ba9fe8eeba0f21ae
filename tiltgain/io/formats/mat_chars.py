"""The text of a MAT-file (MAT 5) as UTF-16, the way MATLAB stores its own characters.

:func:`scipy.io.savemat` writes the data of every char array as UTF-8 (``miUTF8``) with the
array's dimensions counting characters (code points). MATLAB reads that, but GNU Octave takes
the character count as a byte count and cuts a non-ASCII text short (``Fahrzeug ä ß 漢字
end`` loads as ``Fahrzeug ä ß 漢``). MATLAB's own characters are UTF-16 code units, so
:func:`utf16_chars` rewrites every char array whose text is not ASCII as UTF-16 data
(``miUTF16``), its dimensions counting UTF-16 code units: the array MATLAB itself would hold,
which MATLAB and Octave (which converts UTF-16 to its UTF-8 strings) read whole. A character
outside the Basic Multilingual Plane (an emoji, a rare CJK ideograph) is a surrogate pair, two
code units, as in MATLAB (``length`` counts it twice). A text of ASCII only is left as savemat
writes it (one byte a character is right for every reader), so files of ASCII text keep
their bytes.

:func:`scipy.io.loadmat` reads ``miUTF16`` text of the Basic Multilingual Plane, but not a
surrogate pair (it takes the dimensions as code points: ``TypeError: buffer is too small``);
:func:`utf8_chars` turns the text back into savemat's form, for tiltgain's own reader
(:func:`~.matlab.read_mat`). Both work on files of the element structure savemat writes
(uncompressed, 1xN char arrays, structs and cells nested), and change nothing else.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import TypeAlias

__all__ = ["utf16_chars", "utf8_chars"]

_MI_INT32, _MI_MATRIX, _MI_UTF8, _MI_UTF16 = 5, 14, 16, 17
_CELL, _STRUCT, _CHAR = 1, 2, 4
_HEADER = 128

_Convert: TypeAlias = Callable[[int, bytes], "tuple[int, bytes, int] | None"]
"""(data type, data) of a char array -> (new type, new data, new length), or None: leave it."""


def utf16_chars(data: bytes) -> bytes:
    """The MAT-file ``data`` with every non-ASCII char array written as UTF-16 (the module
    docstring); ``data`` itself when it has none."""
    return _recode(data, _to_utf16)


def utf8_chars(data: bytes) -> bytes:
    """The MAT-file ``data`` with every UTF-16 char array written as UTF-8, dimensions in
    characters (the form :func:`scipy.io.savemat` writes and :func:`scipy.io.loadmat`
    reads); ``data`` itself when it has none."""
    return _recode(data, _to_utf8)


def _to_utf16(kind: int, payload: bytes) -> tuple[int, bytes, int] | None:
    if kind != _MI_UTF8 or payload.isascii():
        return None
    units = payload.decode("utf-8").encode("utf-16-le")
    return _MI_UTF16, units, len(units) // 2


def _to_utf8(kind: int, payload: bytes) -> tuple[int, bytes, int] | None:
    if kind != _MI_UTF16:
        return None
    text = payload.decode("utf-16-le")
    return _MI_UTF8, text.encode("utf-8"), len(text)


def _element(data: bytes, at: int) -> tuple[int, bytes, int]:
    """(type, data, end) of the element at ``at`` (small or regular form)."""
    first = int.from_bytes(data[at:at + 4], "little")
    if first >> 16:
        size = first >> 16
        return first & 0xFFFF, data[at + 4:at + 4 + size], at + 8
    size = int.from_bytes(data[at + 4:at + 8], "little")
    return first, data[at + 8:at + 8 + size], at + 8 + (size + 7) // 8 * 8


def _pack(kind: int, payload: bytes) -> bytes:
    if kind != _MI_MATRIX and len(payload) <= 4:
        return struct.pack("<HH", kind, len(payload)) + payload.ljust(4, b"\0")
    return struct.pack("<II", kind, len(payload)) + payload.ljust(
        (len(payload) + 7) // 8 * 8, b"\0")


def _recode(data: bytes, convert: _Convert) -> bytes:
    return _matrices(data, _HEADER, convert) or data


def _matrices(data: bytes, at: int, convert: _Convert) -> bytes | None:
    """``data`` with the matrices from ``at`` to its end recoded (a file's variables, a
    struct's fields, a cell's items), or None when none changes."""
    parts, changed = [data[:at]], False
    while at < len(data):
        _, payload, end = _element(data, at)
        new = _matrix(payload, convert)
        changed |= new is not None
        parts.append(data[at:end] if new is None else _pack(_MI_MATRIX, new))
        at = end
    return b"".join(parts) if changed else None


def _matrix(payload: bytes, convert: _Convert) -> bytes | None:
    """The array's new payload, or None when nothing in it changes."""
    _, flags, at = _element(payload, 0)
    cls = int.from_bytes(flags[:4], "little") & 0xFF
    dims_at = at
    _, dims, at = _element(payload, at)
    _, _, at = _element(payload, at)                 # the array's name
    if cls == _CHAR:
        kind, text, _ = _element(payload, at)
        recoded = convert(kind, text)
        if recoded is None or len(dims) != 8 or dims[:4] != (1).to_bytes(4, "little"):
            return None                              # not 1xN: left as written
        new_kind, new_text, count = recoded
        return (payload[:dims_at] + _pack(_MI_INT32, struct.pack("<ii", 1, count))
                + payload[dims_at + 16:at] + _pack(new_kind, new_text))
    if cls not in (_CELL, _STRUCT):
        return None
    if cls == _STRUCT:
        _, _, at = _element(payload, at)             # field name length
        _, _, at = _element(payload, at)             # field names
    return _matrices(payload, at, convert)
