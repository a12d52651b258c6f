"""The site's front page: one row per results folder, sortable like every table of the site."""

from __future__ import annotations

from .experiment_page import verdict_summary
from .page import page, text, url
from .result_folder import ResultFolder

#: the headers of the index's table
INDEX_COLUMNS = ("experiment", "date", "commit", "status", "cells", "fits", "verdicts",
                 "description")


def _row(folder: ResultFolder, href: str) -> str:
    cells = len(folder.cells.rows) if folder.cells else ""
    fits = len(folder.fits.rows) if folder.fits else ""
    values = [
        (folder.name, f'<a href="{url(href)}">{text(folder.name)}</a>'),
        (folder.date, text(folder.date.replace("T", " ").split("+")[0])),
        (folder.commit, f"<code>{text(folder.commit[:10])}</code>"),
        (folder.status, text(folder.status)),
        (cells, text(cells)),
        (fits, text(fits)),
    ]
    cells = "".join(f'<td data-value="{text(v)}">{shown}</td>' for v, shown in values)
    verdicts = verdict_summary(folder.verdicts)
    return (f'<tr>{cells}<td class="short-wrap" data-value="{text(verdicts)}">{text(verdicts)}'
            f'</td><td class="wrap" data-value="{text(folder.description)}">'
            f"{text(folder.description)}</td></tr>")


def index_page(folders: list[tuple[ResultFolder, str]]) -> str:
    """Render the site's index.

    Parameters
    ----------
    folders : list of (ResultFolder, str)
        Each results folder with the path of its page relative to the site's root.

    Returns
    -------
    str
        The HTML document.
    """
    head = "".join(f'<th scope="col" data-key="{text(c)}"><button type="button" '
                   f'class="sort">{text(c)}</button></th>' for c in INDEX_COLUMNS)
    rows = "".join(_row(folder, href) for folder, href in folders)
    body = (f"<h1>Experiments</h1>\n<p>{len(folders)} results folders. Click a header to "
            f"sort; each experiment's page has its fits, cells, figures and files.</p>\n"
            f'<div class="table-box"><table id="experiments" class="sortable"><thead><tr>'
            f"{head}</tr></thead><tbody>{rows}</tbody></table></div>")
    return page("Experiments", body)
