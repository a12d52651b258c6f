"""The coverage figure of a report (matplotlib, optional; the style of
:mod:`stratbench.report.style`): for one integrand, coverage against N, a panel per R, one
line per layout (and warp) with error bars of one binomial standard error, and the nominal
level drawn as a dashed line.
"""

from __future__ import annotations

import pandas as pd

from . import style
from .plots import _legend, _lines


def coverage_figure(cells: pd.DataFrame, integrand: str, replicates: list[int], level: float):
    """Plot coverage against N for one integrand, a panel per R.

    Parameters
    ----------
    cells : pandas.DataFrame
        The cells table, with the columns ``coverage_r<R>`` and ``coverage_r<R>_stderr``.
    integrand : str
        The integrand's label.
    replicates : list of int
        The R of the panels.
    level : float
        The nominal level, drawn as a dashed line.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, on an Agg canvas.
    """
    mine = cells[cells["integrand_label"] == integrand]
    color = style.colors(label for label, _ in _lines(mine))
    fig, axes = style.panels(len(replicates))
    for ax, r in zip(axes, replicates):
        for label, line in _lines(mine):
            ax.errorbar(line["n"], line[f"coverage_r{r}"], yerr=line[f"coverage_r{r}_stderr"],
                        fmt="o-", ms=3, lw=1, capsize=2, color=color[label], label=label)
        ax.axhline(level, ls="--", lw=0.9, color="0.2", label=f"nominal {level:g}")
        ax.set_xscale("log", base=2)
        ax.set_xlabel("N (points per replicate)", fontsize=style.LABEL_SIZE)
        ax.set_ylabel(f"coverage of R = {r} intervals", fontsize=style.LABEL_SIZE)
        ax.tick_params(labelsize=style.LABEL_SIZE - 1)
        ax.grid(True, alpha=0.3)
        style.title(ax, f"{integrand}: R = {r}")
    _legend(fig, axes, heading="error bars: one binomial standard error")
    return fig
