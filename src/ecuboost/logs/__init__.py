"""Measured data from real logs: every log format ecuboost reads, channel maps, one entry point.

:func:`read_log` reads any supported file (format from its content) and returns
:class:`ecuboost.measured.MeasuredData` in schema units, each column's source channel and unit
in ``origin``, the records (pulls between pauses) in ``records``, what reading noticed in
``warnings``. Formats: MHD/bootmod3 CSV, delimited text, MegaLogViewer ``.mlg``/``.msl``,
MDF 3/4, MATLAB ``.mat`` (v5 and v7.3), python-can ``.blf``/``.asc`` with a DBC, and the
project's own CSV schema.
"""

from ecuboost.logs.reader import choose_map, read_log, read_raw

__all__ = ["choose_map", "read_log", "read_raw"]
