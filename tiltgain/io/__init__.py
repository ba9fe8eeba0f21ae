"""File formats: everything tiltgain reads and writes, and nothing else.

Readers: :mod:`.yaml_reader` (YAML with line numbers), :mod:`.quantities` (numbers with
units), :mod:`.vehicle_file`, :mod:`.manoeuvre_file`, :mod:`.schedule_file`. Writers:
:mod:`.tables` (CSV, C header, JSON), :mod:`.provenance` (what made an output) and
:mod:`.staging` (all-or-nothing output folders).
"""
