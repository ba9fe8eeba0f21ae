"""Reports: every file a command writes other than the look-up table, as text.

:mod:`.page` (a report as a document, rendered as one self-contained HTML page or as
Markdown), :mod:`.design_report` (the pages of a sweep, a comparison and a study, built from
the files the commands wrote: ``report``, ``--report``), :mod:`.check_report` (``check``'s
terminal text and its page), :mod:`.tables_report` (``tables --summary``),
:mod:`.variants_report`
(``compare``: compare.md, compare.csv, compare.json), :mod:`.bode_table` (``bode``:
bode.csv), :mod:`.simulation_files` (``simulate``: timeseries.csv, metrics.json),
:mod:`.model_comparison` (``compare-models``: chirps.csv, fit.json), and the tables at scale:
:mod:`.sensitivity_tables`, :mod:`.robust_tables`, :mod:`.study_tables` (with the column
names they share, :mod:`.columns`). Each writer returns the text of one file; the workflows
put it into an output folder.
"""
