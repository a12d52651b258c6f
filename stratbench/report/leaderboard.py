"""The leaderboard of a comparison run: per smoothness class, integrand and dim, each layout's
fitted variance slope with its interval, its variance at the largest n, its efficiency and its
rank (written by ``stratbench compare`` as ``leaderboard.csv`` and ``leaderboard.md``)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..core.files import atomic_write_text
from ..core.markdown_table import markdown_table

#: the leaderboard's columns, in order
COLUMNS = ("smoothness", "integrand", "dim", "rank", "layout", "slope", "ci_low", "ci_high",
           "expected", "verdict", "n", "variance", "n_variance", "efficiency", "yours")
CSV_NAME, MARKDOWN_NAME = "leaderboard.csv", "leaderboard.md"


def leaderboard(cells: pd.DataFrame, fits: pd.DataFrame, yours=()) -> pd.DataFrame:
    """Rank the layouts of a run within each smoothness class, integrand and dim.

    The rank orders ``n x variance`` at each layout's largest n (the variance per point, so
    that counts rounded to a layout's admissible n compare fairly), 1 the smallest; the
    slope and its interval are the run's fits (over every n), ``efficiency`` the cells'
    ``1 / (mse x seconds per trial)`` at that n (time-dependent: compare within one run).

    Parameters
    ----------
    cells : pandas.DataFrame
        The run's cells table (``smoothness``, ``integrand_label``, ``dim``,
        ``layout_label``, ``n``, ``variance``, ``efficiency``).
    fits : pandas.DataFrame
        The run's fits table (``slope``, ``ci_low``, ``ci_high``, ``expected``, ``verdict``).
    yours : iterable of str
        Layout labels to mark as the user's (the ``yours`` column).

    Returns
    -------
    pandas.DataFrame
        One row per smoothness x integrand x dim x layout (warps are not told apart: a
        comparison suite runs each integrand with its domain's default), columns
        :data:`COLUMNS`, sorted by class, integrand, dim and rank.
    """
    keys = ["smoothness", "integrand_label", "dim", "layout_label"]
    largest = cells.loc[cells.groupby(keys)["n"].idxmax(), keys + ["n", "variance", "efficiency"]]
    fit_columns = ["integrand_label", "dim", "layout_label", "slope", "ci_low", "ci_high",
                   "expected", "verdict"]
    board = largest.merge(fits[fit_columns], on=["integrand_label", "dim", "layout_label"],
                          how="left")
    board["n_variance"] = board["n"] * board["variance"]
    board["rank"] = (board.groupby(keys[:3])["n_variance"].rank(method="min").astype(int))
    board["yours"] = board["layout_label"].isin(list(yours))
    board = board.rename(columns={"integrand_label": "integrand", "layout_label": "layout"})
    order = {"smooth": 0, "discontinuous": 1, "singular": 2}
    board = board.sort_values(["smoothness", "integrand", "dim", "rank"],
                              key=lambda c: c.map(order) if c.name == "smoothness" else c)
    return board[list(COLUMNS)].reset_index(drop=True)


def _interval(row) -> str:
    if pd.isna(row.slope):
        return "no fit"
    return f"{row.slope:.2f} [{row.ci_low:.2f}, {row.ci_high:.2f}]"


def leaderboard_markdown(board: pd.DataFrame) -> str:
    """The leaderboard as markdown: one table per smoothness class, integrand and dim.

    Parameters
    ----------
    board : pandas.DataFrame
        As :func:`leaderboard` returns it.

    Returns
    -------
    str
        A heading and a table per group (the user's layouts in bold).
    """
    parts = ["# Leaderboard", "",
             "Per smoothness class, integrand and dim: rank by n x variance at the largest n "
             "(1 is best); slope of log variance against log n with its interval; "
             "efficiency = 1 / (MSE x seconds per trial). Your layouts are in bold.", ""]
    for (smoothness, integrand, dim), group in board.groupby(
            ["smoothness", "integrand", "dim"], sort=False):
        parts += [f"## {smoothness}: {integrand}, dim {dim}", ""]
        rows = []
        for row in group.itertuples():
            name = f"**{row.layout}**" if row.yours else row.layout
            expected = "" if pd.isna(row.expected) else f"{row.expected:g}"
            rows.append([row.rank, name, _interval(row), expected, row.verdict, row.n,
                         f"{row.variance:.3g}", f"{row.n_variance:.3g}",
                         f"{row.efficiency:.3g}"])
        parts += [markdown_table(["rank", "layout", "slope [interval]", "expected", "verdict",
                                  "n", "variance", "n x variance", "efficiency"], rows), ""]
    return "\n".join(parts)


def write_leaderboard(out: str | Path, board: pd.DataFrame) -> tuple[Path, Path]:
    """Write ``leaderboard.csv`` and ``leaderboard.md`` into a results folder.

    Parameters
    ----------
    out : str or pathlib.Path
        The run's result directory.
    board : pandas.DataFrame
        As :func:`leaderboard` returns it.

    Returns
    -------
    tuple of pathlib.Path
        The CSV file and the markdown file.
    """
    out = Path(out)
    csv, markdown = out / CSV_NAME, out / MARKDOWN_NAME
    atomic_write_text(csv, board.to_csv(index=False))
    atomic_write_text(markdown, leaderboard_markdown(board))
    return csv, markdown
