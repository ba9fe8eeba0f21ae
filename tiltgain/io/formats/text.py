"""The text conventions of every output: canonical numbers, deterministic JSON, escaped text.

**Numbers.** Every number a data file holds is written by :func:`float_text` (CSV, the C
literals through :func:`c_float`, DCM, CDFX, A2L) or, in JSON, rounded by :func:`rounded`:

* 6 significant digits (:data:`SIGNIFICANT_DIGITS`; the C header's reciprocal spacings 9, the
  digits a float32 needs to read back exactly);
* a quantity with an absolute resolution (:data:`RESOLUTIONS`, by the name of its column or
  key: every level in dB, ``*_db``, to 1e-6 dB) is first rounded to that resolution, so
  values below it are written as 0 and rounding noise (1e-10 dB on one machine, -3e-10 on
  another) cannot reach the file;
* always in the form of a float (``10.0``, never ``10``), so that every CSV reader infers the
  same type for a column in every file; no negative zero; never NaN or inf.

Rounding is Python's correctly rounded decimal rounding of the double, so two machines whose
computations agree to the resolution write the same bytes. :func:`number` is the same 6
digits for text a person reads (Markdown, comments, messages).

**Text** from a vehicle file (its ``name``) reaches generated files only through the escapers
here, one per target: :func:`c_comment_text` (C and A2L comments), :func:`c_string` (C string
literals), :func:`a2l_string` (A2L strings), :func:`xml_text` (XML content),
:func:`xml_comment` (XML comments) and :func:`dcm_text` (DCM comments and strings). Each
writes plain printable ASCII (XML keeps printable non-ASCII) and cannot end the construct it is
in. Nothing that varies between runs (time, paths, user) is written.

**Labels** that a CSV holds as a cell (a file's label in compare.csv, a variant's in
study.csv) are written by :func:`csv_label`: unquoted, with nothing a reader could split, quote
or comment on.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ...errors import ModelError

__all__ = ["SIGNIFICANT_DIGITS", "RESOLUTIONS", "resolution_for", "number", "float_text",
           "float_column", "rounded", "json_text", "c_float", "c_int", "c_comment_text", "c_string",
           "a2l_string", "xml_text", "xml_comment", "dcm_text", "csv_label"]

SIGNIFICANT_DIGITS = 6
"""Significant digits of every number in every data file."""

RESOLUTIONS: dict[str, int] = {"_db": 6}
"""Absolute resolution of a quantity, by the suffix of its column or key name, as decimal
places: ``_db`` (a level in dB) to 1e-6 dB. A name without a listed suffix has none (its 6
significant digits are its resolution). Adding a quantity is one line."""


def resolution_for(name: str | None) -> int | None:
    """The decimal places of ``name``'s absolute resolution (:data:`RESOLUTIONS`), or None."""
    if name:
        for suffix, places in RESOLUTIONS.items():
            if name.endswith(suffix):
                return places
    return None


def _finite(x: float) -> float:
    x = float(x)
    if not math.isfinite(x):
        raise ModelError(f"a non-finite number ({x}) was about to be written to an output "
                         "file; nothing was written")
    return x


def number(x: float) -> str:
    """A float as a person reads it: 6 significant digits, no negative zero (``10``,
    ``0.429538``).

    Raises
    ------
    ModelError
        If ``x`` is not finite: the last line of defence, so that no NaN or inf ever reaches
        an output (the models check their results before this).
    """
    text = f"{_finite(x):.{SIGNIFICANT_DIGITS}g}"
    return "0" if float(text) == 0 else text


def _canonical(x: float, name: str | None, digits: int) -> float:
    x = _finite(x)
    places = resolution_for(name)
    if places is not None:
        x = round(x, places)
    x = float(f"{x:.{digits}g}")
    return 0.0 if x == 0 else x


def _float_text(x: float, places: int | None, digits: int) -> str:
    """:func:`float_text` of a finite ``x`` with the resolution ``places`` already looked up.

    Formatting the correctly rounded ``digits``-digit value again gives the same digits, so
    one formatting is enough; only zero (negative zero included) needs its own case.
    """
    if places is not None:
        x = round(x, places)
    if x == 0:
        return "0.0"
    text = f"{x:.{digits}g}"
    if "." not in text and "e" not in text:
        text += ".0"
    return text


def float_text(x: float, name: str | None = None, digits: int = SIGNIFICANT_DIGITS) -> str:
    """A float as every data file writes it: ``digits`` significant digits after the
    resolution of ``name`` (:data:`RESOLUTIONS`), in float form (``10.0``, ``0.429538``,
    ``1e-05``), no negative zero.

    Parameters
    ----------
    x : float
    name : str, optional
        The column or key the value is written under (it decides the resolution).
    digits : int
        Significant digits (6; 9 for a float32 that must read back exactly).
    """
    return _float_text(_finite(x), resolution_for(name), digits)


def float_column(values: Any, name: str | None = None,
                 digits: int = SIGNIFICANT_DIGITS) -> list[str]:
    """:func:`float_text` of every value of a column (a long time series at once).

    Parameters
    ----------
    values : array_like of float
    name : str, optional
        The column's name (it decides the resolution).
    digits : int

    Raises
    ------
    ModelError
        If a value is not finite (as :func:`float_text`).
    """
    array = np.asarray(values, dtype=float)
    if not np.isfinite(array).all():
        _finite(float(array[~np.isfinite(array)][0]))
    places = resolution_for(name)
    return [_float_text(x, places, digits) for x in array.tolist()]


def rounded(x: float, name: str | None = None) -> float:
    """``x`` as the data files write it (:func:`float_text`), as a float: what a JSON output
    holds where the CSV beside it holds :func:`float_text`."""
    return _canonical(x, name, SIGNIFICANT_DIGITS)


def json_text(doc: Any) -> str:
    """Deterministic JSON: numbers as :func:`rounded` (by their key's resolution), two-space
    indent, UTF-8 text.

    A value that has no meaning is written as ``None`` (null) by the writer on purpose; a
    non-finite float is refused (ModelError), so a NaN produced by mistake can never turn
    into a silent null. A float inside a list takes the resolution of the list's key.
    """

    def clean(value: Any, key: str | None) -> Any:
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, dict):
            return {k: clean(v, str(k)) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v, key) for v in value]
        if isinstance(value, float):
            return rounded(value, key)
        return value

    return json.dumps(clean(doc, None), indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def c_float(x: float, name: str | None = None, digits: int = SIGNIFICANT_DIGITS) -> str:
    """A float as a C literal of type float: :func:`float_text` and ``f`` (``10.0f``,
    ``0.429538f``, ``1e-05f``). The one formatter of every floating-point number in every C
    file: always a decimal point or an exponent, so the ``f`` suffix is always valid C."""
    return float_text(x, name, digits) + "f"


def c_int(n: int, unsigned: bool = False, hexadecimal: bool = False) -> str:
    """An integer as a C literal: ``12``, with ``unsigned`` ``12U`` (MISRA C:2012 rule 7.2),
    ``hexadecimal`` ``0x7F800000U`` (unsigned; a 32-bit value is unsigned long where int
    has 16 bits, by C's own rule for hexadecimal constants)."""
    if isinstance(n, bool) or not isinstance(n, int):
        raise TypeError(f"c_int takes an int, got {n!r}")
    if hexadecimal:
        return f"0x{n:08X}U"
    return f"{n}U" if unsigned else str(n)


def _ascii(text: str, keep_non_ascii: bool = False) -> str:
    """Printable characters as they are, others as ``\\uXXXX`` (as text)."""
    out = []
    for ch in text:
        code = ord(ch)
        if 0x20 <= code < 0x7F or (keep_non_ascii and code > 0x9F and ch.isprintable()):
            out.append(ch)
        else:
            out.append(f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}")
    return "".join(out)


def c_comment_text(text: str) -> str:
    """Text for the inside of a C (or A2L) block comment: printable ASCII, no ``*/`` or
    ``/*`` (``*\\/``, ``/\\*``), no trigraph (``??`` is written ``?\\?``), no line break."""
    text = _ascii(text)
    text = text.replace("*/", "*\\/").replace("/*", "/\\*")
    while "??" in text:
        text = text.replace("??", "?\\?")
    return text


def _escaped(text: str, special: str, other: Callable[[str], str]) -> str:
    """Printable ASCII as it is, the ``special`` characters after a backslash, every other
    character as ``other(ch)``."""
    return "".join("\\" + ch if ch in special else ch if 0x20 <= ord(ch) < 0x7F else other(ch)
                   for ch in text)


def c_string(text: str) -> str:
    """The inside of a C string literal: backslash, quote and ``?`` escaped (no trigraph),
    everything but printable ASCII as 3-digit octal escapes of its UTF-8 bytes (octal, not
    hexadecimal: a hexadecimal escape would swallow the digits after it)."""
    return _escaped(text, '\\"?', lambda ch: "".join(f"\\{b:03o}" for b in ch.encode("utf-8")))


def a2l_string(text: str) -> str:
    """The inside of an A2L (ASAP2) string: printable ASCII, backslash and quote escaped
    (``\\\\``, ``\\"``), other characters as ``?`` (ASAP2 strings have no escape for them)."""
    return _escaped(text, '\\"', lambda ch: "?")


def xml_text(text: str) -> str:
    """Text for XML content or an attribute: ``& < > " '`` as entities; characters XML 1.0
    does not allow (control characters, U+FFFE/U+FFFF, surrogates) and other unprintable
    ones as ``\\uXXXX`` (as text)."""
    text = _ascii(text, keep_non_ascii=True)
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;").replace("'", "&apos;"))


def xml_comment(text: str) -> str:
    """Text for the inside of an XML comment: as :func:`xml_text` without entities (a
    comment has none), and no ``--`` (``- -``) or trailing ``-``."""
    text = _ascii(text, keep_non_ascii=True)
    while "--" in text:
        text = text.replace("--", "- -")
    return text + " " if text.endswith("-") else text


def dcm_text(text: str) -> str:
    """Text for a DCM comment line or string: printable ASCII, a double quote written as a
    single one (DCM strings have no escape), other characters as ``\\uXXXX`` (as text)."""
    return _ascii(text).replace('"', "'")


_CSV_SPECIAL = frozenset(',"#')


def csv_label(text: str) -> str:
    """A label as a plain CSV cell: every comma, double quote, ``#``, white space and
    character that is not printable (control, bidirectional and invisible characters) written
    as ``_`` (``my vehicle,2`` -> ``my_vehicle_2``).

    So the cell needs no quoting and every reader splits the row alike: the csv module and
    pandas (which honour quotes) and ``numpy.genfromtxt`` (which knows no quotes and ends a
    line at ``#``) read the same columns.
    """
    return "".join("_" if c in _CSV_SPECIAL or c.isspace() or not c.isprintable() else c
                   for c in text)
