"""Table formats: the look-up table as the files a controller and its tools load, and back.

:mod:`.text` (numbers at 6 significant digits, deterministic JSON) and :mod:`.provenance`
(what made an output, the one overrides formatter) are what every writer shares;
:mod:`.schedule_files` (CSV with its sidecar, JSON), :mod:`.c_header` (C header and
calibration pair) and :mod:`.calibration` (DCM, CDFX, A2L) write one format each;
:mod:`.tables` names them all and gives every format's files (:func:`~.tables.outputs`);
:mod:`.table_readers` reads the values back out of any of them for ``tiltgain check``.
Each module imports only those listed before it (a contract of ``lint-imports``).
"""
