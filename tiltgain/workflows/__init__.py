"""Workflows: each job of the command line as one plain, typed function.

A workflow reads the input files, runs the computation and writes the output folder; it
prints nothing and returns what it did, so the command line (:mod:`tiltgain.cli`) only parses
options, calls one of these and reports, and the Python API (:mod:`tiltgain`) offers the same
jobs:

- :mod:`.vehicle`: :func:`~.vehicle.validate_vehicle` (``validate``),
  :func:`~.vehicle.show_vehicle` (``show``);
- :mod:`.sweep`: :func:`~.sweep.write_sweep` (``sweep``), and
  :func:`~.sweep.design_schedule`, the schedule ``sweep`` writes and ``check`` checks;
- :mod:`.bode`: :func:`~.bode.write_bode` (``bode``);
- :mod:`.simulate`: :func:`~.simulate.write_simulation` (``simulate``);
- :mod:`.compare_models`: :func:`~.compare_models.write_model_comparison`
  (``compare-models``);
- :mod:`.compare`: :func:`~.compare.write_comparison` (``compare``);
- :mod:`.check`: :func:`~.check.check_tables` (``check``);
- :mod:`.tables`: :func:`~.tables.check_all` (``tables``: many vehicle files, the GitHub
  Action and the pre-commit hook);
- :mod:`.report`: :func:`~.report.write_report` (``report``; ``--report`` of sweep, compare
  and study);
- :mod:`.sensitivity`: :func:`~.sensitivity.write_sensitivity` (``sensitivity``);
- :mod:`.study`: :func:`~.study.write_study` (``study``), with :mod:`.study_executor`,
  which runs a study's chunks in this process, on local cores or on a Dask cluster
  (:func:`~.study_executor.run_study`).

:mod:`.progress` is the callback long workflows report through. Workflows sit between the
command line and everything else: they use :mod:`tiltgain.io`, :mod:`tiltgain.design`,
:mod:`tiltgain.nonlinear` and :mod:`tiltgain.plots`, and nothing below imports them (a
contract of ``lint-imports``).
"""
