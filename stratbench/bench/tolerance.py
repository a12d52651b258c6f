"""Integration to a tolerance (:func:`stratbench.integrate`): per layout, what it costs to reach
each tolerance (points per replicate, integrand evaluations and seconds, medians over runs),
how often it gets there within ``max_n``, and how often the final interval of the runs that
stop covers the exact value: the stopping rule's own coverage, below the fixed-n coverage
when it stops early on an interval that happens to be narrow.

Each run integrates to the tightest tolerance once; a stage's stream does not depend on the
tolerance, so the first stage meeting each looser tolerance is exactly where a run to that
tolerance would stop (:func:`stratbench.analysis.integrate.first_within`).
"""

from __future__ import annotations

import math
import statistics

import pandas as pd

from .. import integrands
from ..analysis.integrate import first_within, integrate
from ..core.streams import derive_seed
from .part import Part, Table

FILE = "tolerance.csv"
COLUMNS = ["integrand", "smoothness", "dim", "layout", "abs_tol", "replicates", "level", "runs",
           "reached", "n", "evaluations", "seconds", "covered", "coverage", "coverage_stderr"]


def _median(values: list) -> float:
    return float(statistics.median(values)) if values else math.nan


def _measure(cfg, context) -> dict:
    rows = []
    tightest = min(cfg.tolerances)
    for name in cfg.integrands:
        f = integrands.get(name, dim=cfg.dim)
        for layout in cfg.layouts:
            context.say(f"tolerance: {layout} on {name}")
            results = [integrate(f, layout, dim=cfg.dim, abs_tol=tightest,
                                 replicates=cfg.replicates, level=cfg.level, max_n=cfg.max_n,
                                 seed=derive_seed(context.seed, name, layout, run),
                                 device=context.device)
                       for run in range(cfg.runs)]
            for tol in sorted(cfg.tolerances, reverse=True):
                stops = [r.steps[i] for r in results
                         if (i := first_within(r.steps, abs_tol=tol)) is not None]
                covered = sum(abs(s.estimate - f.exact) <= s.half_width for s in stops)
                p = covered / len(stops) if stops else math.nan
                rows.append({
                    "integrand": name, "smoothness": f.smoothness, "dim": cfg.dim,
                    "layout": layout, "abs_tol": tol, "replicates": cfg.replicates,
                    "level": cfg.level, "runs": cfg.runs, "reached": len(stops),
                    "n": _median([s.n for s in stops]),
                    "evaluations": _median([s.evaluations for s in stops]),
                    "seconds": _median([s.seconds for s in stops]), "covered": covered,
                    "coverage": p,
                    "coverage_stderr": math.sqrt(p * (1 - p) / len(stops)) if stops else math.nan})
    return {FILE: pd.DataFrame(rows, columns=COLUMNS)}


def _cost(table: pd.DataFrame) -> pd.DataFrame:
    """Layout rows, a column per tolerance: median n, evaluations and seconds (and the runs
    that got there when not all did)."""
    def shown(row) -> str:
        if not row["reached"]:
            return "not reached"
        cell = f"n {row['n']:.0f}: {row['evaluations']:.3g} evals, {row['seconds']:.2g} s"
        return cell if row["reached"] == row["runs"] else f"{cell}, {row['reached']}/{row['runs']}"

    table = table.assign(shown=table.apply(shown, axis=1),
                         tol=table["abs_tol"].map(lambda t: f"{t:.0e}"))
    wide = table.pivot_table(index=["integrand", "layout"], columns="tol", values="shown",
                             aggfunc="first", sort=False)
    wide = wide[sorted(wide.columns, key=float, reverse=True)]
    return wide.reset_index()


def _coverage(table: pd.DataFrame) -> pd.DataFrame:
    """Layout rows, a column per tolerance: the final intervals' coverage ± its standard error."""
    table = table.assign(
        shown=[f"{p:.2f} ± {se:.2f} ({k})" if k else "—"
               for p, se, k in zip(table["coverage"], table["coverage_stderr"], table["reached"])],
        tol=table["abs_tol"].map(lambda t: f"{t:.0e}"))
    wide = table.pivot_table(index=["integrand", "layout"], columns="tol", values="shown",
                             aggfunc="first", sort=False)
    wide = wide[sorted(wide.columns, key=float, reverse=True)]
    return wide.reset_index()


def _cost_text(table: pd.DataFrame, config: dict) -> str:
    first = table.iloc[0]
    return (f"`stratbench.integrate` with R = {int(first['replicates'])} replicates per stage, "
            f"{100 * first['level']:g}% Student-t intervals, n doubled from 64 (or raised to the "
            f"layout's next admissible count) up to max_n, in dim {int(first['dim'])}, "
            f"{int(first['runs'])} runs per layout: the median integrand evaluations over all "
            "stages and seconds (and the final stage's median n per replicate) until the half-width is at most each absolute tolerance; "
            "\"k/runs\" where only k runs got there within max_n.")


def _coverage_text(table: pd.DataFrame, config: dict) -> str:
    return ("The stopping rule's coverage: the fraction of the runs that stopped at each "
            "tolerance whose final interval holds the exact value (± its binomial standard "
            "error; in parentheses, the runs that stopped). It is below the fixed-n interval's "
            "level where a run stops at the first stage whose interval happens to be narrow.")


PART = Part("tolerance", "Integration to a tolerance: cost and the stopping rule's coverage",
            (FILE,), _measure,
            (Table(FILE, _cost_text, view=_cost), Table(FILE, _coverage_text, view=_coverage)))
