"""How a committed table file differs from the file written again: the lines, and in each the
values that differ (what ``tiltgain check`` prints, exact by default; with ``--tolerance`` only
the text beside the numbers).
"""

from __future__ import annotations

import csv
import difflib
import re
from dataclasses import dataclass, replace

from .matlab import mat_lines

__all__ = ["LineDifference", "line_differences", "masked_text", "file_differences"]

@dataclass(frozen=True)
class LineDifference:
    """One line where a committed file and the file written again differ.

    Attributes
    ----------
    line : int
        The line number in the committed file (in the new file for a line only there).
    committed, new : str or None
        The two lines (None: the line is only in the other file).
    values : tuple of (str, str)
        The differing words or numbers of the two lines, committed first.
    where : str
        The row where it can be named (``speed_kmh 30.0`` in a CSV, and for a MAT-file's
        row value), a MAT-file's other entry by its path (``provenance.chain{2}``), else
        empty.
    columns : tuple of str
        The column of each of ``values`` where it can be named (a CSV), else empty.
    """

    line: int
    committed: str | None
    new: str | None
    values: tuple[tuple[str, str], ...] = ()
    where: str = ""
    columns: tuple[str, ...] = ()


_WORD = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?[fFuUlL]*|\w+|\s+|.")


def _word_pairs(a: str, b: str) -> tuple[tuple[str, str], ...]:
    wa, wb = _WORD.findall(a), _WORD.findall(b)
    out = []
    for op, i1, i2, j1, j2 in difflib.SequenceMatcher(None, wa, wb, autojunk=False).get_opcodes():
        if op != "equal":
            out.append(("".join(wa[i1:i2]).strip(), "".join(wb[j1:j2]).strip()))
    return tuple(out)


def _csv_difference(header: list[str], n: int, a: str, b: str) -> LineDifference:
    fa, fb = next(csv.reader([a]), []), next(csv.reader([b]), [])
    if len(fa) != len(header) or len(fb) != len(header):
        return LineDifference(n, a, b, _word_pairs(a, b))
    cols = [(h, x, y) for h, x, y in zip(header, fa, fb, strict=True) if x != y]
    row = f"speed_kmh {fa[0]}" if header and header[0] == "speed_kmh" else f"row {fa[0]}"
    return LineDifference(n, a, b, tuple((x, y) for _, x, y in cols), row,
                          tuple(h for h, _, _ in cols))


def _first_cell(line: str) -> str:
    return next(csv.reader([line]), [""])[0] if line else ""


def _rows_by_speed(a: list[str], b: list[str], header: list[str],
                   blocks: list[tuple[str, int, int, int, int]]) -> list[LineDifference]:
    """The differing lines of a CSV keyed by speed (first column ``speed_kmh``): a committed
    row is compared with the new row of the same speed only, never with the row at its
    position; a row whose speed the other table lacks is only in that table (a breakpoint
    added or removed). In line order."""
    gone = [i for _, i1, i2, _, _ in blocks for i in range(i1, i2)]
    came = [j for _, _, _, j1, j2 in blocks for j in range(j1, j2)]
    new_rows: dict[str, int] = {}
    for j in came:
        if j > 0:
            new_rows.setdefault(_first_cell(b[j]), j)
    out: list[LineDifference] = []
    paired: set[int] = set()
    for i in gone:
        other = (0 if 0 in came else None) if i == 0 else new_rows.get(_first_cell(a[i]))
        if other is None or other in paired:
            out.append(LineDifference(i + 1, a[i], None))
            continue
        paired.add(other)
        out.append(_csv_difference(header, i + 1, a[i], b[other]) if i > 0
                   else LineDifference(1, a[0], b[0], _word_pairs(a[0], b[0])))
    out += [LineDifference(j + 1, None, b[j]) for j in came if j not in paired]
    return sorted(out, key=lambda d: d.line)


def line_differences(committed: str, new: str, name: str = "") -> list[LineDifference]:
    """Every line where ``committed`` and ``new`` differ, in order, with the differing words
    or numbers of each (a CSV's also with their column and row; a CSV keyed by speed compares
    rows of the same speed only, :func:`_rows_by_speed`). Line endings count: a file with CRLF
    differs on every line."""
    a, b = committed.split("\n"), new.split("\n")
    header = next(csv.reader([b[0]]), []) if name.endswith(".csv") and b else None
    out: list[LineDifference] = []
    matcher = difflib.SequenceMatcher(None, a, b, autojunk=False)
    if header and header[0] == "speed_kmh":
        return _rows_by_speed(a, b, header, [o for o in matcher.get_opcodes()
                                             if o[0] != "equal"])
    for op, i1, i2, j1, j2 in matcher.get_opcodes():
        if op == "equal":
            continue
        pairs = list(zip(range(i1, i2), range(j1, j2), strict=False))
        for i, j in pairs:
            if header is not None and i > 0 and j > 0:
                out.append(_csv_difference(header, i + 1, a[i], b[j]))
            else:
                out.append(LineDifference(i + 1, a[i], b[j], _word_pairs(a[i], b[j])))
        for i in range(i1 + len(pairs), i2):
            out.append(LineDifference(i + 1, a[i], None))
        for j in range(j1 + len(pairs), j2):
            out.append(LineDifference(j + 1, None, b[j]))
    return out


def masked_text(text: str) -> list[str]:
    """The lines of a text with every number replaced by ``#`` and the lines naming the tool
    version, a digest or the overrides left out: what ``check --tolerance`` compares beside
    the values (a change of code or layout)."""
    out = []
    for line in text.splitlines():
        if "sha256" in line or "tiltgain " in line or "overrides" in line or "VERSION" in line:
            continue
        out.append(re.sub(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", "#", line))
    return out


_ROW = re.compile(r"(?!provenance\.)[\w.]+[({](\d+)[)}]")
"""A MAT-file entry of the table's row i (``schedule.K_dtheta(3)``, ``schedule.status{3}``,
``K_dtheta.Table.Value(3)``); the provenance's lists are not rows."""


def _row_speeds(lines: list[str]) -> dict[str, str]:
    """Row number -> speed [km/h] of a MAT-file's rows (``schedule.speed_kmh(i)``)."""
    out = {}
    for line in lines:
        path, _, value = line.partition(" = ")
        if path.startswith("schedule.speed_kmh(") and path.endswith(")"):
            out[path[len("schedule.speed_kmh("):-1]] = value
    return out


def _named(d: LineDifference, speeds: dict[str, str]) -> LineDifference:
    """A difference of two :func:`~.matlab.mat_lines` lines of one variable, named by it:
    a row's value at its speed (``speed_kmh 30.0``, as a CSV row), any other entry by its
    path (``provenance.chain{2}``)."""
    if d.committed is None or d.new is None:
        return d
    path, _, a = d.committed.partition(" = ")
    other, _, b = d.new.partition(" = ")
    if path != other or not a or not b:
        return d
    row = _ROW.fullmatch(path)
    if row and row.group(1) in speeds:
        return replace(d, values=((a, b),), where=f"speed_kmh {speeds[row.group(1)]}",
                       columns=(path,))
    return replace(d, values=((a, b),), where=path, columns=("value",))


def file_differences(committed: str | bytes, new: str | bytes, name: str,
                     tolerance: bool = False) -> list[LineDifference]:
    """How a committed file differs from the file written again (empty: it does not).

    Text: every line that differs (:func:`line_differences`); with ``tolerance`` only the
    text beside the numbers (:func:`masked_text`). A MAT-file (bytes) must be the same bytes;
    where it is not, the values that differ are named, one line per value
    (:func:`~.matlab.mat_lines`: ``schedule.K_dtheta(3) = 0.429538``), or the whole file when
    only its bytes differ; with ``tolerance`` only its layout (the names, types and sizes of
    its variables) is compared, the values by their columns' tolerances.
    """
    if isinstance(committed, bytes) or isinstance(new, bytes):
        a = committed if isinstance(committed, bytes) else committed.encode("utf-8")
        b = new if isinstance(new, bytes) else new.encode("utf-8")
        if a == b:
            return []
        try:
            lines_a, lines_b = mat_lines(a), mat_lines(b)
        except ValueError as exc:
            return [LineDifference(1, f"(not a MAT-file: {exc})", "(the MAT-file tiltgain "
                                   "writes)")]
        if tolerance:
            lines_a = [line for line in lines_a if " = " not in line or "(" not in line]
            lines_b = [line for line in lines_b if " = " not in line or "(" not in line]
            lines_a = [line for line in lines_a if not line.startswith(("provenance.",
                                                                        "header"))]
            lines_b = [line for line in lines_b if not line.startswith(("provenance.",
                                                                        "header"))]
        speeds = {**_row_speeds(lines_b), **_row_speeds(lines_a)}
        found = [_named(d, speeds) for d in line_differences("\n".join(lines_a),
                                                             "\n".join(lines_b), name)]
        if found or tolerance:
            return found
        return [LineDifference(1, f"({len(a)} bytes)", f"({len(b)} bytes: the same values, "
                               "other bytes)")]
    if tolerance:
        if masked_text(committed) == masked_text(new):
            return []
        return line_differences("\n".join(masked_text(committed)),
                                "\n".join(masked_text(new)), name)
    if committed != new and committed.replace("\r\n", "\n") == new:   # only the line ends
        return [LineDifference(1, f"(CRLF line ends, {committed.count(chr(13))} of them: a "
                               "checkout with core.autocrlf?)",
                               "(LF line ends, as tiltgain writes)")]
    return line_differences(committed, new, name)
