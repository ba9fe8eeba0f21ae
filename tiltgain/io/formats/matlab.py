"""MAT-files for MATLAB and Simulink: the look-up table (``schedule.mat``) and the linear
model at a speed (``bode.mat``), written with :func:`scipy.io.savemat` (MAT 5, which MATLAB,
Simulink and GNU Octave load).

``schedule.mat`` holds each gain as a struct in the layout of a ``Simulink.LookupTable``
object for a 1-D Lookup Table block (:data:`LOOKUP_GAINS`)::

    K_dtheta.Table.Value          1xN double   the gain at each breakpoint [rad/rad]
    K_dtheta.Table.Unit / .FieldName / .Description / .DataType
    K_dtheta.Breakpoints.Value    1xN double   the speeds [km/h], strictly increasing
    K_dtheta.Breakpoints.Unit / .FieldName / .Description / .DataType
    K_dtheta.BreakpointsSpecification  'Explicit values'
    K_dtheta.InterpMethod         'Linear point-slope'   (the block's settings that give
    K_dtheta.ExtrapMethod         'Clip'                  the C header's look-up)

with every column of the table in ``schedule`` (``schedule.status`` a cell array of text,
``schedule.status_code`` 0 ok, 1 held, 2 least-rise), the unit of each in ``units`` and the
provenance in ``provenance`` (tool, version, config_sha256, vehicle, overrides, settings, ...;
``tiltgain check`` reads them back). ``docs/outputs.md`` shows how a block is set up from it.
A table of one speed has no MAT-file (:func:`rows_problem`): the look-ups it is for take two
breakpoints or more.

**Same bytes every run.** ``savemat`` writes a 116-byte header text with the date; it is
replaced by :data:`HEADER_TEXT`, and every number is rounded as in every other data file
(:func:`~.text.rounded`), so equal inputs give byte-identical files on every machine
(little-endian, as every machine tiltgain runs on). scipy is imported only in these functions.
"""

from __future__ import annotations

import io
import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ... import __version__
from ...design.sweep import COLUMN_UNITS, COLUMNS, STATUS_CODES, Schedule
from .mat_chars import utf8_chars, utf16_chars
from .provenance import TableSettings, chain_names, overrides_text, settings_text
from .schedule_files import check_decided, summary_line
from .text import rounded

__all__ = ["HEADER_TEXT", "LOOKUP_GAINS", "MATRIX_DIGITS", "MIN_BREAKPOINTS", "rows_problem",
           "mat_bytes", "schedule_mat", "state_space_mat", "read_mat", "mat_lines"]

HEADER_TEXT = "MATLAB 5.0 MAT-file, written by tiltgain (no time stamp: equal inputs, " \
              "equal bytes)"
"""The header text of every MAT-file tiltgain writes (in place of savemat's, which has the
date); padded with spaces to the format's 116 bytes."""

LOOKUP_GAINS = {
    "K_dtheta": "steering gain Kdtheta: front steer per tilt error (eq 58)",
    "K_delta_d": "steer demand gain Kdeltad = delta_d/ayd of the steer demand law",
    "K_theta_d": "tilt demand gain Kthetad = theta_d/ayd (eq 64)",
}
"""The gains written as ``Simulink.LookupTable``-style structs, with their descriptions."""

MIN_BREAKPOINTS = 2
"""Fewest speeds a ``schedule.mat`` holds: the look-ups it is for interpolate between two
breakpoints at least (``interp1`` in MATLAB and GNU Octave refuses one sample point, Octave
with "minimum of 2 points required in each dimension"; a 1-D Lookup Table block of one
breakpoint has no segment to interpolate). docs/outputs.md gives the decision."""

MATRIX_DIGITS = 12
"""Significant digits of the state-space matrices of bode.mat."""

_HEADER_BYTES = 116


def mat_bytes(variables: Mapping[str, Any]) -> bytes:
    """``variables`` as the bytes of a MAT 5 file with the fixed header :data:`HEADER_TEXT`.

    Dicts are structs, lists of text cell arrays, text char arrays (UTF-16 where not ASCII:
    :mod:`.mat_chars`), numbers and 1-D arrays 1xN doubles (``oned_as="row"``); nothing is
    compressed.
    """
    import scipy.io

    buffer = io.BytesIO()
    scipy.io.savemat(buffer, dict(variables), format="5", long_field_names=True,
                     do_compression=False, oned_as="row")
    data = bytearray(utf16_chars(buffer.getvalue()))    # text as MATLAB's (mat_chars)
    header = HEADER_TEXT.encode("ascii").ljust(_HEADER_BYTES, b" ")
    data[:_HEADER_BYTES] = header
    return bytes(data)


def _cell(items: Sequence[str]) -> np.ndarray:
    """Text items as a 1xN cell array (an object array savemat writes as a cell)."""
    out = np.empty((1, len(items)), dtype=object)
    for i, item in enumerate(items):
        out[0, i] = str(item)
    return out


def _vector(values: Sequence[float], name: str) -> np.ndarray:
    return np.array([rounded(float(v), name) for v in values], dtype=float)


def _lookup(schedule: Schedule, name: str, description: str) -> dict[str, Any]:
    speeds = [r.speed_kmh for r in schedule.rows]
    return {
        "Table": {"Value": _vector([getattr(r, name) for r in schedule.rows], name),
                  "Unit": COLUMN_UNITS[name], "FieldName": name, "Description": description,
                  "DataType": "double"},
        "Breakpoints": {"Value": _vector(speeds, "speed_kmh"), "Unit": "km/h",
                        "FieldName": "speed_kmh", "Description": "forward speed",
                        "DataType": "double"},
        "BreakpointsSpecification": "Explicit values",
        "InterpMethod": "Linear point-slope",
        "ExtrapMethod": "Clip",
    }


def _provenance(schedule: Schedule, settings: TableSettings) -> dict[str, Any]:
    c = schedule.config
    statuses: dict[str, int] = {}
    for r in schedule.rows:
        statuses[r.status] = statuses.get(r.status, 0) + 1
    check = None if schedule.check is None else schedule.check.to_dict()
    return {
        "tool": "tiltgain", "version": __version__, "config_sha256": c.digest(),
        "vehicle": c.name, "chain": _cell(chain_names(c)),
        "overrides": overrides_text(dict(c.overrides)),
        "vehicle_sha256": c.vehicle_digest(), "resolved_sha256": c.resolved_digest(),
        "settings": settings_text(settings), "summary": summary_line(schedule),
        "steer_demand": c.vehicle.controller.steer_demand,
        "infeasible_policy": c.sweep.infeasible, "all_ok": float(schedule.all_ok),
        "rows": float(len(schedule.rows)),
        "statuses": {k: float(v) for k, v in sorted(statuses.items())},
        # the check between breakpoints as the JSON files write it (text: a struct would
        # need a field per stretch)
        "between_breakpoints": "null" if check is None else _json(check),
        "feasibility_boundary": _feasibility(schedule),
    }


def _feasibility(schedule: Schedule) -> dict[str, Any]:
    """V* and K* (:meth:`~tiltgain.design.feasibility.FeasibleFrom.to_dict`): the state, the
    tolerance and the text always; ``feasible_from_kmh`` [km/h] and ``feasible_from_K_dtheta``
    [rad/rad] only where V* was found (a MAT-file has no null)."""
    f = schedule.feasible_from
    out: dict[str, Any] = {"state": f.state, "state_code": float(f.state_code),
                           "tolerance_kmh": f.tolerance_kmh, "text": f.text()}
    if f.state == "found":
        assert f.speed_kmh is not None and f.gain is not None
        out.update(feasible_from_kmh=f.speed_kmh, feasible_from_K_dtheta=f.gain)
    return out


def _json(doc: Any) -> str:
    from .text import json_text

    return json_text(doc).strip()


def rows_problem(speeds_kmh: Sequence[float]) -> str | None:
    """Why a table of these speeds [km/h] can have no ``schedule.mat`` (fewer than
    :data:`MIN_BREAKPOINTS`), in words naming the way out; None when it can."""
    if len(speeds_kmh) >= MIN_BREAKPOINTS:
        return None
    at = ", ".join(f"{v:g} km/h" for v in speeds_kmh) or "none"
    return (f"a MAT-file look-up needs at least {MIN_BREAKPOINTS} speeds (MATLAB's and "
            f"Octave's interp1 and Simulink's 1-D Lookup Table interpolate between "
            f"breakpoints) and the table has {len(speeds_kmh)} ({at}, --speeds or "
            "sweep.speeds): give more speeds, or leave mat out of --format")


def schedule_mat(schedule: Schedule, settings: TableSettings | None = None) -> bytes:
    """``schedule.mat``: the look-up table for MATLAB and Simulink (the module docstring).

    Raises
    ------
    ValueError
        If some row is undecided, or the table has fewer than :data:`MIN_BREAKPOINTS` rows
        (:func:`rows_problem`).
    """
    check_decided(schedule)
    problem = rows_problem([r.speed_kmh for r in schedule.rows])
    if problem:
        raise ValueError(problem)
    s = settings or TableSettings()
    table: dict[str, Any] = {}
    for name in COLUMNS:
        if name == "status":
            table["status"] = _cell([r.status for r in schedule.rows])
            table["status_code"] = np.array([float(STATUS_CODES[r.status])
                                             for r in schedule.rows])
        else:
            table[name] = _vector([getattr(r, name) for r in schedule.rows], name)
    units = {name: COLUMN_UNITS.get(name, "") for name in table}
    units["status_code"] = "0 ok, 1 held, 2 least-rise"
    variables: dict[str, Any] = {name: _lookup(schedule, name, text)
                                 for name, text in LOOKUP_GAINS.items()}
    variables.update(schedule=table, units=units, provenance=_provenance(schedule, s))
    return mat_bytes(variables)


def state_space_mat(systems: Mapping[str, Mapping[str, Any]],
                    provenance: Mapping[str, Any]) -> bytes:
    """A MAT-file of state-space systems: each ``{name: {"A", "B", "C", "D", "StateName",
    "InputName", "OutputName", ...}}`` a struct (``ss(s.A, s.B, s.C, s.D, 'StateName',
    s.StateName, ...)`` in MATLAB), and ``provenance``.

    Matrices are written as 2-D doubles rounded to :data:`MATRIX_DIGITS` significant digits
    (the model to far beyond its parameters' accuracy, and last-bit noise of another
    machine's arithmetic does not reach the file); lists of text as cell arrays.
    """
    def struct(body: Mapping[str, Any]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in body.items():
            if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
                out[key] = _cell(list(value))
            elif isinstance(value, np.ndarray):
                matrix = np.atleast_2d(np.asarray(value, dtype=float))
                out[key] = np.array([[_significant(x) for x in r] for r in matrix],
                                    dtype=float).reshape(matrix.shape)
            elif isinstance(value, (int, float)) and not isinstance(value, bool):
                out[key] = _significant(float(value))
            else:
                out[key] = value
        return out

    variables = {name: struct(system) for name, system in systems.items()}
    variables["provenance"] = struct(provenance)
    return mat_bytes(variables)


def _significant(x: float) -> float:
    if not np.isfinite(x):
        rounded(x)                       # raises: no NaN or inf reaches a file
    value = float(f"{x:.{MATRIX_DIGITS}g}")
    return 0.0 if value == 0 else value


def read_mat(data: bytes) -> dict[str, Any]:
    """A MAT-file's variables as plain Python: structs as dicts, cell arrays of text as
    lists, char arrays as str, numeric arrays as ndarray (a 1xN vector as shape (N,), a
    1x1 as float). Raises ValueError when the bytes are not a MAT-file."""
    import scipy.io

    try:
        _check_mat5(data)
    except ValueError as exc:
        raise ValueError(f"not a MAT-file tiltgain writes: {exc}") from None
    try:
        raw = scipy.io.loadmat(io.BytesIO(utf8_chars(data)), simplify_cells=True,
                               mat_dtype=True)
    except Exception as exc:  # noqa: BLE001 - scipy raises many kinds on a broken file
        raise ValueError(f"not a MAT-file scipy can read ({type(exc).__name__}: "
                         f"{str(exc)[:120]})") from None
    return {k: _plain(v) for k, v in raw.items() if not k.startswith("__")}


# Element types of MAT 5 (miINT8 ... miUTF32) and their item sizes; miMATRIX is 14.
_MI_SIZES = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 9: 8, 12: 8, 13: 8, 16: 1, 17: 2, 18: 4}
_MI_MATRIX = 14
_CLASSES = {1: "cell", 2: "struct", 4: "char", 6: "double"}
"""The array classes tiltgain writes (mxCELL, mxSTRUCT, mxCHAR, mxDOUBLE)."""
_MAX_DEPTH = 16


def _check_mat5(data: bytes) -> None:
    """Refuse (ValueError) a MAT 5 file whose element structure is not consistent: every
    element within its parent, every array's data the size its dimensions give, of the
    classes tiltgain writes, uncompressed. scipy's reader trusts those sizes and can crash
    the process (a segmentation fault) on a file with one byte changed, so a hand-edited or
    truncated file is refused here first."""
    if len(data) < 128 or data[126:128] != b"IM" or data[124:126] != b"\x00\x01":
        raise ValueError("no little-endian MAT 5 header")

    def u32(at: int) -> int:
        return int.from_bytes(data[at:at + 4], "little")

    def tag(at: int, end: int) -> tuple[int, int, int]:
        """(type, nbytes, start of data) of the element at ``at``; checked to end by ``end``."""
        if at + 8 > end:
            raise ValueError(f"truncated at byte {at}")
        first = u32(at)
        if first >> 16:                             # the small element format
            kind, size, start = first & 0xFFFF, first >> 16, at + 4
            if size > 4:
                raise ValueError(f"a malformed element at byte {at}")
        else:
            kind, size, start = first, u32(at + 4), at + 8
        if start + size > end:
            raise ValueError(f"an element at byte {at} runs past its end")
        return kind, size, start

    def skip(at: int, size: int, start: int) -> int:
        return start + (size + 7) // 8 * 8 if start == at + 8 else at + 8

    def sub(at: int, end: int, kind: int, what: str) -> tuple[int, int, int]:
        got, size, start = tag(at, end)
        if got != kind:
            raise ValueError(f"{what} at byte {at} is of type {got}, not {kind}")
        return size, start, skip(at, size, start)

    def matrix(at: int, end: int, depth: int) -> None:
        if depth > _MAX_DEPTH:
            raise ValueError("nested too deeply")
        flags_size, flags_at, at = sub(at, end, 6, "array flags")
        if flags_size != 8:
            raise ValueError(f"array flags at byte {flags_at} are not 8 bytes")
        flags = u32(flags_at)
        cls = flags & 0xFF
        if cls not in _CLASSES or flags & 0x0800:       # complex: tiltgain writes none
            raise ValueError(f"an array of class {cls} at byte {flags_at}, not one tiltgain "
                             "writes")
        dims_size, dims_at, at = sub(at, end, 5, "dimensions")
        if dims_size < 8 or dims_size % 4:
            raise ValueError(f"dimensions at byte {dims_at} are malformed")
        count = 1
        for i in range(dims_size // 4):
            dim = int.from_bytes(data[dims_at + 4 * i:dims_at + 4 * i + 4], "little",
                                 signed=True)
            if dim < 0:
                raise ValueError(f"a negative dimension at byte {dims_at}")
            count *= dim
        if count > len(data):
            raise ValueError(f"dimensions at byte {dims_at} larger than the file")
        _, _, at = sub(at, end, 1, "array name")
        if _CLASSES[cls] == "cell":
            for _ in range(count):
                at = element(at, end, depth + 1)
        elif _CLASSES[cls] == "struct":
            length_size, length_at, at = sub(at, end, 5, "field name length")
            width = u32(length_at)
            if length_size != 4 or not 0 < width <= 64:
                raise ValueError(f"a struct's field name length at byte {length_at} is "
                                 "malformed")
            names_size, _, at = sub(at, end, 1, "field names")
            if names_size % width:
                raise ValueError(f"a struct's field names at byte {at} are malformed")
            for _ in range(count * (names_size // width)):
                at = element(at, end, depth + 1)
        else:
            kind, size, start = tag(at, end)
            utf8 = _CLASSES[cls] == "char" and kind == 16      # UTF-8: 1 to 4 bytes a char
            if kind not in _MI_SIZES or not (count <= size <= 4 * count if utf8
                                             else size == count * _MI_SIZES[kind]):
                raise ValueError(f"the data at byte {at} are not the size of the array's "
                                 "dimensions")
            at = skip(at, size, start)
        if at > end:
            raise ValueError(f"an array at byte {at} runs past its end")

    def element(at: int, end: int, depth: int) -> int:
        kind, size, start = tag(at, end)
        if kind != _MI_MATRIX or start != at + 8:
            raise ValueError(f"an element at byte {at} is of type {kind}, not a matrix "
                             "(or is compressed)")
        matrix(start, start + size, depth)
        return skip(at, size, start)

    at = 128
    while at < len(data):
        at = element(at, len(data), 0)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            return [_plain(v) for v in value.ravel()]
        if value.dtype.kind in "US":
            return str(value)
        if value.ndim == 0:
            return float(value)
        return value
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def mat_lines(data: bytes) -> list[str]:
    """Every value of a MAT-file as one line each, ``path = value`` in file order (a vector
    one line per element, ``schedule.K_dtheta(3) = 0.429538``; numbers in full precision),
    after a line with the header text: what ``tiltgain check`` compares and names when two
    MAT-files differ."""
    lines = [f"header = {data[:_HEADER_BYTES].decode('latin-1').rstrip()}"]

    def walk(path: str, value: Any) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                walk(f"{path}.{key}" if path else key, item)
        elif isinstance(value, list):
            for i, item in enumerate(value, start=1):
                walk(f"{path}{{{i}}}", item)
        elif isinstance(value, np.ndarray):
            shape = "x".join(str(n) for n in value.shape)
            lines.append(f"{path} : {value.dtype} {shape}")
            flat = value.ravel(order="F")
            for i, item in enumerate(flat, start=1):
                lines.append(f"{path}({i}) = {float(item)!r}")
        elif isinstance(value, float):
            lines.append(f"{path} = {value!r}")
        else:
            lines.append(f"{path} = {json.dumps(value, ensure_ascii=False)}")

    walk("", read_mat(data))
    return lines
