"""Slope fits per group of cells: one row per integrand x dim x layout x warp.

The expected slope of a warped integrand uses the integrand's own smoothness class (a smooth
warp of a smooth integrand keeps it smooth; a warp that makes f/p constant gives zero
variance, reported as such).

Intervals are at :data:`stratbench.core.stats.SLOPE_CONFIDENCE` (99.99%, the level of
:mod:`stratbench.testing`): a 1e-4 false-alarm rate per verdict, so a report of K fits
expects at most about K x 1e-4 spurious "faster" or "slower" verdicts (Bonferroni).

A layout whose variance carries a log factor, Var ~ N^a (log N)^b (scrambled nets: b = d - 1
for smooth f), reaches the slope a only asymptotically; over a finite range of N the
least-squares slope of log(N^a (log N)^b) on log N is shallower (:func:`finite_n_slope`). A
fit whose interval excludes a but reaches the band between a and that finite-N prediction is
reported as :data:`LOG_FACTOR_VERDICT`, not as slower.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd


from ..core.errors import StratbenchValueError
from ..core.stats import FALSE_ALARM, SLOPE_CONFIDENCE, Z, normal_isf
from .power_law import ConvergenceFit, fit_convergence, fit_power_law, verdict
from .moments import kurtosis_z
from .theory import halving_factor

HEAVY_TAIL_VERDICT = "infinite variance: no slope"
ZERO_VARIANCE_VERDICT = "zero variance (exact)"
TOO_FEW_VERDICT = "too few n"
LOG_FACTOR_VERDICT = "pre-asymptotic: log factor"
BIASED_VERDICT = "biased: the mean misses the exact value"
#: the rule that flags a biased cell, stated once (reports quote it)
BIAS_RULE = (f"a cell whose mean misses the exact value by more than {Z:.2f} standard errors "
             f"(a {FALSE_ALARM:.0e} two-sided false-alarm rate per cell), and by more than "
             f"rounding, is biased: its group gets no slope verdict")
#: the heavy-tailed-errors warning: its rule, stated once (reports quote it)
HEAVY_ERRORS_RULE = (
    "a cell's error kurtosis m4/m2² (3 for a normal law) lies above what as many normal "
    "trials reach with probability 1e-5 (Anscombe and Glynn 1983, one-sided); its variance "
    "estimate then settles slowly, and the slope's interval may be too narrow")
#: the z score above which a cell's errors count as heavy-tailed (one-sided, FALSE_ALARM)
HEAVY_ERRORS_Z = normal_isf(FALSE_ALARM)
#: fewest distinct n a slope is fitted to
MIN_POINTS = 3
GROUP = ["integrand_label", "dim", "layout_label", "warp_label", "technique_label"]
#: the technique of a cells table stored before techniques existed
PLAIN_TECHNIQUE = "plain"
FIT_COLUMNS = [
    "integrand", "integrand_label", "dim", "layout", "layout_label", "warp", "warp_label",
    "smoothness", "points", "n_min", "n_max", "slope", "stderr", "ci_low", "ci_high",
    "confidence", "expected", "verdict", "halving_factor", "fitted_halving_factor",
    "asymptotic_slope", "asymptotic_stderr", "asymptotic_ci_low", "asymptotic_ci_high",
    "asymptotic_n_min", "asymptotic_n_max", "asymptotic_verdict", "pre_asymptotic",
    "cost_exponent", "max_share", "tail_index", "tail_variance",
    "log_power", "finite_n_slope", "asymptotic_finite_n_slope",
    "kurtosis", "kurtosis_n", "heavy_errors", "biased_cells", "warning",
    "technique", "technique_label",
]


def with_techniques(cells: pd.DataFrame) -> pd.DataFrame:
    """Give a cells table its technique columns: a table stored before techniques existed
    ran every cell plain.

    Parameters
    ----------
    cells : pandas.DataFrame
        A cells table.

    Returns
    -------
    pandas.DataFrame
        ``cells`` itself if it has ``technique`` and ``technique_label``, else a copy with
        the missing ones set to ``"plain"``.
    """
    missing = [c for c in ("technique", "technique_label") if c not in cells.columns]
    return cells.assign(**{c: PLAIN_TECHNIQUE for c in missing}) if missing else cells


#: rounding allowance of a cell's mean, in units of its dtype's epsilon times sqrt(n) times
#: the integral's size: sums of n rounded values err by about sqrt(n) roundings
ROUNDING_UNITS = 16


def biased_cells(group: pd.DataFrame) -> pd.DataFrame:
    """Select the cells whose mean misses the exact value, by :data:`BIAS_RULE`.

    A cell is biased when ``|bias_z|`` exceeds :data:`~stratbench.core.stats.Z` and ``|bias|``
    exceeds rounding, ``ROUNDING_UNITS * eps * sqrt(n) * |I|`` (an estimator exact up to
    float64 rounding has a tiny standard error, so its last-digit error would read as many
    standard errors).

    Parameters
    ----------
    group : pandas.DataFrame
        Cells, one per row, with the columns of a sweep
        (:data:`~stratbench.analysis.sweep.COLUMNS`): ``bias_z``, ``bias``, ``n``, ``exact``
        and, where present, ``abs_exact`` (the integral's size) and ``dtype`` (the rounding
        unit: float32 or float64).

    Returns
    -------
    pandas.DataFrame
        The biased rows of ``group`` (none when it has no ``bias_z`` column).
    """
    if "bias_z" not in group:
        return group.iloc[:0]
    eps = group["dtype"].map(lambda d: 1.2e-7 if str(d) == "float32" else 2.3e-16) \
        if "dtype" in group else 2.3e-16
    size = group["abs_exact"].where(group["abs_exact"].notna(), group["exact"].abs()) \
        if "abs_exact" in group else group["exact"].abs()
    rounding = ROUNDING_UNITS * eps * group["n"] ** 0.5 * size
    return group[(group["bias_z"].abs() > Z) & (group["bias"].abs() > rounding)]


def heavy_tail(group: pd.DataFrame) -> bool:
    """Tell whether the group's variance is infinite, so that no slope means anything.

    The rule (one place): the tail index of h = f(T(u)) / p(T(u)) (Hill's estimator [1]_,
    :func:`stratbench.analysis.integrand_tail`, stored per cell) has its whole
    1 - 1e-4 interval below 2. Heavy-tailed *estimates* of a finite variance (a few bad
    scrambles of a Sobol' set, say: large ``max_share``) are not this; they only widen the
    variance's standard error, which the fit's weights already carry.

    Parameters
    ----------
    group : pandas.DataFrame
        The cells of one integrand x dim x layout x warp group; the verdict is read from the
        ``tail_variance`` column (absent: not diagnosed).

    Returns
    -------
    bool
        True if any cell's ``tail_variance`` is "infinite".

    References
    ----------
    .. [1] B. M. Hill, "A simple general approach to inference about the tail of a
       distribution", The Annals of Statistics, vol. 3, no. 5, pp. 1163-1174, 1975.
    """
    return "tail_variance" in group and bool((group["tail_variance"] == "infinite").any())


def zero_variance(group: pd.DataFrame) -> bool:
    """Tell whether the group's estimates have zero variance (e.g. p proportional to f).

    No slope can be fitted to rounding noise.

    Parameters
    ----------
    group : pandas.DataFrame
        The cells of one group, with ``mean`` and ``variance`` columns.

    Returns
    -------
    bool
        True if in every row the standard deviation of the trials is at most 1e-12 times
        ``|mean|``: the estimates agree to about 12 digits.
    """
    scale = np.maximum(group["mean"].abs(), 1e-300)
    return bool((np.sqrt(group["variance"].clip(lower=0)) <= 1e-12 * scale).all())


def _nan_fit(prefix: str = "") -> dict:
    keys = ["slope", "stderr", "ci_low", "ci_high", "n_min", "n_max"]
    return {f"{prefix}{k}": math.nan for k in keys}


def _fit_columns(fit, prefix: str = "") -> dict:
    return {f"{prefix}slope": fit.slope, f"{prefix}stderr": fit.stderr,
            f"{prefix}ci_low": fit.ci_low, f"{prefix}ci_high": fit.ci_high,
            f"{prefix}n_min": fit.n_min, f"{prefix}n_max": fit.n_max}


def _expected(first: pd.Series) -> float | None:
    """The layout's own theory, as the run stored it (None: the table carries none; a layout's
    name alone does not say its parameters, so no theory is guessed from it)."""
    value = first.get("expected_slope")
    return None if value is None or pd.isna(value) else float(value)


def _log_power(first: pd.Series) -> float:
    """The power b of the layout's (log N)^b factor, as the run stored it (0 when the table
    carries none)."""
    value = first.get("log_power")
    return 0.0 if value is None or pd.isna(value) else float(value)


def finite_n_slope(expected: float | None, log_power: float, ns) -> float | None:
    """The slope a fit over ``ns`` would show if Var = C N^a (log N)^b exactly.

    The least-squares slope of log(N^a (log N)^b) = a log N + b log log N on log N over the
    distinct ``ns`` above 1: a plus b times the slope of log log N on log N (positive, so a
    positive b makes the finite-N slope shallower than a).

    Parameters
    ----------
    expected : float or None
        The asymptotic slope a (None: no theory, returns None).
    log_power : float
        The power b of the log factor.
    ns : array-like
        The sample counts of the fit.

    Returns
    -------
    float or None
        The finite-N slope; ``expected`` itself when ``log_power`` is 0 or fewer than two
        distinct ``ns`` exceed 1.

    Examples
    --------
    >>> round(finite_n_slope(-3.0, 1.0, [16, 64, 256, 1024, 4096, 16384]), 3)
    -2.823
    >>> finite_n_slope(-2.0, 0.0, [16, 64])
    -2.0
    """
    if expected is None:
        return None
    x = np.log(np.unique(np.asarray(ns, dtype=float)))
    x = x[x > 0]
    if not log_power or len(x) < 2:
        return float(expected)
    centred = x - x.mean()
    lift = float(np.dot(centred, np.log(x)) / np.dot(centred, centred))
    return float(expected) + float(log_power) * lift


def slope_verdict(fit: ConvergenceFit, expected: float | None,
                  finite_n: float | None) -> str:
    """Compare a fitted slope with the theory's, allowing for a log factor.

    The verdict of :func:`stratbench.analysis.verdict`, except that a "slower" fit whose
    interval reaches the band between ``expected`` and the finite-N prediction is
    :data:`LOG_FACTOR_VERDICT`.

    Parameters
    ----------
    fit : ConvergenceFit
        The fit.
    expected : float or None
        The asymptotic slope theory predicts (None: no theory).
    finite_n : float or None
        The slope theory predicts over the fitted range of N (:func:`finite_n_slope`; None
        without a theory).

    Returns
    -------
    str
        "consistent", "faster", "slower", "no theory" or :data:`LOG_FACTOR_VERDICT`.
    """
    outcome = verdict(fit, expected)
    if (outcome == "slower" and finite_n is not None and finite_n > expected
            and fit.ci_low <= finite_n):
        return LOG_FACTOR_VERDICT
    return outcome


def heavy_errors(group: pd.DataFrame) -> tuple[float, int | None, bool]:
    """Find heavy-tailed errors in a group, by :data:`HEAVY_ERRORS_RULE`.

    These are heavy-tailed *estimates* (a few bad scrambles of a linearly scrambled Sobol' set
    in low dimensions), not an infinite variance (:func:`heavy_tail`): the slope is still
    fitted, with a warning.

    Parameters
    ----------
    group : pandas.DataFrame
        The cells of one group, with ``kurtosis``, ``n`` and ``trials`` columns.

    Returns
    -------
    kurtosis : float
        The group's largest error kurtosis (NaN without a ``kurtosis`` column or value).
    n : int or None
        The N of the cell where it occurs (None as for ``kurtosis``).
    heavy : bool
        Whether any cell's kurtosis z score (:func:`~stratbench.analysis.moments.kurtosis_z`)
        exceeds :data:`HEAVY_ERRORS_Z`.
    """
    if "kurtosis" not in group or not group["kurtosis"].notna().any():
        return math.nan, None, False
    worst = group.loc[group["kurtosis"].idxmax()]
    trials = group["trials"] if "trials" in group else pd.Series(0, index=group.index)
    flagged = any(kurtosis_z(float(k), int(r)) > HEAVY_ERRORS_Z
                  for k, r in zip(group["kurtosis"], trials) if pd.notna(k))
    return float(worst["kurtosis"]), int(worst["n"]), flagged


def _fitted_ns(ns, fit: ConvergenceFit):
    return [n for n in ns if fit.n_min <= n <= fit.n_max]


def fit_group(group: pd.DataFrame) -> dict:
    """Fit the slopes of one integrand x dim x layout x warp group of cells.

    Two fits of log variance on log n (:func:`stratbench.fit_convergence`, weighted by the
    variances' standard errors, intervals at :data:`~stratbench.core.stats.SLOPE_CONFIDENCE`):
    over every n, and over the asymptotic window; the verdict compares each interval with the
    expected slope (:func:`slope_verdict`). The cost exponent is the slope of seconds against
    n. Heavy-tailed errors and biased cells add a ``warning`` (:func:`heavy_errors`,
    :func:`biased_cells`).

    Parameters
    ----------
    group : pandas.DataFrame
        The group's cells, one row per n: the columns of a sweep
        (:data:`~stratbench.analysis.sweep.COLUMNS`) and the experiment's labels
        (``integrand_label``, ``layout_label``, ``warp_label``; ``expected_slope``,
        ``log_power`` and ``additive`` where the run stored them).

    Returns
    -------
    dict
        The fits row, keyed by names of :data:`FIT_COLUMNS` (those a group cannot fill are
        left out and read as NaN in :func:`fit_table`); its ``verdict`` is also
        :data:`TOO_FEW_VERDICT`, :data:`ZERO_VARIANCE_VERDICT`, :data:`HEAVY_TAIL_VERDICT`,
        :data:`BIASED_VERDICT` or ``"no fit: ..."`` where a slope cannot be judged.
    """
    group = group.sort_values("n")
    first = group.iloc[0]
    dim = int(first["dim"])
    expected = _expected(first)
    log_power = _log_power(first)
    kurtosis, kurtosis_n, heavy = heavy_errors(group)
    row = {
        "integrand": first["integrand"], "integrand_label": first["integrand_label"],
        "dim": dim, "layout": first["sampler"], "layout_label": first["layout_label"],
        "warp": first["warp"], "warp_label": first["warp_label"],
        "technique": first.get("technique", PLAIN_TECHNIQUE),
        "technique_label": first.get("technique_label", PLAIN_TECHNIQUE),
        "smoothness": first["smoothness"], "points": int(group["n"].nunique()),
        "confidence": SLOPE_CONFIDENCE, "expected": expected,
        "halving_factor": halving_factor(expected),
        "max_share": float(group["max_share"].max()),
        "tail_index": float(first["tail_index"]) if "tail_index" in group else math.nan,
        "tail_variance": first["tail_variance"] if "tail_variance" in group else None,
        **_nan_fit(), **_nan_fit("asymptotic_"),
        "n_min": int(group["n"].min()), "n_max": int(group["n"].max()),
        "log_power": log_power, "finite_n_slope": math.nan,
        "asymptotic_finite_n_slope": math.nan, "kurtosis": kurtosis, "kurtosis_n": kurtosis_n,
        "heavy_errors": heavy,
        "warning": f"heavy-tailed errors (kurtosis {kurtosis:.3g} at N = {kurtosis_n})"
        if heavy else None,
    }
    biased = biased_cells(group)
    row["biased_cells"] = len(biased)
    if len(biased):
        worst = biased.loc[biased["bias_z"].abs().idxmax()]
        flagged = (f"biased at n = {', '.join(str(int(n)) for n in biased['n'])}: the mean "
                   f"misses the exact value by up to {abs(worst['bias_z']):.3g} standard errors"
                   f" (bias {worst['bias']:.3g} at n = {int(worst['n'])})")
        row["warning"] = flagged if row["warning"] is None else f"{row['warning']}; {flagged}"
    ns, var, se = group["n"].to_numpy(), group["variance"].to_numpy(), \
        group["variance_stderr"].to_numpy()
    if row["points"] < MIN_POINTS:
        return {**row, "verdict": TOO_FEW_VERDICT, "asymptotic_verdict": TOO_FEW_VERDICT}
    if zero_variance(group):
        return {**row, "verdict": ZERO_VARIANCE_VERDICT,
                "asymptotic_verdict": ZERO_VARIANCE_VERDICT}
    try:
        whole = fit_convergence(ns, var, se, confidence=SLOPE_CONFIDENCE)
        tail = fit_convergence(ns, var, se, window="asymptotic", confidence=SLOPE_CONFIDENCE)
    except StratbenchValueError as exc:
        return {**row, "verdict": f"no fit: {exc}", "asymptotic_verdict": f"no fit: {exc}"}
    finite_n = finite_n_slope(expected, log_power, _fitted_ns(ns, whole))
    tail_finite_n = finite_n_slope(expected, log_power, _fitted_ns(ns, tail))
    row.update(_fit_columns(whole), **_fit_columns(tail, "asymptotic_"),
               confidence=whole.confidence, verdict=slope_verdict(whole, expected, finite_n),
               asymptotic_verdict=slope_verdict(tail, expected, tail_finite_n),
               finite_n_slope=math.nan if finite_n is None else finite_n,
               asymptotic_finite_n_slope=math.nan if tail_finite_n is None else tail_finite_n,
               fitted_halving_factor=halving_factor(whole.slope),
               pre_asymptotic=tail.pre_asymptotic)
    try:
        row["cost_exponent"] = fit_power_law(ns, group["seconds"].to_numpy()).slope
    except StratbenchValueError:
        pass
    if heavy_tail(group):
        row.update(verdict=HEAVY_TAIL_VERDICT, asymptotic_verdict=HEAVY_TAIL_VERDICT)
    elif len(biased):
        row.update(verdict=BIASED_VERDICT, asymptotic_verdict=BIASED_VERDICT)
    return row


def fit_table(cells: pd.DataFrame) -> pd.DataFrame:
    """Fit every integrand x dim x layout x warp x technique group of a cells table.

    Parameters
    ----------
    cells : pandas.DataFrame
        The cells table of a run, as :func:`fit_group` reads it.

    Returns
    -------
    pandas.DataFrame
        One :func:`fit_group` row per group (the columns :data:`GROUP`), in the order the
        groups first appear in ``cells``; columns :data:`FIT_COLUMNS`.
    """
    cells = with_techniques(cells)
    rows = [fit_group(g) for _, g in cells.groupby(GROUP, sort=False)]
    return pd.DataFrame(rows, columns=FIT_COLUMNS)
