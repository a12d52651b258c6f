"""The frame every page of the results site shares, and the escaping all its text goes through.

Pages are plain HTML5 with one stylesheet and one script of the site's own (no CDN, nothing
fetched), so a site opened from ``file://`` works offline.
"""

from __future__ import annotations

import html
from urllib.parse import quote

#: the site's own assets, relative to its root
STYLESHEET, SCRIPT = "assets/site.css", "assets/site.js"


def text(value) -> str:
    """Escape a value for HTML text or a quoted attribute.

    Parameters
    ----------
    value : object
        Anything; ``None`` becomes "".

    Returns
    -------
    str
        ``str(value)`` with ``& < > " '`` escaped.

    Examples
    --------
    >>> text('<b title="x">')
    '&lt;b title=&quot;x&quot;&gt;'
    """
    return html.escape("" if value is None else str(value), quote=True)


def url(path: str) -> str:
    """Escape a relative path for an ``href`` or ``src`` attribute.

    Parameters
    ----------
    path : str
        A relative path with ``/`` separators.

    Returns
    -------
    str
        The path percent-encoded (``/`` kept), then HTML-escaped.

    Examples
    --------
    >>> url("plots/a b#1.png")
    'plots/a%20b%231.png'
    """
    return text(quote(path, safe="/"))


def page(title: str, body: str, root: str = "") -> str:
    """Wrap a page's body in the site's frame.

    Parameters
    ----------
    title : str
        The page's title (escaped here).
    body : str
        The page's HTML, already escaped.
    root : str
        The path from the page to the site's root: "" for the index, ``"../"`` for an
        experiment's page.

    Returns
    -------
    str
        A whole HTML document linking the site's stylesheet and script.
    """
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{text(title)} · stratbench results</title>\n"
        f'<link rel="icon" href="data:,">\n'
        f'<link rel="stylesheet" href="{url(root + STYLESHEET)}">\n'
        f'<script src="{url(root + SCRIPT)}" defer></script>\n'
        "</head>\n<body>\n"
        f'<header><a class="home" href="{url(root + "index.html")}">stratbench results</a></header>\n'
        f"<main>\n{body}\n</main>\n</body>\n</html>\n"
    )
