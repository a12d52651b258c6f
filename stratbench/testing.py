"""pytest assertions for a user's own samplers and integrands: convergence slopes, the
coverage of replicate error bars (:func:`assert_coverage`), and the conformance suite every
layout passes (:func:`check_sampler`, as scikit-learn ships ``check_estimator``).

>>> from stratbench.testing import assert_convergence
>>> fit = assert_convergence(lambda x: x.exp().prod(-1), "jittered", dim=2,
...                          ns=[16, 64, 256, 1024], trials=100, expected=-2.0)
"""

from __future__ import annotations

import pandas as pd
import torch

from .analysis import ConvergenceFit, expected_slope, fit_convergence, sweep, verdict
from .analysis.coverage import COVERAGE_RULE, CoverageResult, coverage, coverage_limit
from .analysis.intervals import check_level
from .core.errors import StratbenchValueError
from .conformance import CHECKS, ConformanceError, ConformanceReport, check_sampler
from .engine.trials import resolve_cell

__all__ = ["assert_convergence", "assert_slope_below", "measure_convergence", "check_sampler",
           "CHECKS", "ConformanceError", "ConformanceReport", "ConvergenceAssertionError",
           "assert_coverage", "CoverageAssertionError"]

from .core.stats import SLOPE_CONFIDENCE as DEFAULT_CONFIDENCE  # noqa: E402


class ConvergenceAssertionError(AssertionError):
    """A fitted slope whose interval excludes the expected one (or the bound).

    Parameters
    ----------
    message : str
        The fitted slope, its interval, the expectation and the table of variances.
    fit : ConvergenceFit
        The fit that failed.
    table : pandas.DataFrame
        The sweep it was fitted to (:func:`stratbench.sweep`'s columns).
    """

    def __init__(self, message: str, fit: ConvergenceFit, table: pd.DataFrame):
        super().__init__(message)
        self.fit = fit
        self.table = table


def _describe(label: str, fit: ConvergenceFit, expected: float, table: pd.DataFrame) -> str:
    rows = table[["n", "variance", "variance_stderr", "seconds"]].to_string(index=False)
    return (
        f"{label}: fitted slope {fit.slope:.4f} +- {fit.stderr:.4f}, "
        f"{100 * fit.confidence:.4g}% CI [{fit.ci_low:.4f}, {fit.ci_high:.4f}] over "
        f"n = {fit.n_min}..{fit.n_max}; expected {expected:.4f} ({verdict(fit, expected)})\n{rows}"
    )


def measure_convergence(
    integrand, sampler, *, dim, ns, trials, seed=0, warp=None, dtype=torch.float64,
    confidence=DEFAULT_CONFIDENCE, window="all",
):
    """Sweep a layout over ``ns`` on an integrand and fit the slope of its variance.

    Parameters
    ----------
    integrand : str, Integrand or callable
        As for :func:`stratbench.run_trials`: a registered name, an instance, or a callable
        of ``(..., dim)`` points.
    sampler : str or Sampler
        A registered layout or the user's own :class:`stratbench.samplers.Sampler` subclass.
    dim : int
        Dimension of the cube.
    ns : sequence of int
        The n of the sweep (each rounded to the layout's nearest admissible count).
    trials : int
        Independent trials at each n.
    confidence : float, default 1 - 1e-4
        Two-sided confidence of the slope's interval
        (:data:`~stratbench.core.stats.SLOPE_CONFIDENCE`); the false-alarm rate is
        ``1 - confidence``.
    seed : int, default 0
        The sweep's seed.
    warp : str or Warp, optional
        Importance-sampling warp (default: none, the identity).
    window : {"all", "asymptotic"}
        Fit every n, or drop the pre-asymptotic small n (see
        :func:`stratbench.fit_power_law`).
    dtype : torch.dtype, default torch.float64
        float64 or float32 points.

    Returns
    -------
    fit : ConvergenceFit
        The slope of log variance against log N and its interval.
    table : pandas.DataFrame
        The sweep (:func:`stratbench.sweep`), one row per n used.
    f : Integrand
        The integrand resolved.
    layout : Sampler
        The layout resolved.
    label : str
        The cell in words, for messages.
    """
    f, layout, density = resolve_cell(integrand, sampler, warp, dim)
    table = sweep(f, layout, dim=dim, ns=ns, trials=trials, seed=seed, warp=density, dtype=dtype)
    fit = fit_convergence(table["n"], table["variance"], table["variance_stderr"],
                          confidence=confidence, window=window)
    label = f"{layout.name} on {f.name} (dim {dim}, warp {density.name})"
    return fit, table, f, layout, label


def assert_convergence(
    integrand,
    sampler,
    *,
    dim: int,
    ns,
    trials: int,
    expected: float | None = None,
    confidence: float = DEFAULT_CONFIDENCE,
    seed: int = 0,
    warp=None,
    additive: bool | None = None,
    allow_faster: bool = False,
    window: str = "all",
    dtype: torch.dtype = torch.float64,
) -> ConvergenceFit:
    """Fit the variance slope of ``sampler`` on ``integrand`` and fail unless it matches.

    Parameters
    ----------
    integrand : str, Integrand or callable
        As for :func:`stratbench.run_trials`; a plain callable is treated as smooth unless
        ``expected`` is given.
    sampler : str or Sampler
        A registered layout or the user's own :class:`stratbench.samplers.Sampler` subclass.
    dim : int
        Dimension of the cube.
    ns : sequence of int
        The n of the sweep (each rounded to the layout's nearest admissible count).
    trials : int
        Independent trials at each n.
    seed : int, default 0
        The sweep's seed.
    warp : str or Warp, optional
        Importance-sampling warp (default: none, the identity).
    dtype : torch.dtype, default torch.float64
        float64 or float32 points.
    expected : float, optional
        The slope to test; default :func:`stratbench.expected_slope` for the layout and the
        integrand's smoothness (an error if the theory has none).
    confidence : float
        Two-sided confidence of the interval; the false-alarm rate is ``1 - confidence``.
    additive : bool, optional
        Passed to ``expected_slope``; default the integrand's ``additive`` attribute.
    allow_faster : bool
        Also pass when the whole interval is steeper than ``expected`` (a layout may beat
        its row of the theory, as scrambled Sobol' does in 1D).
    window : {"all", "asymptotic"}
        Fit every n, or drop the pre-asymptotic small n (see ``fit_power_law``).

    Returns
    -------
    ConvergenceFit
        The fit, when the assertion holds.

    Raises
    ------
    ConvergenceAssertionError
        With the fitted slope, its interval, the expectation and the table of variances.
    """
    if expected is None:
        f, layout, _ = resolve_cell(integrand, sampler, warp, dim)
        is_additive = getattr(f, "additive", False) if additive is None else additive
        expected = expected_slope(layout, f.smoothness, dim, additive=is_additive)
        if expected is None:
            raise StratbenchValueError(
                f"no theoretical slope for layout {layout.name} on a {f.smoothness} integrand in "
                f"dim {dim}; pass expected="
            )
    fit, table, _, _, label = measure_convergence(
        integrand, sampler, dim=dim, ns=ns, trials=trials, seed=seed, warp=warp, dtype=dtype,
        confidence=confidence, window=window,
    )
    outcome = verdict(fit, expected)
    if outcome == "consistent" or (allow_faster and outcome == "faster"):
        return fit
    raise ConvergenceAssertionError(_describe(label, fit, expected, table), fit, table)


def assert_slope_below(
    integrand,
    sampler,
    *,
    bound: float,
    dim: int,
    ns,
    trials: int,
    confidence: float = DEFAULT_CONFIDENCE,
    seed: int = 0,
    warp=None,
    window: str = "all",
    dtype: torch.dtype = torch.float64,
) -> ConvergenceFit:
    """Fail unless the whole slope interval lies below (is steeper than) ``bound``.

    For layouts whose theory is only an upper bound on the rate (Halton with digit
    permutations, say).

    Parameters
    ----------
    integrand : str, Integrand or callable
        As for :func:`stratbench.run_trials`: a registered name, an instance, or a callable
        of ``(..., dim)`` points.
    sampler : str or Sampler
        A registered layout or the user's own :class:`stratbench.samplers.Sampler` subclass.
    bound : float
        The slope that the whole interval must lie below.
    dim : int
        Dimension of the cube.
    ns : sequence of int
        The n of the sweep (each rounded to the layout's nearest admissible count).
    trials : int
        Independent trials at each n.
    confidence : float, default 1 - 1e-4
        Two-sided confidence of the slope's interval
        (:data:`~stratbench.core.stats.SLOPE_CONFIDENCE`); the false-alarm rate is
        ``1 - confidence``.
    seed : int, default 0
        The sweep's seed.
    warp : str or Warp, optional
        Importance-sampling warp (default: none, the identity).
    window : {"all", "asymptotic"}
        Fit every n, or drop the pre-asymptotic small n (see
        :func:`stratbench.fit_power_law`).
    dtype : torch.dtype, default torch.float64
        float64 or float32 points.

    Returns
    -------
    ConvergenceFit
        The fit, when the assertion holds.

    Raises
    ------
    ConvergenceAssertionError
        With the fitted slope, its interval, the bound and the table of variances.
    """
    fit, table, _, _, label = measure_convergence(
        integrand, sampler, dim=dim, ns=ns, trials=trials, seed=seed, warp=warp, dtype=dtype,
        confidence=confidence, window=window)
    if fit.ci_high < bound:
        return fit
    message = _describe(label, fit, bound, table).replace("expected", "required below")
    raise ConvergenceAssertionError(message, fit, table)


class CoverageAssertionError(AssertionError):
    """Replicate intervals that hold the exact value less often than required.

    Parameters
    ----------
    message : str
        The layout, n, R, the measured coverage ± its standard error, and the limit.
    result : CoverageResult
        The measurement that failed.
    """

    def __init__(self, message: str, result: CoverageResult):
        super().__init__(message)
        self.result = result


def assert_coverage(
    integrand,
    sampler,
    *,
    dim: int,
    n: int,
    replicates: int = 10,
    repeats: int = 1000,
    level: float = 0.95,
    at_least: float = 0.93,
    seed: int = 0,
    warp=None,
    interval: str = "t",
    exact: float | None = None,
    dtype: torch.dtype = torch.float64,
) -> CoverageResult:
    """Fail unless R-replicate intervals of a layout cover the exact value often enough.

    ``repeats`` intervals are measured (:func:`stratbench.coverage`); the assertion is the
    one-sided binomial test of "true coverage >= at_least": it fails when the measured
    coverage lies below ``at_least - z sqrt(at_least (1 - at_least) / repeats)``, with z for
    a one-sided false-alarm rate of
    :data:`~stratbench.analysis.coverage.COVERAGE_FALSE_ALARM` (1e-5) when the true coverage
    is exactly ``at_least`` (less when it is higher). So a layout whose intervals truly cover
    ``at_least`` or more fails once in 10^5 runs at most; one that covers less is caught
    once ``repeats`` is large enough to resolve the gap.

    Parameters
    ----------
    integrand : str, Integrand or callable
        As for :func:`stratbench.run_trials` (a callable needs ``exact``).
    sampler : str or Sampler
        A registered layout or the user's own :class:`stratbench.samplers.Sampler` subclass.
    dim : int
        Dimension of the cube.
    n : int
        Points per replicate (admissible for the layout).
    replicates : int, default 10
        R, replicates per interval.
    repeats : int, default 1000
        Independent intervals measured.
    level : float, default 0.95
        Two-sided level of each interval.
    at_least : float, default 0.93
        The coverage required, in (0, 1).
    seed : int, default 0
        Seed of the trials.
    warp : str or Warp, optional
        Importance-sampling warp (default: none, the identity).
    interval : {"t", "bootstrap_t"}
        The interval measured.
    exact : float, optional
        The exact integral (default: the integrand's).
    dtype : torch.dtype, default torch.float64
        float64 or float32 points.

    Returns
    -------
    CoverageResult
        The measurement, when the assertion holds.

    Raises
    ------
    CoverageAssertionError
        Naming the layout, n, R, the measured coverage ± its standard error and the limit.

    Examples
    --------
    >>> from stratbench.testing import assert_coverage
    >>> ci = assert_coverage("genz_gaussian", "jittered", dim=2, n=64, replicates=10,
    ...                      repeats=200, at_least=0.9)
    """
    at_least = check_level(at_least, "at_least", "assert_coverage")
    result = coverage(integrand, sampler, dim=dim, n=n, replicates=replicates, repeats=repeats,
                      level=level, seed=seed, warp=warp, interval=interval, exact=exact,
                      dtype=dtype)
    limit = coverage_limit(at_least, result.repeats)
    if result.coverage >= limit:
        return result
    raise CoverageAssertionError(
        f"{result.sampler} on {result.integrand} (dim {result.dim}, warp {result.warp}), n "
        f"{result.n}, R {result.replicates}: {100 * result.level:g}% {result.interval} "
        f"intervals covered the exact value {result.exact:.10g} in {result.covered} of "
        f"{result.repeats} repeats, coverage {result.coverage:.4f} ± {result.stderr:.4f}; "
        f"required at least {at_least:g} (fails below {limit:.4f}: {COVERAGE_RULE}); mean "
        f"half-width {result.half_width:.3g}", result)
