"""The report's error-bar section: each group's Student-t interval of its mean at the largest
N (with the reasons it may not hold), and, for configs with ``coverage``, the measured coverage
of R-replicate intervals, the cells whose coverage falls below the level, and the coverage
plots. A function of the stored ``cells.csv`` only.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pandas as pd

from ..analysis.coverage import COVERAGE_RULE, coverage_limit
from ..analysis.group_fits import GROUP
from ..core.domains import DEFAULT_WARP
from ..experiment.store import PLOTS_DIR, ResultDir
from . import style
from .formatting import fmt, frame_table

_COVERAGE = re.compile(r"^coverage_r(\d+)$")


def replicate_counts(cells: pd.DataFrame) -> list[int]:
    """The R whose coverage the cells carry, in increasing order.

    Parameters
    ----------
    cells : pandas.DataFrame
        The cells table.

    Returns
    -------
    list of int
        R of every ``coverage_r<R>`` column (empty: no coverage measured).
    """
    return sorted(int(m.group(1)) for m in map(_COVERAGE.match, cells.columns) if m)


def _warps(rows: pd.DataFrame) -> list[str]:
    """The warp's label, or for the domain default the warp it resolved to (as the report's
    other tables show it)."""
    return [w if label == DEFAULT_WARP else label for w, label in zip(rows["warp"],
                                                                     rows["warp_label"])]


def _shown(value: float, stderr: float) -> str:
    return "—" if not math.isfinite(value) else f"{value:.3f} ± {stderr:.3f}"


def _interval_rows(cells: pd.DataFrame) -> pd.DataFrame:
    last = cells.sort_values("n", kind="stable").groupby(GROUP, sort=False).tail(1).sort_index()
    return pd.DataFrame({
        "integrand": last["integrand_label"], "dim": last["dim"], "layout": last["layout_label"],
        "warp": _warps(last), "N": last["n"], "mean": last["mean"].map(lambda v: fmt(v, 8)),
        "interval": [f"[{fmt(lo, 8)}, {fmt(hi, 8)}]"
                     for lo, hi in zip(last["ci_low"], last["ci_high"])],
        "exact": last["exact"].map(lambda v: fmt(v, 8)),
        "holds": [("yes" if lo <= x <= hi else "**no**") if math.isfinite(x) else "—"
                  for lo, hi, x in zip(last["ci_low"], last["ci_high"], last["exact"])],
        "flag": last["ci_flag"].fillna("none"),
    })


def coverage_table(cells: pd.DataFrame, n: int | None = None) -> pd.DataFrame:
    """Coverage ± its standard error per integrand x layout (x warp), a column per R.

    Parameters
    ----------
    cells : pandas.DataFrame
        The cells table with coverage columns.
    n : int, optional
        Show the cells at this N (default: each group's largest N).

    Returns
    -------
    pandas.DataFrame
        integrand, dim, layout, warp, N, then ``R = <R>`` columns (``p ± se``, bold when
        below the level by :data:`~stratbench.analysis.coverage.COVERAGE_RULE`), then the
        mean half-width at the largest R and the interval flag.
    """
    rs = replicate_counts(cells)
    picked = cells[cells["n"] == n] if n is not None else \
        cells.sort_values("n", kind="stable").groupby(GROUP, sort=False).tail(1).sort_index()
    table = pd.DataFrame({"integrand": picked["integrand_label"], "dim": picked["dim"],
                          "layout": picked["layout_label"], "warp": _warps(picked),
                          "N": picked["n"]})
    level = picked["coverage_level"]
    for r in rs:
        p, se, m = (picked[f"coverage_r{r}"], picked[f"coverage_r{r}_stderr"],
                    picked[f"coverage_r{r}_blocks"])
        table[f"R = {r}"] = [
            (f"**{_shown(a, b)}**" if a < coverage_limit(lv, int(k)) else _shown(a, b))
            if math.isfinite(a) else "—" for a, b, k, lv in zip(p, se, m, level)]
    table[f"half-width, R = {rs[-1]}"] = picked[f"half_width_r{rs[-1]}"].map(fmt)
    table["flag"] = picked["ci_flag"].fillna("none")
    return table


def _below(cells: pd.DataFrame) -> list[str]:
    lines = []
    for r in replicate_counts(cells):
        for _, c in cells.iterrows():
            p, blocks = c[f"coverage_r{r}"], c[f"coverage_r{r}_blocks"]
            if math.isfinite(p) and p < coverage_limit(c["coverage_level"], int(blocks)):
                lines.append(f"- {c['integrand_label']}, dim {int(c['dim'])}, "
                             f"{c['layout_label']}, N {int(c['n'])}, R {r}: "
                             f"{_shown(p, c[f'coverage_r{r}_stderr'])} of {int(blocks)} "
                             f"intervals (flag: {c['ci_flag'] if isinstance(c['ci_flag'], str) else 'none'})")
    return lines


def _plots(store: ResultDir, cells: pd.DataFrame) -> list[str]:
    if not style.available():
        return []
    from .coverage_plots import coverage_figure

    rs, level = replicate_counts(cells), float(cells["coverage_level"].iloc[0])
    made = []
    for integrand in cells["integrand_label"].unique():
        slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(integrand)).strip("_") or "plot"
        path = style.save_png(coverage_figure(cells, integrand, rs, level),
                              store.path(PLOTS_DIR) / f"coverage_{slug}.png")
        made.append(f"{PLOTS_DIR}/{path.name}")
    return made


def coverage_section(root: str | Path, cells: pd.DataFrame) -> str:
    """Write the error-bar section of a report, and its coverage plots.

    The text cites the finding that ordinary Student-t intervals from a modest number of RQMC
    replicates were very effective, more reliable than some bootstrap-t intervals [1]_, as
    summarised by [2]_.

    Parameters
    ----------
    root : str or pathlib.Path
        The result directory (``plots/coverage_<integrand>.png`` are written there with
        matplotlib, when the cells carry coverage).
    cells : pandas.DataFrame
        The cells table.

    Returns
    -------
    str
        The section's markdown; ``""`` for cells without interval columns (results stored
        before they existed).

    References
    ----------
    .. [1] P. L'Ecuyer, M. K. Nakayama, A. B. Owen and B. Tuffin, "Confidence intervals for
       randomized quasi-Monte Carlo estimators", Proceedings of the 2023 Winter Simulation
       Conference, pp. 445-456, 2023.
    .. [2] Z. Pan and A. B. Owen, "Skewness of a randomized quasi-Monte Carlo estimate",
       arXiv:2405.06136, 2024.
    """
    if "ci_low" not in cells or cells["ci_low"].isna().all():
        return ""
    level = float(cells["confidence"].iloc[0])
    lines = [
        "## Error bars: intervals of the mean and their coverage", "",
        f"Each group's cell at its largest N: the {100 * level:.4g}% Student-t interval of the "
        "mean of all its trials, mean ± t · s / √trials, and whether it holds the exact value. "
        "Flag: the reasons it may not hold its level, from the integrand's tail index (an "
        "infinite variance leaves nothing for s to estimate) and from the estimates' kurtosis "
        "(heavy-tailed estimates: rare trials dominate, and s is usually too small).", "",
        frame_table(_interval_rows(cells), format=str), ""]
    rs = replicate_counts(cells)
    if not rs:
        return "\n".join(lines)
    store = ResultDir(root)
    cover = float(cells["coverage_level"].iloc[0])
    kind = str(cells["coverage_interval"].iloc[0])
    name = "Student-t" if kind == "t" else "bootstrap-t"
    lines += [
        f"### Coverage of {100 * cover:.4g}% {name} intervals from R replicates", "",
        f"Each cell's trials in blocks of R consecutive trials (R = "
        f"{', '.join(map(str, rs))}): each block is one user's R randomized replicates and "
        "its interval; coverage is the fraction of blocks whose interval holds the exact "
        "value, ± its binomial standard error sqrt(p (1 − p) / blocks). The blocks of "
        "different R share the cell's trials. Bold: below the level, where " + COVERAGE_RULE
        + ". As Pan and Owen (2024) summarise L'Ecuyer, Nakayama, Owen and Tuffin (2023), "
        "ordinary Student-t 95% intervals from a modest number of RQMC replicates were very "
        "effective, even more reliable than some bootstrap-t intervals; the table says where "
        "that holds here and where it fails.", "",
        "At each group's largest N:", "", frame_table(coverage_table(cells), format=str), ""]
    below = _below(cells)
    lines += ["Every cell below the level:" if below else "No cell's coverage is below the "
              "level.", ""] + below + ([""] if below else [])
    made = _plots(store, cells)
    if made:
        lines += ["Coverage against N, a panel per R, one line per layout; dashed: the "
                  "nominal level.", ""] + [f"![{Path(p).stem}]({p})" for p in made] + [""]
    return "\n".join(lines)
