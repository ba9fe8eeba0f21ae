"""Files: everything tiltgain reads and writes, and nothing else (no computing, no running).

Four sub-packages, one job each:

- :mod:`.inputs`: the files a user writes, read and checked: YAML with line numbers, numbers
  with units, the vehicle file with its ``extends:`` chain (and as resolved text for
  ``show``), manoeuvre files, study files, a ``schedule.csv`` read back for ``simulate``, and
  the committed tables ``check`` compares;
- :mod:`.formats`: the look-up table's formats (CSV with its sidecar, JSON, C header and
  calibration pair, DCM, CDFX, A2L), the provenance every output carries, the text
  conventions of every number, and the values read back out of a committed table;
- :mod:`.reports`: the other files the commands write: check's report, compare's tables,
  the data of bode, simulate and compare-models, the sensitivity, robust and study tables;
- :mod:`.staging`: output folders that are whole or absent, atomic single-file replaces, and
  a study's chunk cache.

Beside them, :mod:`.report_head` says how a report begins: the report writers
(``reports``) build their first line with it, and ``staging`` recognises an earlier report by
it before replacing one.

``inputs`` and ``reports`` build on ``formats`` (the provenance they read or write); neither
imports the other, ``formats`` imports neither, and ``staging`` knows no format. The
contracts in ``pyproject.toml`` (``lint-imports``) enforce this. The workflows
(:mod:`tiltgain.workflows`) are what put files and computations together.
"""
