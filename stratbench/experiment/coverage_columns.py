"""Error bars in experiments: each cell's Student-t interval of its mean (with the reasons it
may not hold), and, when a config asks for ``coverage``, the measured coverage of R-replicate
intervals (the statistics are :mod:`stratbench.analysis.intervals` and
:mod:`stratbench.analysis.coverage`'; this module names the columns).

Columns of every cell: ``confidence``, ``ci_low``, ``ci_high``, ``ci_flag`` (the reasons of
:func:`~stratbench.analysis.intervals.interval_warning`, or ``"none"``). With
``coverage: {replicates: [5, 10, 30]}``, for each R: ``coverage_r5`` (the fraction of the
cell's ``trials // 5`` blocks of 5 consecutive trials whose interval holds the exact value),
``coverage_r5_stderr`` (binomial), ``coverage_r5_blocks`` and ``half_width_r5`` (the mean
half-width); and ``coverage_level``, ``coverage_interval`` once.
"""

from __future__ import annotations

import math

import torch

from ..analysis.coverage import block_coverage, bootstrap_generator
from ..analysis.intervals import interval_warning, mean_interval

#: the interval columns of every cell
INTERVAL_COLUMNS = ["confidence", "ci_low", "ci_high", "ci_flag"]
#: ``ci_flag`` of a cell with no sign against its interval (a word: "" reads back as NaN)
NO_FLAG = "none"


def coverage_column(replicates: int, what: str = "coverage") -> str:
    """Name a coverage column of the cells table.

    Parameters
    ----------
    replicates : int
        R, replicates per interval.
    what : {"coverage", "stderr", "blocks", "half_width"}
        Which figure.

    Returns
    -------
    str
        ``coverage_r<R>``, ``coverage_r<R>_stderr``, ``coverage_r<R>_blocks`` or
        ``half_width_r<R>``.

    Examples
    --------
    >>> coverage_column(5), coverage_column(5, "stderr"), coverage_column(5, "half_width")
    ('coverage_r5', 'coverage_r5_stderr', 'half_width_r5')
    """
    if what == "half_width":
        return f"half_width_r{replicates}"
    return f"coverage_r{replicates}" + ("" if what == "coverage" else f"_{what}")


def interval_columns(estimates: torch.Tensor, row: dict, confidence: float) -> dict:
    """A cell's interval of its mean and the reasons it may fail.

    Parameters
    ----------
    estimates : torch.Tensor
        ``(trials,)``: the cell's trial estimates.
    row : dict
        The cell's row so far (its ``tail_variance``, ``tail_index``, ``kurtosis``,
        ``trials``).
    confidence : float
        Two-sided level, in (0, 1).

    Returns
    -------
    dict
        :data:`INTERVAL_COLUMNS` (``ci_flag`` is :data:`NO_FLAG` when no reason is seen).
    """
    low, high = mean_interval(estimates, confidence)
    flag = interval_warning(row.get("tail_variance"), row.get("tail_index", math.nan),
                            row.get("kurtosis", math.nan), row["trials"])
    return {"confidence": confidence, "ci_low": low, "ci_high": high,
            "ci_flag": flag or NO_FLAG}


def coverage_columns(estimates: torch.Tensor, exact: float | None, spec, seed: int) -> dict:
    """A cell's coverage columns for every R of the config's ``coverage``.

    Parameters
    ----------
    estimates : torch.Tensor
        ``(trials,)``: the cell's trial estimates, in trial order.
    exact : float or None
        The integrand's exact value (None or NaN: the columns are NaN).
    spec : CoverageSpec or None
        The config's ``coverage`` (None: no columns).
    seed : int
        The cell's seed (the bootstrap's resamples derive from it).

    Returns
    -------
    dict
        The columns named by :func:`coverage_column`, plus ``coverage_level`` and
        ``coverage_interval``; empty without a spec.
    """
    if spec is None:
        return {}
    out = {"coverage_level": spec.level, "coverage_interval": spec.interval}
    known = exact is not None and math.isfinite(exact)
    for r in spec.replicates:
        if known:
            scored = block_coverage(estimates, exact, r, spec.level, spec.interval,
                                    bootstrap_generator(seed))
            figures = (scored.coverage, scored.stderr, scored.blocks, scored.half_width)
        else:
            figures = (math.nan, math.nan, len(estimates) // r, math.nan)
        out.update(zip((coverage_column(r, w) for w in ("coverage", "stderr", "blocks",
                                                         "half_width")), figures))
    return out
