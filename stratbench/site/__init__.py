"""The static results site: ``stratbench site [RESULTS_DIR ...] --out DIR``.

:func:`build_site` writes an index of results folders (name, description, date, commit,
verdict counts) and a page per folder (fits with verdicts, cells, figures, other tables,
files, the report), with a small script of its own to sort and filter the tables. It reads
the folders with the standard library only.
"""

from .builder import build_site

__all__ = ["build_site"]
