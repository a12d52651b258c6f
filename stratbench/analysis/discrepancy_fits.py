"""Exponents of the mean squared discrepancies in N, one row per group and kind, beside the
variance slopes of :mod:`stratbench.analysis.group_fits`."""

from __future__ import annotations

import math

import pandas as pd

from ..core.errors import StratbenchValueError
from ..core.stats import SLOPE_CONFIDENCE
from ..quality import KINDS
from .power_law import fit_convergence, verdict
from .group_fits import GROUP, MIN_POINTS, with_techniques

#: the cells-table column of the layout's own exponent of E D^2 in N (every kind alike:
#: :meth:`stratbench.samplers.Sampler.discrepancy_slope`)
EXPECTED_COLUMN = "expected_discrepancy_slope"
QUALITY_FIT_COLUMNS = GROUP + ["layout", "kind", "points", "n_min", "n_max", "slope", "stderr",
                               "ci_low", "ci_high", "confidence", "expected", "verdict"]


def _expected(group: pd.DataFrame) -> float | None:
    """The layout's own discrepancy exponent, as the run stored it (None: none declared, or a
    table written before layouts declared one)."""
    if EXPECTED_COLUMN not in group:
        return None
    value = group[EXPECTED_COLUMN].iloc[0]
    return None if value is None or pd.isna(value) else float(value)


def quality_kinds(cells: pd.DataFrame) -> list[str]:
    """List the discrepancy kinds a cells table carries.

    Parameters
    ----------
    cells : pandas.DataFrame
        A cells table; a kind is carried when it has a ``discrepancy_<kind>`` column.

    Returns
    -------
    list of str
        The kinds, in the order of :data:`stratbench.quality.KINDS`.
    """
    return [kind for kind in KINDS if f"discrepancy_{kind}" in cells.columns]


def quality_fit_table(cells: pd.DataFrame) -> pd.DataFrame:
    """Fit the mean squared discrepancies' exponents in N, per group and kind.

    For each kind and each integrand x dim x layout x warp group, log E D^2 is fitted against
    log N, weighted by the means' standard errors, with intervals at
    :data:`~stratbench.core.stats.SLOPE_CONFIDENCE`, and compared with the layout's expected
    exponent.

    Parameters
    ----------
    cells : pandas.DataFrame
        A cells table with ``n``, ``dim``, ``sampler``, the
        :data:`~stratbench.analysis.group_fits.GROUP` columns and, per kind, ``discrepancy_<kind>``
        and ``discrepancy_<kind>_stderr``.

    Returns
    -------
    pandas.DataFrame
        One row per kind and group, columns :data:`QUALITY_FIT_COLUMNS`; the verdict is
        "too few n" below :data:`~stratbench.analysis.group_fits.MIN_POINTS` distinct n and
        ``"no fit: ..."`` where no slope can be fitted.
    """
    rows = []
    cells = with_techniques(cells)
    for kind in quality_kinds(cells):
        mean, se = f"discrepancy_{kind}", f"discrepancy_{kind}_stderr"
        for keys, group in cells.groupby(GROUP, sort=False):
            group = group.sort_values("n")
            layout = group["sampler"].iloc[0]
            expected = _expected(group)
            row = dict(zip(GROUP, keys), layout=layout, kind=kind,
                       points=int(group["n"].nunique()), n_min=int(group["n"].min()),
                       n_max=int(group["n"].max()), slope=math.nan, stderr=math.nan,
                       ci_low=math.nan, ci_high=math.nan, confidence=math.nan,
                       expected=expected, verdict="too few n")
            if row["points"] >= MIN_POINTS:
                try:
                    fit = fit_convergence(group["n"], group[mean], group[se],
                                          confidence=SLOPE_CONFIDENCE)
                except StratbenchValueError as exc:
                    row["verdict"] = f"no fit: {exc}"
                else:
                    row.update(slope=fit.slope, stderr=fit.stderr, ci_low=fit.ci_low,
                               ci_high=fit.ci_high, confidence=fit.confidence,
                               verdict=verdict(fit, expected))
            rows.append(row)
    return pd.DataFrame(rows, columns=QUALITY_FIT_COLUMNS)
