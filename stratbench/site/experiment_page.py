"""The page of one results folder: its facts, fits with verdicts, cells, figures, other tables,
files and report.

The page lives in the folder's own directory of the site, beside copies of the files it shows
(at their paths inside the results folder), so each link is relative and the site works from
``file://``.
"""

from __future__ import annotations

from .html_table import columns_of, filters, html_table
from .page import page, text, url
from .result_folder import ResultFolder

#: (cells.csv column, header) shown in the cells table, in order
CELL_COLUMNS = [
    ("integrand_label", "integrand"), ("dim", "dim"), ("layout_label", "layout"),
    ("warp_label", "warp"), ("smoothness", "smoothness"), ("n", "n"), ("trials", "trials"),
    ("mean", "mean"), ("exact", "exact"), ("variance", "variance"),
    ("variance_stderr", "variance s.e."), ("rmse", "rmse"), ("bias_z", "bias z"),
    ("seconds", "seconds"), ("efficiency", "efficiency"),
]
#: (fits.csv column, header) shown in the fits table, in order
FIT_COLUMNS = [
    ("integrand_label", "integrand"), ("dim", "dim"), ("layout_label", "layout"),
    ("warp_label", "warp"), ("smoothness", "smoothness"), ("n_min", "n min"),
    ("n_max", "n max"), ("slope", "slope"), ("ci_low", "CI low"), ("ci_high", "CI high"),
    ("expected", "expected"), ("verdict", "verdict"), ("asymptotic_slope", "asymptotic slope"),
    ("asymptotic_verdict", "asymptotic verdict"), ("halving_factor", "halving factor"),
    ("warning", "warning"),
]
#: (column, label) of the filters above the cells and fits tables
FILTERS = [("layout_label", "layout"), ("integrand_label", "integrand"), ("dim", "dim"),
           ("warp_label", "warp")]
#: (leaderboard.csv column, filter label) of a comparison's ranking
LEADERBOARD_FILTERS = [("smoothness", "class"), ("dim", "dim"), ("layout", "layout")]
#: rows shown of a table that is neither cells.csv nor fits.csv
OTHER_TABLE_ROWS = 300
VERDICT_CLASSES = {"verdict": "verdict", "asymptotic_verdict": "verdict"}


def relative(folder: ResultFolder, path) -> str:
    """Give a file's path inside its results folder, as the page links it.

    Parameters
    ----------
    folder : ResultFolder
        The folder.
    path : pathlib.Path
        A file inside it.

    Returns
    -------
    str
        The path relative to the folder, with ``/`` separators.
    """
    return path.relative_to(folder.path).as_posix()


def _facts(folder: ResultFolder) -> str:
    facts = [("description", folder.description), ("date", folder.date),
             ("commit", folder.commit), ("status", folder.status),
             ("cells", str(len(folder.cells.rows)) if folder.cells else ""),
             ("fits", str(len(folder.fits.rows)) if folder.fits else ""),
             ("verdicts", verdict_summary(folder.verdicts))]
    items = "".join(f"<dt>{text(k)}</dt><dd>{text(v)}</dd>" for k, v in facts if v)
    return f'<dl class="facts">{items}</dl>' if items else ""


def verdict_summary(verdicts: dict[str, int]) -> str:
    """Write verdict counts in a line.

    Parameters
    ----------
    verdicts : dict of str to int
        Verdict -> count (:attr:`ResultFolder.verdicts`).

    Returns
    -------
    str
        ``"12 consistent, 3 faster"``; "" when there are none.
    """
    return ", ".join(f"{count} {verdict}" for verdict, count in verdicts.items())


def _section(anchor: str, title: str, content: str) -> str:
    return f'<section id="{text(anchor)}"><h2>{text(title)}</h2>\n{content}\n</section>'


def _figures(folder: ResultFolder) -> list[tuple[str, str, str]]:
    sections = []
    for number, (kind, pictures) in enumerate(folder.pictures.items()):
        figures = "".join(
            f'<figure><a href="{url(relative(folder, p))}"><img src="{url(relative(folder, p))}" '
            f'alt="{text(p.stem)}"></a><figcaption>{text(p.stem)}</figcaption></figure>'
            for p in pictures)
        sections.append((f"figures-{number}", kind, f'<div class="figures">{figures}</div>'))
    return sections


def experiment_page(folder: ResultFolder) -> str:
    """Render the page of a results folder.

    Parameters
    ----------
    folder : ResultFolder
        The folder (:func:`stratbench.site.result_folder.read_folder`).

    Returns
    -------
    str
        The HTML document, linking the files it shows at their paths inside the folder and
        the site's assets one level up.
    """
    sections = []
    if folder.leaderboard is not None:
        sections.append(("leaderboard", "Leaderboard",
                         filters("leaderboard-table", folder.leaderboard, LEADERBOARD_FILTERS) +
                         html_table("leaderboard-table", folder.leaderboard,
                                    columns_of(folder.leaderboard), classes=VERDICT_CLASSES)))
    if folder.fits is not None:
        sections.append(("fits", "Fits and verdicts",
                         filters("fits-table", folder.fits, FILTERS) +
                         html_table("fits-table", folder.fits,
                                    columns_of(folder.fits, FIT_COLUMNS),
                                    classes=VERDICT_CLASSES)))
    sections += _figures(folder)
    if folder.cells is not None:
        sections.append(("cells", "Cells",
                         filters("cells-table", folder.cells, FILTERS) +
                         html_table("cells-table", folder.cells,
                                    columns_of(folder.cells, CELL_COLUMNS))))
    for number, table in enumerate(folder.tables):
        sections.append((f"table-{number}", f"Table {table.name}",
                         html_table(f"table-{number}", table, columns_of(table),
                                    limit=OTHER_TABLE_ROWS, classes=VERDICT_CLASSES)))
    if folder.files:
        links = "".join(f'<li><a href="{url(relative(folder, p))}">{text(p.name)}</a></li>'
                        for p in folder.files)
        sections.append(("files", "Files", f'<ul class="files">{links}</ul>'))
    if folder.report is not None:
        sections.append(("report", "Report",
                         f"<details><summary>report.md</summary><pre>{text(folder.report)}"
                         f"</pre></details>"))
    contents = "".join(f'<li><a href="#{text(anchor)}">{text(title)}</a></li>'
                       for anchor, title, _ in sections)
    body = (f"<h1>{text(folder.name)}</h1>\n{_facts(folder)}\n"
            f'<nav class="contents"><ul>{contents}</ul></nav>\n' +
            "\n".join(_section(*s) for s in sections))
    return page(folder.name, body, root="../")
