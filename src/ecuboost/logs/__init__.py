"""Measured data from real logs: format readers, channel maps, and :func:`read_log` (docs/logs.md)."""

from ecuboost.logs.reader import choose_map, read_log, read_raw

__all__ = ["choose_map", "read_log", "read_raw"]
