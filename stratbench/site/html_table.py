"""A results table as an HTML table that the site's script sorts (click a header) and filters
(a select per filter column).

Each cell keeps the exact value from the CSV in ``data-value`` (what sorting and filtering
compare) and shows it rounded to four significant digits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .page import text
from .result_folder import Table

#: significant digits a float is shown with (the CSV keeps them all)
SHOWN_DIGITS = 4
#: a cell's text longer than this wraps (class ``wrap``) instead of widening its column
WRAP_LENGTH = 60


@dataclass(frozen=True)
class Column:
    """A column of a shown table.

    Attributes
    ----------
    key : str
        The CSV column.
    label : str
        The header shown.
    """

    key: str
    label: str


def shown(value: str) -> str:
    """Show a CSV value: a non-integer number to :data:`SHOWN_DIGITS` significant digits,
    anything else as written.

    Parameters
    ----------
    value : str
        A CSV cell.

    Returns
    -------
    str
        The text to show (not yet escaped).

    Examples
    --------
    >>> shown("0.0014084976932957753"), shown("262144"), shown("jittered")
    ('0.001408', '262144', 'jittered')
    """
    try:
        number = float(value)
    except ValueError:
        return value
    if not math.isfinite(number) or value.strip().lstrip("-").isdigit():
        return value
    return f"{number:.{SHOWN_DIGITS}g}"


def columns_of(table: Table, wanted: list[tuple[str, str]] | None = None) -> list[Column]:
    """Choose the columns to show.

    Parameters
    ----------
    table : Table
        The table.
    wanted : list of (str, str), optional
        ``(CSV column, header)`` pairs in the order to show them; those the table lacks are
        skipped. Default: every column under its own name.

    Returns
    -------
    list of Column
        The columns shown.
    """
    if wanted is None:
        return [Column(key, key) for key in table.columns]
    return [Column(key, label) for key, label in wanted if key in table.columns]


def filters(table_id: str, table: Table, keys: list[tuple[str, str]]) -> str:
    """Give the select boxes that filter a shown table by the values of some of its columns.

    Parameters
    ----------
    table_id : str
        The ``id`` of the shown table.
    table : Table
        The table (its values fill the boxes).
    keys : list of (str, str)
        ``(CSV column, label)`` of each filter; columns the table lacks, or with one value
        only, get none.

    Returns
    -------
    str
        HTML: a form of labelled selects (``data-table``, ``data-column``) and a row count,
        or "" when no column qualifies.
    """
    boxes = []
    for key, label in keys:
        values = sorted(set(table.column(key)) - {""},
                        key=lambda v: (0, float(v), v) if _is_number(v) else (1, 0.0, v))
        if len(values) < 2:
            continue
        options = "".join(f'<option value="{text(v)}">{text(v)}</option>' for v in values)
        boxes.append(f'<label>{text(label)} <select data-table="{text(table_id)}" '
                     f'data-column="{text(key)}"><option value="">all</option>{options}'
                     f"</select></label>")
    if not boxes:
        return ""
    return (f'<form class="filters" aria-label="filter {text(table_id)}">{"".join(boxes)}'
            f'<output data-count-for="{text(table_id)}">{len(table.rows)} of '
            f"{len(table.rows)} rows</output></form>")


def _is_number(value: str) -> bool:
    try:
        float(value)
    except ValueError:
        return False
    return True


def html_table(table_id: str, table: Table, columns: list[Column], limit: int | None = None,
               classes: dict[str, str] | None = None) -> str:
    """Render a table whose headers sort it.

    Parameters
    ----------
    table_id : str
        The table's ``id``.
    table : Table
        The rows.
    columns : list of Column
        The columns shown, in order (:func:`columns_of`).
    limit : int, optional
        Show at most this many rows (a note then says how many the CSV holds).
    classes : dict of str to str, optional
        CSV column -> a prefix: each of its cells gets the class ``prefix-<value>`` (the
        verdict colours).

    Returns
    -------
    str
        HTML: the table in a scrolling box, and the note when rows were left out.
    """
    classes = classes or {}
    at = [table.columns.index(c.key) for c in columns]
    head = "".join(f'<th scope="col" data-key="{text(c.key)}"><button type="button" '
                   f'class="sort">{text(c.label)}</button></th>' for c in columns)
    rows = table.rows if limit is None else table.rows[:limit]
    body = []
    for row in rows:
        cells = []
        for column, index in zip(columns, at):
            value = row[index]
            prefix = classes.get(column.key)
            css = f"{prefix}-{_slug(value)}" if prefix and value else ""
            css = f' class="{text(css + " wrap" if len(value) > WRAP_LENGTH else css)}"' \
                if css or len(value) > WRAP_LENGTH else ""
            cells.append(f'<td data-value="{text(value)}"{css}>{text(shown(value))}</td>')
        body.append(f"<tr>{''.join(cells)}</tr>")
    note = ""
    if limit is not None and len(table.rows) > limit:
        note = (f'<p class="note">The first {limit} of {len(table.rows)} rows; the CSV holds '
                f"them all.</p>")
    return (f'<div class="table-box"><table id="{text(table_id)}" class="sortable">'
            f"<thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>{note}")


def _slug(value: str) -> str:
    return "".join(ch if ch.isalnum() else "-" for ch in value.lower())
