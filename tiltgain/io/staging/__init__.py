"""Staging: output folders that are whole or absent, single files replaced atomically, and the
chunk cache of a study.

- :mod:`.output_folder`: the ``--out`` folder checked before anything is computed, and the
  rule of which folders tiltgain may replace, by the record each run leaves
  (:func:`check_out`, :data:`MANIFEST`);
- :mod:`.publish`: the staging folder and its atomic publish step (:func:`staged_output`);
- :mod:`.files`: one file written (:func:`write_text`) or replaced atomically
  (:func:`replace_file`, for ``check --update`` and the reports), and the rule of which
  existing file a report may replace: only an earlier report (:func:`check_report_target`);
- :mod:`.chunk_cache`: the finished chunks a study keeps, outside its output folder
  (:class:`~.chunk_cache.ChunkCache`).

Nothing here knows a file format (but the first line of a report, to recognise one): the
writers of :mod:`tiltgain.io.formats` and :mod:`tiltgain.io.reports` give the texts, the
workflows put them here.
"""

from __future__ import annotations

from .files import check_report_target, replace_file, write_text
from .output_folder import MANIFEST, check_out
from .publish import staged_output

__all__ = ["MANIFEST", "check_out", "check_report_target", "staged_output", "write_text",
           "replace_file"]
