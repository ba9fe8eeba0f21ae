"""Inputs: the files a user writes, read and checked, each problem one line naming the file,
the line and the key (:class:`~tiltgain.errors.ConfigError`).

:mod:`.yaml_reader` (YAML with line numbers, bounded), :mod:`.quantities` (numbers with
units), :mod:`.extends` (a vehicle file's ``extends:`` chain merged), :mod:`.vehicle_file`
(the merged file validated into a :class:`~tiltgain.config.Config`; :mod:`.value_origins`
says where each value was set, for the errors of its cross-checks), :mod:`.resolved_file`
(the resolved vehicle file as text, for ``show``), :mod:`.manoeuvre_file`,
:mod:`.study_file`, :mod:`.schedule_file` (``schedule.csv`` read back with its digest check)
:mod:`.committed_tables` (the committed tables ``check`` compares) and :mod:`.output_folder`
(an output folder read back for its report); :mod:`.free_text` is the rule of every name
and description (printable text of bounded length).
"""
