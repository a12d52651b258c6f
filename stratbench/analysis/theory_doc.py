"""Keep the generated theory table inside markdown documents (the docs' theory page).

``python -m stratbench.analysis.theory_doc docs/theory.md`` rewrites the block
between the theory-table markers of each file with the table the layouts declare.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from ..core.errors import StratbenchValueError
from .theory import theory_table

START, END = "<!-- theory-table:start -->", "<!-- theory-table:end -->"
_BLOCK = re.compile(re.escape(START) + r".*?" + re.escape(END), re.S)


def with_theory_table(text: str) -> str:
    """``text`` with the block between the theory-table markers replaced by the current table.

    Parameters
    ----------
    text : str
        A markdown document holding one :data:`START` ... :data:`END` block.

    Returns
    -------
    str
        The document with the block's content replaced by :func:`theory_table`'s.

    Raises
    ------
    StratbenchValueError
        The document has no such block.

    Examples
    --------
    >>> with_theory_table(f"a\\n{START}\\nold\\n{END}\\n").count("| jittered |")
    1
    """
    if not _BLOCK.search(text):
        raise StratbenchValueError(f"no {START} ... {END} block in the document")
    return _BLOCK.sub(lambda _: f"{START}\n{theory_table()}\n{END}", text, count=1)


def main(paths: list[str]) -> None:
    """Rewrite the theory-table block of each markdown file in ``paths``.

    Parameters
    ----------
    paths : list of str
        Markdown files, each holding a theory-table block (rewritten in place).
    """
    for path in map(Path, paths):
        path.write_text(with_theory_table(path.read_text(encoding="utf-8")), encoding="utf-8")


if __name__ == "__main__":
    main(sys.argv[1:])
