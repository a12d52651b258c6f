"""One results folder as the site shows it: its manifest's facts, its tables, its pictures.

A folder written by ``stratbench run`` holds ``manifest.json``, ``cells.csv``, ``fits.csv``,
``report.md`` and ``plots/``; others (``stratbench bench``'s, the self-check's) hold some of
these and tables of their own. Everything is read with the standard library, so building a
site imports neither torch nor pandas.
"""

from __future__ import annotations

import csv
import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

#: files whose presence makes a folder a results folder
MARKERS = ("manifest.json", "cells.csv", "fits.csv", "report.md")
#: picture kinds in page order: (title, file name prefixes); a picture matching none is "other"
PICTURE_KINDS = (
    ("Convergence", ("variance_",)),
    ("Speed against error", ("speed_", "error_vs_time", "point_cost", "efficiency")),
    ("Point sets", ("pixels", "points")),
    ("Spectra", ("spectra", "spectrum")),
    ("Coverage", ("coverage",)),
)
OTHER_PICTURES = "Other figures"


@dataclass(frozen=True)
class Table:
    """A CSV table as read: its header and its rows of strings.

    Attributes
    ----------
    path : pathlib.Path
        The CSV file.
    columns : list of str
        The header.
    rows : list of list of str
        The rows, each as long as ``columns`` (short rows padded with empty strings).
    """

    path: Path
    columns: list[str]
    rows: list[list[str]]

    @property
    def name(self) -> str:
        """The file's name without ``.csv``."""
        return self.path.stem

    def column(self, name: str) -> list[str]:
        """Give one column's values, top to bottom.

        Parameters
        ----------
        name : str
            A column of :attr:`columns`.

        Returns
        -------
        list of str
            Its values; empty when the table has no such column.
        """
        if name not in self.columns:
            return []
        at = self.columns.index(name)
        return [row[at] for row in self.rows]


@dataclass(frozen=True)
class ResultFolder:
    """What the site shows of one results folder.

    Attributes
    ----------
    path : pathlib.Path
        The folder.
    name : str
        The experiment's name (the manifest's, else the folder's).
    description : str
        The config's description ("" when none).
    date : str
        When the run finished (else started), as the manifest writes it ("" when unknown).
    commit : str
        The git commit the run recorded ("" when unknown).
    status : str
        The manifest's status (``complete``, ``incomplete``; "" when unknown).
    cells : Table or None
        ``cells.csv``.
    fits : Table or None
        ``fits.csv``.
    leaderboard : Table or None
        ``leaderboard.csv`` (a ``stratbench compare`` run's ranking).
    tables : list of Table
        The folder's other CSV tables, by name.
    pictures : dict of str to list of pathlib.Path
        Picture kind (:data:`PICTURE_KINDS`, :data:`OTHER_PICTURES`) -> its PNG files, by
        name; kinds without pictures are left out.
    files : list of pathlib.Path
        The files offered for download: tables, JSON files, the report.
    report : str or None
        ``report.md``'s text.
    """

    path: Path
    name: str
    description: str = ""
    date: str = ""
    commit: str = ""
    status: str = ""
    cells: Table | None = None
    fits: Table | None = None
    leaderboard: Table | None = None
    tables: list[Table] = field(default_factory=list)
    pictures: dict[str, list[Path]] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    report: str | None = None

    @property
    def verdicts(self) -> dict[str, int]:
        """Verdict -> number of fits with it, most frequent first (empty without fits)."""
        return dict(Counter(v for v in (self.fits.column("verdict") if self.fits else [])
                            if v).most_common())


def is_result_folder(path: Path) -> bool:
    """Tell whether a folder holds results.

    Parameters
    ----------
    path : pathlib.Path
        Any path.

    Returns
    -------
    bool
        True when it is a folder holding one of :data:`MARKERS`.
    """
    return path.is_dir() and any((path / marker).is_file() for marker in MARKERS)


def read_table(path: Path) -> Table:
    """Read a CSV file.

    Parameters
    ----------
    path : pathlib.Path
        A CSV file with a header line.

    Returns
    -------
    Table
        Its header and rows (an empty file gives no columns and no rows).
    """
    with path.open(newline="", encoding="utf-8") as handle:
        lines = list(csv.reader(handle))
    if not lines:
        return Table(path, [], [])
    columns = lines[0]
    rows = [row + [""] * (len(columns) - len(row)) for row in lines[1:] if row]
    return Table(path, columns, rows)


def _manifest(path: Path) -> dict:
    try:
        loaded = json.loads((path / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return loaded if isinstance(loaded, dict) else {}


def _text(value) -> str:
    return "" if value is None else str(value)


def picture_kind(path: Path) -> str:
    """Name the kind of a picture from its file name.

    Parameters
    ----------
    path : pathlib.Path
        A PNG file.

    Returns
    -------
    str
        A title of :data:`PICTURE_KINDS`, or :data:`OTHER_PICTURES`.
    """
    for title, prefixes in PICTURE_KINDS:
        if path.name.startswith(prefixes):
            return title
    return OTHER_PICTURES


def read_folder(path: Path) -> ResultFolder:
    """Read what the site shows of a results folder.

    Parameters
    ----------
    path : pathlib.Path
        A folder of :func:`is_result_folder` (a folder holding fewer files gives a page with
        fewer sections).

    Returns
    -------
    ResultFolder
        Its facts, tables, pictures and files.
    """
    path = Path(path)
    manifest = _manifest(path)
    config = manifest.get("config") if isinstance(manifest.get("config"), dict) else {}
    git = manifest.get("git") if isinstance(manifest.get("git"), dict) else {}
    tables = {p.name: read_table(p) for p in sorted(path.glob("*.csv"))}
    pictures: dict[str, list[Path]] = {}
    for picture in sorted([*path.glob("*.png"), *path.glob("plots/**/*.png")]):
        pictures.setdefault(picture_kind(picture), []).append(picture)
    order = [title for title, _ in PICTURE_KINDS] + [OTHER_PICTURES]
    report = path / "report.md"
    return ResultFolder(
        path=path,
        name=_text(manifest.get("experiment") or config.get("name") or path.name),
        description=_text(config.get("description")).strip(),
        date=_text(manifest.get("finished") or manifest.get("started") or
                   manifest.get("date")),
        commit=_text(git.get("commit") or manifest.get("git_commit")),
        status=_text(manifest.get("status")),
        cells=tables.pop("cells.csv", None),
        fits=tables.pop("fits.csv", None),
        leaderboard=tables.pop("leaderboard.csv", None),
        tables=list(tables.values()),
        pictures={kind: pictures[kind] for kind in order if kind in pictures},
        files=sorted(p for p in path.iterdir()
                     if p.is_file() and p.suffix in (".csv", ".json", ".md", ".parquet")),
        report=report.read_text(encoding="utf-8") if report.is_file() else None,
    )
