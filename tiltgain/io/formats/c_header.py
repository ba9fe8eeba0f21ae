"""The look-up table as C: a header-only form and a ``.c``/``.h`` pair for calibration tools.

Both forms hold the same tables and the same arithmetic, C99/C11 and C++11/C++17 clean, and
need no hosted header: only ``<stdbool.h>``, ``<stdint.h>`` and ``<float.h>``, which every
freestanding implementation has (no ``<string.h>``, no library call, so ``-ffreestanding
-nostdlib`` builds them). Every C identifier, macro and include guard starts with the C prefix
(``--c-prefix``, by default from the vehicle file's name: ``clever_k_dtheta_at``,
``CLEVER_N``), so that two schedules live in one program. Written below as ``p_``/``P_``:

* breakpoint speeds [km/h] (need not be evenly spaced), the three gains, a per-row status
  (``P_STATUS_*``) and the reciprocal of each breakpoint spacing, so that a look-up
  multiplies and never divides;
* ``P_VERSION``, ``P_CONFIG_SHA256`` (the vehicle file's digest), ``P_OVERRIDES`` (what the
  command line changed) and ``P_TABLE_ID`` (the digest of the table's values, the A2L's EPK)
  as macros;
* a fault policy that does not depend on floating-point comparisons with NaN: the speed's bits
  are read through a union (``__builtin_bit_cast`` in C++ where the compiler has it) and
  tested, so the policy holds under ``-ffast-math``/``-ffinite-math-only``. NaN gives row
  ``P_NAN_ROW`` — by default the last (highest-speed) row, which steers least per unit
  demand; ``+inf`` and speeds above the last breakpoint give the last row; ``-inf`` and
  speeds below the first give the first row.

The interpolation starts from the nearer breakpoint (``a + (b - a)·w`` or ``b - (b - a)·w``,
``w <= 1/2``), which bounds its error to 3 float ULP in general and 2 where neighbouring values
are within a factor 4; at a breakpoint it returns the table's value exactly. It is that of
:meth:`tiltgain.linear.controller.GainTable.at` (in km/h and float rather than m/s and
double).

The header-only form (``schedule.h``) declares everything ``static`` in every translation unit.
The pair (``schedule_cal.h`` + ``schedule_cal.c``) defines the tables once with external
linkage: the gains ``P_CAL_QUALIFIER`` (``const`` by default, ``volatile const`` for
calibration on the target) in the memory section ``P_CAL_SECTION`` names, the speeds, their
reciprocal spacings and the statuses plain ``const`` (fixed: regenerate to change them). The
A2L of :mod:`.calibration` names these symbols. Every number is written by
:func:`~.text.c_float` or :func:`~.text.c_int`; every text from the vehicle file by
:func:`~.text.c_comment_text` or :func:`~.text.c_string`.
"""

from __future__ import annotations

import hashlib

import numpy as np

from ... import __version__
from ...design.feasibility import FEASIBILITY_STATES
from ...design.sweep import STATUS_CODES, Schedule
from .c_lookup import GAIN_ARRAYS, bit_cast_probe, lookup_functions
from .provenance import NAN_ROWS, TableSettings, overrides_text, settings_text
from .schedule_files import check_decided, summary_line
from .text import c_comment_text, c_float, c_int, c_string, float_text

__all__ = ["header_only", "calibration_pair", "GAIN_ARRAYS", "CAL_FILE_NAMES", "NAN_ROWS",
           "table_id", "breakpoints"]

CAL_FILE_NAMES = ("schedule_cal.h", "schedule_cal.c")


def breakpoints(schedule: Schedule) -> list[float]:
    """The breakpoint speeds [km/h] as every table writes them (6 significant digits)."""
    return [float(float_text(r.speed_kmh)) for r in schedule.rows]


def _inverse_spacings(speeds: list[float]) -> list[float]:
    """float32(1 / (v[i+1] - v[i])) of the float32 speeds, computed in double; 0 last."""
    v = [float(np.float32(x)) for x in speeds]
    return [float(np.float32(1.0 / (b - a))) for a, b in zip(v, v[1:], strict=False)] + [0.0]


def table_id(schedule: Schedule) -> str:
    """The table's identity: the first 16 hex digits of the SHA-256 of its values as written
    (speeds, gains, statuses). The C pair's ``P_TABLE_ID`` and ``p_epk`` and the A2L's
    ``EPK`` hold it, so that a calibration tool can tell the data set in the ECU."""
    text = ";".join(",".join([float_text(r.speed_kmh), float_text(r.K_dtheta),
                              float_text(r.K_delta_d), float_text(r.K_theta_d), r.status])
                    for r in schedule.rows)
    return hashlib.sha256(text.encode("ascii")).hexdigest()[:16]


_HELD_K_STAR = (" * Rows (status: ok meets the criterion; held has K*, the gain at the feasibility",
                " * boundary on its side; least-rise has the gain of least worst rise; see",
                " * docs/outputs.md):")
_HELD_ROBUST = (" * Rows (status: ok meets the criterion for every vehicle; held has the common "
                 "gain at",
                 " * the robust feasibility boundary on its side; least-rise has the gain of "
                 "least worst",
                 " * rise; see docs/outputs.md):")


def _comment(schedule: Schedule, form: str, settings: TableSettings) -> list[str]:
    p = settings.c_prefix
    rows = [f" *   {float_text(r.speed_kmh):>7} km/h  K_dtheta {float_text(r.K_dtheta):>9}  "
            f"{r.status}" for r in schedule.rows]
    return [
        f"/* Generated by {c_comment_text(summary_line(schedule))}.",
        f" * settings: {c_comment_text(settings_text(settings))}",
        " * Do not edit: regenerate with `tiltgain sweep`.",
        f" * Form: {form}.",
        " *",
        *(_HELD_K_STAR if schedule.boundaries_searched else _HELD_ROBUST),
        *rows,
        " *",
        *_wrapped(c_comment_text(schedule.feasible_from.text()), " * "),
        " *",
        f" * {p}<gain>_at(speed_kmh) interpolates linearly between breakpoints (uneven",
        " * spacing allowed) from the nearer breakpoint, with precomputed reciprocal spacings:",
        " * no division per call; at a breakpoint it gives the table's value exactly.",
        " * Out of range and faults, decided from the float's bits (no NaN comparisons, so",
        " * the policy holds under -ffast-math):",
        " *   below the first breakpoint, negative or -inf: the first row;",
        " *   above the last breakpoint or +inf: the last row;",
        f" *   NaN: row {p.upper()}NAN_ROW, by default the last row (the highest speed, which",
        f" *   steers least per unit demand); define {p.upper()}NAN_ROW to choose another.",
        f" * {p}speed_is_finite(speed_kmh) is false for NaN and +-inf, for the caller's",
        f" * fault handling; {p}status_at(speed_kmh) is the worst status of the rows a",
        f" * look-up used ({p.upper()}STATUS_*).",
        " * Needs only <stdbool.h>, <stdint.h> and <float.h> (freestanding); MISRA C:2012",
        " * deviations are listed in tiltgain's docs/outputs.md.",
        " */",
    ]


def _wrapped(text: str, lead: str, width: int = 92) -> list[str]:
    """``text`` as comment lines of at most ``width`` characters, each starting with
    ``lead`` (broken at spaces)."""
    import textwrap

    return [lead + line for line in textwrap.wrap(text, width - len(lead),
                                                  break_long_words=False,
                                                  break_on_hyphens=False)]


def _feasibility_macros(schedule: Schedule, P: str) -> list[str]:
    """The feasibility boundary as macros: ``P_FEASIBLE_FROM_STATE`` (one of the
    ``P_FEASIBLE_FROM_<state>`` codes of :data:`FEASIBILITY_STATES`) always,
    ``P_FEASIBLE_FROM_KMH`` (V*) and ``P_FEASIBLE_FROM_K_DTHETA`` (K*) only when V* was
    found, ``P_FEASIBLE_FROM_TOL_KMH``."""
    f = schedule.feasible_from
    lines = _wrapped(
        "Feasibility boundary (docs/outputs.md): V* [km/h], the lowest speed at which some "
        "K_dtheta in 0..k_max meets the criterion, found by bisection on speed to "
        f"{P}FEASIBLE_FROM_TOL_KMH, and K* [rad/rad], the gain there (held rows below V* take "
        f"it). {P}FEASIBLE_FROM_KMH and {P}FEASIBLE_FROM_K_DTHETA are defined only when "
        f"{P}FEASIBLE_FROM_STATE is {P}FEASIBLE_FROM_FOUND.", " * ")
    out = ["/*" + lines[0][2:], *lines[1:-1], lines[-1] + " */"] if len(lines) > 1 \
        else ["/*" + lines[0][2:] + " */"]
    for k, state in enumerate(FEASIBILITY_STATES):
        out.append(f"#define {P}FEASIBLE_FROM_{state.upper().replace('-', '_')} "
                   f"{c_int(k, unsigned=True)}")
    out.append(f"#define {P}FEASIBLE_FROM_STATE {c_int(f.state_code, unsigned=True)}")
    if f.speed_kmh is not None and f.gain is not None:
        out += [f"#define {P}FEASIBLE_FROM_KMH {c_float(f.speed_kmh)}",
                f"#define {P}FEASIBLE_FROM_K_DTHETA {c_float(f.gain)}"]
    out.append(f"#define {P}FEASIBLE_FROM_TOL_KMH {c_float(f.tolerance_kmh)}")
    return out


def _macros(schedule: Schedule, settings: TableSettings) -> list[str]:
    P = settings.c_prefix.upper()
    digest = schedule.config.digest()
    nan_row = settings.nan_row
    n = len(schedule.rows)
    out = [
        "/* IEEE 754 binary32 is what the bit tests and the literals assume. */",
        "#if (FLT_RADIX != 2) || (FLT_MANT_DIG != 24) || (FLT_MAX_EXP != 128)",
        f'#error "{P}: this table needs float to be IEEE 754 binary32"',
        "#endif",
        "",
        f'#define {P}VERSION "{c_string(__version__)}"',
        "/* SHA-256 of the vehicle file's values (before command-line overrides), and its",
        " * first 32 bits for a cheap run-time check. */",
        f'#define {P}CONFIG_SHA256 "{digest}"',
        f"#define {P}CONFIG_SHA256_U32 {c_int(int(digest[:8], 16), hexadecimal=True)}",
        f'#define {P}OVERRIDES "{c_string(overrides_text(schedule.config.overrides))}"',
        "/* Identity of the table's values (the A2L's EPK). */",
        f'#define {P}TABLE_ID "{table_id(schedule)}"',
        "",
        f"#define {P}N {c_int(n)}",
        f"/* Row status codes of {settings.c_prefix}status[]. */",
    ]
    for name, code in STATUS_CODES.items():
        if name != "infeasible":
            out.append(f"#define {P}STATUS_{name.upper().replace('-', '_')} "
                       f"{c_int(code, unsigned=True)}")
    out += [
        "/* 1 when every row met the criterion, 0 when some row is held or least-rise. */",
        f"#define {P}ALL_OK {c_int(1 if schedule.all_ok else 0)}",
        *_feasibility_macros(schedule, P),
        "",
        f"/* Row returned for a NaN speed (written with --nan-row {nan_row}: the "
        f"{'last, highest' if nan_row == 'highest' else 'first, lowest'}-speed row). */",
        f"#ifndef {P}NAN_ROW",
        f"#define {P}NAN_ROW ({P}N - 1)" if nan_row == "highest" else f"#define {P}NAN_ROW 0",
        "#endif",
        f"#if ({P}NAN_ROW) < 0 || ({P}NAN_ROW) >= {P}N",
        f'#error "{P}NAN_ROW must be a row index from 0 to {P}N - 1"',
        "#endif",
        "",
        "/* Fields of an IEEE 754 binary32, for the fault tests on a speed's bits. */",
        f"#define {P}F32_SIGN_ {c_int(0x80000000, hexadecimal=True)}",
        f"#define {P}F32_EXPONENT_ {c_int(0x7F800000, hexadecimal=True)}",
        f"#define {P}F32_FRACTION_ {c_int(0x007FFFFF, hexadecimal=True)}",
        "/* Classes of a speed. */",
        f"#define {P}FINITE_ 0",
        f"#define {P}NAN_ 1",
        f"#define {P}POS_INF_ 2",
        f"#define {P}NEG_INF_ 3",
        "",
    ]
    return out


def _typedef(p: str) -> list[str]:
    return ["/* The float type of the tables (MISRA C:2012 Dir 4.6). */",
            f"typedef float {p}float32_t;", ""]


def _arrays(schedule: Schedule, p: str, fixed: str, cal: str) -> list[str]:
    """Array definitions: ``fixed`` qualifies the speeds, spacings and statuses, ``cal`` the
    gains (``static const`` both in the header-only form)."""
    P = p.upper()
    rows = schedule.rows
    speeds = breakpoints(schedule)
    out = ["/* [km/h] breakpoint speeds, strictly increasing. Fixed: the reciprocal spacings",
           " * below derive from them (regenerate the table to change them). */",
           f"{fixed} {p}float32_t {p}speed_kmh[{P}N] = "
           f"{{{', '.join(c_float(v) for v in speeds)}}};",
           "/* [h/km] 1/(speed[i+1] - speed[i]) as float; the last entry is unused. */",
           f"{fixed} {p}float32_t {p}inv_dspeed_kmh[{P}N] = "
           f"{{{', '.join(c_float(x, digits=9) for x in _inverse_spacings(speeds))}}};",
           f"/* {P}STATUS_* of each row */",
           f"{fixed} uint8_t {p}status[{P}N] = "
           f"{{{', '.join(c_int(STATUS_CODES[r.status], unsigned=True) for r in rows)}}};"]
    for name, attr, unit, what in GAIN_ARRAYS:
        values = ", ".join(c_float(getattr(r, attr)) for r in rows)
        out += [f"/* [{unit}] {what} */", f"{cal} {p}float32_t {p}{name}[{P}N] = {{{values}}};"]
    return out + [""]


def _settings(settings: TableSettings | None, nan_row: str | None) -> TableSettings:
    settings = settings or TableSettings()
    if nan_row is not None:
        from dataclasses import replace

        settings = replace(settings, nan_row=nan_row)
    if settings.nan_row not in NAN_ROWS:
        raise ValueError(f"nan_row must be one of {NAN_ROWS}, got {settings.nan_row!r}")
    return settings


_INCLUDES = ["#include <stdbool.h>", "#include <stdint.h>", "#include <float.h>", ""]


def header_only(schedule: Schedule, settings: TableSettings | None = None, *,
                nan_row: str | None = None) -> str:
    """The table as one C header: static tables and static inline look-ups.

    Parameters
    ----------
    schedule : Schedule
    settings : TableSettings, optional
        The C prefix (``c_prefix``) and the default of ``P_NAN_ROW`` (``nan_row``), and what
        the header records of the rest.
    nan_row : {"highest", "lowest"}, optional
        Replaces ``settings.nan_row``.
    """
    check_decided(schedule)
    settings = _settings(settings, nan_row)
    p = settings.c_prefix
    P = p.upper()
    guard = f"{P}SCHEDULE_H"
    out = [*_comment(schedule, "header only (static tables in every translation unit)",
                     settings),
           f"#ifndef {guard}", f"#define {guard}", "", *_INCLUDES,
           *_macros(schedule, settings), *bit_cast_probe(P), *_typedef(p),
           *_arrays(schedule, p, "static const", "static const"),
           *lookup_functions(schedule, p, "static inline", "static inline", "const"),
           f"#endif /* {guard} */", ""]
    return "\n".join(out)


def calibration_pair(schedule: Schedule, settings: TableSettings | None = None, *,
                     nan_row: str | None = None) -> tuple[str, str]:
    """The table as ``schedule_cal.h`` and ``schedule_cal.c``: tables with external linkage.

    The gains are ``P_CAL_QUALIFIER`` (``const`` unless defined otherwise, e.g. ``volatile
    const``) and placed with ``P_CAL_SECTION`` (empty unless defined, e.g.
    ``__attribute__((section(".calib")))``); ``P_CAL_MEMMAP``, when defined, names a header
    included before and after them with ``P_START_SEC_CALIB``/``P_STOP_SEC_CALIB`` defined
    (the AUTOSAR MemMap idiom: that header undefines them). The speeds, spacings and
    statuses are ``const``.

    Parameters
    ----------
    schedule : Schedule
    settings : TableSettings, optional
        As :func:`header_only`.
    nan_row : {"highest", "lowest"}, optional
        Replaces ``settings.nan_row``.

    Returns
    -------
    (header, source) : tuple of str
    """
    check_decided(schedule)
    settings = _settings(settings, nan_row)
    p = settings.c_prefix
    P = p.upper()
    guard = f"{P}SCHEDULE_CAL_H"
    form = (f"calibration pair ({CAL_FILE_NAMES[0]} declares, {CAL_FILE_NAMES[1]} defines the "
            "tables once with external linkage)")
    qual = f"{P}CAL_QUALIFIER"
    decl = [f"extern const {p}float32_t {p}speed_kmh[{P}N];",
            f"extern const {p}float32_t {p}inv_dspeed_kmh[{P}N];",
            f"extern const uint8_t {p}status[{P}N];"]
    decl += [f"extern {qual} {p}float32_t {p}{name}[{P}N];" for name, *_ in GAIN_ARRAYS]
    decl += [f"extern {qual} char {p}epk[{len(_epk(schedule)) + 1}];", "",
             f"bool {p}speed_is_finite({p}float32_t speed_kmh);",
             f"uint8_t {p}status_at({p}float32_t speed_kmh);"]
    decl += [f"{p}float32_t {p}{name}_at({p}float32_t speed_kmh);" for name, *_ in GAIN_ARRAYS]
    header = [*_comment(schedule, form, settings), f"#ifndef {guard}", f"#define {guard}", "",
              *_INCLUDES, *_macros(schedule, settings),
              "/* Qualifier of the gain tables: const (flash) by default; define it as",
              " * \"volatile const\" when a calibration tool changes them on the target. */",
              f"#ifndef {qual}", f"#define {qual} const", "#endif",
              "/* Memory section of the gain tables, e.g. __attribute__((section(\".calib\")));",
              f" * empty by default. Or define {P}CAL_MEMMAP as a header to include around them",
              f" * with {P}START_SEC_CALIB, then {P}STOP_SEC_CALIB defined (AUTOSAR MemMap). */",
              f"#ifndef {P}CAL_SECTION", f"#define {P}CAL_SECTION", "#endif", "",
              *_typedef(p),
              "#ifdef __cplusplus", 'extern "C" {', "#endif", "", *decl, "",
              "#ifdef __cplusplus", "}", "#endif", "", f"#endif /* {guard} */", ""]
    arrays = _arrays(schedule, p, "const", f"{P}CAL_SECTION {qual}")
    gains_at = next(i for i, line in enumerate(arrays) if line.startswith("/* [rad"))
    epk = f'{P}CAL_SECTION {qual} char {p}epk[{len(_epk(schedule)) + 1}] = "{_epk(schedule)}";'
    # the AUTOSAR MemMap idiom: the mapping header undefines the START/STOP macro itself
    memmap_start = [f"#ifdef {P}CAL_MEMMAP", f"#define {P}START_SEC_CALIB",
                    f"#include {P}CAL_MEMMAP", "#endif"]
    memmap_stop = [f"#ifdef {P}CAL_MEMMAP", f"#define {P}STOP_SEC_CALIB",
                   f"#include {P}CAL_MEMMAP", "#endif"]
    arrays = [*arrays[:gains_at], *memmap_start,
              "/* Calibration identifier (the A2L's EPK): tool, version and table id. */", epk,
              *arrays[gains_at:-1], *memmap_stop, ""]
    source = [f"/* Generated by {c_comment_text(summary_line(schedule))}.",
              f" * settings: {c_comment_text(settings_text(settings))}",
              f" * Tables and look-ups of {CAL_FILE_NAMES[0]}; do not edit. */",
              f'#include "{CAL_FILE_NAMES[0]}"', "", *bit_cast_probe(P),
              *arrays, *lookup_functions(schedule, p, "static", "", qual)]
    return "\n".join(header), "\n".join(source)


def _epk(schedule: Schedule) -> str:
    """The calibration identifier string: ``tiltgain <version> <table id>`` (ASCII)."""
    return f"tiltgain {c_string(__version__)} {table_id(schedule)}"
