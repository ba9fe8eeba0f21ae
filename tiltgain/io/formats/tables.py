"""The look-up table's formats put together: their names, their files and :func:`outputs`.

Each format's layout is in one module: plain CSV with its sidecar and JSON in
:mod:`.schedule_files`, the C header and the calibration pair in :mod:`.c_header`, DCM, CDFX
and A2L in :mod:`.calibration`, the MAT-file for MATLAB/Simulink in :mod:`.matlab`. This
module is the only one that knows them all; the commands write what :func:`outputs` returns,
and ``tiltgain check`` reads the same files back with :mod:`.table_readers`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from ...design.sweep import Schedule
from ...errors import ConfigError
from . import c_header
from .provenance import TABLE_FORMATS, TableSettings
from .schedule_files import schedule_csv, schedule_json, schedule_meta_json

__all__ = ["FORMATS", "DEFAULT_FORMATS", "FILE_NAMES", "FORMAT_FILES", "check_rows",
           "outputs"]

FORMATS = TABLE_FORMATS
"""Table formats ``tiltgain sweep --format`` can pick."""

DEFAULT_FORMATS = ("csv", "h", "json")
"""What ``tiltgain sweep`` writes without ``--format``."""

FILE_NAMES = {"csv": "schedule.csv", "h": "schedule.h", "json": "schedule.json",
              "c": "schedule_cal.c", "dcm": "schedule.dcm", "cdfx": "schedule.cdfx",
              "a2l": "schedule.a2l", "mat": "schedule.mat"}
"""The main file of each format (``csv`` also writes schedule.meta.json, ``c`` also
schedule_cal.h)."""

FORMAT_FILES: dict[str, tuple[str, ...]] = {
    "csv": ("schedule.csv", "schedule.meta.json"), "h": ("schedule.h",),
    "json": ("schedule.json",), "c": c_header.CAL_FILE_NAMES,
    "dcm": ("schedule.dcm",), "cdfx": ("schedule.cdfx",), "a2l": ("schedule.a2l",),
    "mat": ("schedule.mat",)}
"""Every file each format writes, in the order :func:`outputs` returns them (the main file,
:data:`FILE_NAMES`, is one of them)."""


def check_rows(formats: Sequence[str], speeds_kmh: Sequence[float],
               source: str = "--format") -> None:
    """Refuse a table of these speeds [km/h] in a format whose consumers cannot use it, before
    anything is computed: a one-speed table has no ``schedule.mat``
    (:func:`.matlab.rows_problem`); every other format takes one row (docs/outputs.md, "A
    table of one speed").

    Raises
    ------
    ConfigError
        Naming ``source`` (the option, or the committed file) and what is wrong.
    """
    if "mat" not in formats:   # the writers of formats not asked for are not imported
        return
    from . import matlab

    problem = matlab.rows_problem(speeds_kmh)
    if problem:
        raise ConfigError(source, "", f"mat: {problem}")


def outputs(schedule: Schedule, fmt: str, settings: TableSettings | None = None,
            ) -> list[tuple[str, str | bytes]]:
    """The files of one format: ``[(file name, text), ...]``, in :data:`FORMAT_FILES` order
    (the MAT-file, :mod:`.matlab`, as bytes; every other file as text).

    Parameters
    ----------
    schedule : Schedule
    fmt : str
        One of :data:`FORMATS`.
    settings : TableSettings, optional
        How the table is written (the C prefix, the calibration prefix, the NaN row) and what
        every file records of the settings that made it (``tiltgain check`` reads them back);
        the defaults of ``tiltgain sweep`` with prefix ``tiltgain_`` when not given.
    """
    s = settings or TableSettings()
    if fmt not in s.formats:
        s = replace(s, formats=(*s.formats, fmt))
    if fmt == "csv":
        return [("schedule.csv", schedule_csv(schedule)),
                ("schedule.meta.json", schedule_meta_json(schedule, s))]
    if fmt == "h":
        return [(FILE_NAMES[fmt], c_header.header_only(schedule, s))]
    if fmt == "json":
        return [(FILE_NAMES[fmt], schedule_json(schedule, s))]
    if fmt == "c":
        header, source = c_header.calibration_pair(schedule, s)
        return [(c_header.CAL_FILE_NAMES[0], header), (c_header.CAL_FILE_NAMES[1], source)]
    if fmt == "mat":
        from . import matlab

        return [(FILE_NAMES[fmt], matlab.schedule_mat(schedule, s))]
    from . import calibration

    writer = {"dcm": calibration.schedule_dcm, "cdfx": calibration.schedule_cdfx,
              "a2l": calibration.schedule_a2l}[fmt]
    return [(FILE_NAMES[fmt], writer(schedule, s))]
