"""Coverage: how often the interval a user draws from R replicates holds the exact value.

A batch of ``R × repeats`` independent trials (one engine call; trial streams depend on
``(seed, trial)`` only) is cut into ``repeats`` blocks of R consecutive trials; each block
gives one interval (:mod:`stratbench.analysis.intervals`), and the coverage is the fraction of
blocks whose interval holds the integrand's exact value. The blocks are independent, so the
count of covering blocks is binomial and the coverage's standard error is
``sqrt(p (1 - p) / repeats)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from ..core.errors import StratbenchValueError
from ..core.params import count
from ..core.stats import FALSE_ALARM, normal_isf
from ..core.streams import derive_seed, seeded_generator
from ..engine.trials import resolve_cell, run_trials
from .intervals import block_intervals, check_level


#: one-sided false-alarm rate of a "coverage below the level" call, per call
COVERAGE_FALSE_ALARM = FALSE_ALARM
#: the matching normal quantile (about 4.26)
COVERAGE_Z = normal_isf(COVERAGE_FALSE_ALARM)
#: the rule, stated once (reports and messages quote it)
COVERAGE_RULE = (f"a coverage p̂ of m intervals is called below a level a when p̂ < a − "
                 f"{COVERAGE_Z:.2f} sqrt(a (1 − a) / m): the one-sided binomial test (normal "
                 f"approximation) of p >= a, false-alarm rate {COVERAGE_FALSE_ALARM:.0e} per "
                 f"call at p = a, less above")


def coverage_limit(at_least: float, intervals: int) -> float:
    """The smallest measured coverage still consistent with a true coverage of ``at_least``.

    Parameters
    ----------
    at_least : float
        The coverage tested for, in (0, 1).
    intervals : int
        Independent intervals the coverage was measured on.

    Returns
    -------
    float
        ``at_least - COVERAGE_Z sqrt(at_least (1 - at_least) / intervals)``
        (:data:`COVERAGE_RULE`).

    Examples
    --------
    >>> round(coverage_limit(0.95, 1000), 4)
    0.9206
    """
    return at_least - COVERAGE_Z * math.sqrt(at_least * (1.0 - at_least) / intervals)


@dataclass(frozen=True)
class BlockCoverage:
    """The intervals of a cell's blocks of replicates, scored against the exact value.

    Made by :func:`block_coverage`.

    Attributes
    ----------
    replicates : int
        R, the replicates per block.
    blocks : int
        Independent blocks (intervals) scored.
    covered : int
        Blocks whose interval holds the exact value.
    half_width : float
        Mean over the blocks of half the interval's width.
    level : float
        The intervals' nominal two-sided level.
    interval : str
        ``"t"`` or ``"bootstrap_t"``.
    coverage : float
        ``covered / blocks`` (a property).
    stderr : float
        Binomial standard error of :attr:`coverage`, ``sqrt(p (1 - p) / blocks)`` at the
        measured p (a property).
    nominal_stderr : float
        The same at the nominal level, ``sqrt(level (1 - level) / blocks)``: the spread of
        :attr:`coverage` were the intervals exact (a property).
    """

    replicates: int
    blocks: int
    covered: int
    half_width: float
    level: float
    interval: str

    @property
    def coverage(self) -> float:
        """Fraction of blocks whose interval holds the exact value."""
        return self.covered / self.blocks

    @property
    def stderr(self) -> float:
        """Binomial standard error of :attr:`coverage` at the measured fraction."""
        p = self.coverage
        return math.sqrt(p * (1.0 - p) / self.blocks)

    @property
    def nominal_stderr(self) -> float:
        """Binomial standard error of :attr:`coverage` at the nominal level."""
        return math.sqrt(self.level * (1.0 - self.level) / self.blocks)


def block_coverage(estimates: torch.Tensor, exact: float, replicates: int, level: float,
                   interval: str = "t", generator: torch.Generator | None = None) -> BlockCoverage:
    """Score the intervals of consecutive blocks of R trial estimates against the exact value.

    Trials ``0 .. R-1`` form the first block, ``R .. 2R-1`` the second, and so on; trials past
    the last whole block are left out.

    Parameters
    ----------
    estimates : torch.Tensor
        ``(trials,)``: independent trial estimates.
    exact : float
        The integrand's exact value.
    replicates : int
        R >= 2, trials per block; at least one whole block must fit.
    level : float
        Two-sided confidence level in (0, 1).
    interval : {"t", "bootstrap_t"}
        The interval formed from each block.
    generator : torch.Generator, optional
        The bootstrap's resampling stream (required for ``"bootstrap_t"``).

    Returns
    -------
    BlockCoverage
        Blocks, covering blocks and the mean half-width.

    Raises
    ------
    StratbenchValueError
        If ``replicates`` is below 2 or above the number of trials, ``exact`` is not finite,
        or another argument is invalid.

    Examples
    --------
    >>> scored = block_coverage(torch.tensor([0.99, 1.01, 1.99, 2.01]), 1.0, 2, 0.95)
    >>> scored.blocks, scored.covered
    (2, 1)
    """
    replicates = count(replicates, "replicates", minimum=2)
    level = check_level(level)
    if exact is None or not math.isfinite(exact):
        raise StratbenchValueError(f"coverage: needs a finite exact value, got {exact}")
    blocks = len(estimates) // replicates
    if blocks < 1:
        raise StratbenchValueError(f"coverage: replicates = {replicates} exceeds the "
                                   f"{len(estimates)} trials")
    values = estimates[:blocks * replicates].reshape(blocks, replicates)
    low, high = block_intervals(values, level, interval, generator)
    covered = int(((low <= exact) & (exact <= high)).sum())
    return BlockCoverage(replicates, blocks, covered, float(((high - low) / 2).mean()), level,
                         interval)


def bootstrap_generator(seed: int) -> torch.Generator:
    """The bootstrap's resampling stream of a seed (apart from every trial's stream).

    Parameters
    ----------
    seed : int
        The run's (or the cell's) seed.

    Returns
    -------
    torch.Generator
        A CPU generator seeded with ``derive_seed(seed, "bootstrap_t")``.
    """
    return seeded_generator(derive_seed(seed, "bootstrap_t"))


@dataclass(frozen=True)
class CoverageResult:
    """The measured coverage of one layout's replicate intervals on one integrand at one n.

    Made by :func:`coverage`.

    Attributes
    ----------
    coverage : float
        Fraction of the ``repeats`` intervals that hold the exact value.
    stderr : float
        Binomial standard error of :attr:`coverage`, ``sqrt(p (1 - p) / repeats)``.
    half_width : float
        Mean half-width of the intervals.
    level : float
        Nominal two-sided level of each interval.
    replicates : int
        R, independent replicates (trials) per interval.
    repeats : int
        Independent intervals scored.
    covered : int
        Intervals that hold the exact value.
    interval : str
        ``"t"`` or ``"bootstrap_t"``.
    integrand, sampler, warp : str
        Names of the cell's integrand, layout and warp.
    dim, n : int
        Dimension and points per replicate.
    exact : float
        The exact value scored against.
    seed : int
        The seed of the trials.
    seconds : float
        Wall time of the batch of trials.
    nominal_stderr : float
        ``sqrt(level (1 - level) / repeats)``: the spread of :attr:`coverage` were the
        intervals exact (a property).
    """

    coverage: float
    stderr: float
    half_width: float
    level: float
    replicates: int
    repeats: int
    covered: int
    interval: str
    integrand: str
    sampler: str
    warp: str
    dim: int
    n: int
    exact: float
    seed: int
    seconds: float

    @property
    def nominal_stderr(self) -> float:
        """Binomial standard error of :attr:`coverage` at the nominal level."""
        return math.sqrt(self.level * (1.0 - self.level) / self.repeats)

    def __repr__(self) -> str:
        return (f"CoverageResult({self.sampler} on {self.integrand}, dim {self.dim}, n "
                f"{self.n}, R {self.replicates}, {self.interval}: coverage "
                f"{self.coverage:.4f} ± {self.stderr:.4f} of {self.repeats} intervals at level "
                f"{self.level:g}, mean half-width {self.half_width:.3g})")


def coverage(integrand, sampler, *, dim: int, n: int, replicates: int = 10, repeats: int = 1000,
             level: float = 0.95, seed: int = 0, warp=None, interval: str = "t",
             exact: float | None = None, dtype: torch.dtype | str = torch.float64,
             device: str | torch.device = "cpu") -> CoverageResult:
    """Measure how often R-replicate intervals hold the exact integral.

    One batch of ``replicates × repeats`` trials (:func:`stratbench.run_trials`) is cut into
    ``repeats`` blocks of ``replicates`` consecutive trials; each block's interval is scored
    against the exact value (:func:`block_coverage`).

    Parameters
    ----------
    integrand : str, Integrand or callable
        As for :func:`stratbench.run_trials`: a registered name, an Integrand, or any callable
        of ``(..., dim)`` points (then give ``exact``).
    sampler : str or Sampler
        The layout, by name or as an instance.
    dim : int
        Dimension of the unit cube.
    n : int
        Points per replicate; must be admissible for the layout.
    replicates : int, default 10
        R >= 2, replicates per interval.
    repeats : int, default 1000
        Independent intervals scored.
    level : float, default 0.95
        Two-sided confidence level of each interval, in (0, 1).
    seed : int, default 0
        Seed of the trials (and of the bootstrap's resamples).
    warp : str, Warp or None
        Importance density; None takes the integrand domain's uniform warp.
    interval : {"t", "bootstrap_t"}
        Student's t, or the bootstrap-t with
        :data:`~stratbench.analysis.intervals.BOOTSTRAP_RESAMPLES` resamples per block.
    exact : float, optional
        The exact integral (default: the integrand's own ``exact``).
    dtype : torch.dtype or {"float64", "float32"}, default torch.float64
        Precision of points and integrand values.
    device : str or torch.device, default "cpu"
        Where the trials run.

    Returns
    -------
    CoverageResult
        ``.coverage``, ``.stderr``, ``.half_width`` and the cell.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        As :func:`stratbench.run_trials`, and if no exact value is known or ``level``,
        ``replicates`` or ``interval`` is invalid.

    Examples
    --------
    >>> import stratbench as sb
    >>> ci = sb.coverage("genz_gaussian", "sobol", dim=2, n=64, replicates=10, repeats=50,
    ...                  seed=0)
    >>> ci.repeats, 0.0 <= ci.coverage <= 1.0
    (50, True)
    """
    replicates = count(replicates, "replicates", minimum=2)
    repeats = count(repeats, "repeats")
    level = check_level(level)
    f, layout, density = resolve_cell(integrand, sampler, warp, dim)
    truth = f.exact if exact is None else float(exact)
    if truth is None:
        raise StratbenchValueError(f"coverage: integrand {f.name} has no exact value; pass "
                                   "exact=")
    result = run_trials(f, layout, dim=dim, n=n, trials=replicates * repeats, seed=seed,
                        warp=density, dtype=dtype, device=device)
    scored = block_coverage(result.estimates, truth, replicates, level, interval,
                            bootstrap_generator(seed))
    return CoverageResult(
        coverage=scored.coverage, stderr=scored.stderr, half_width=scored.half_width,
        level=level, replicates=replicates, repeats=repeats, covered=scored.covered,
        interval=interval, integrand=result.integrand, sampler=result.sampler,
        warp=result.warp, dim=result.dim, n=result.n, exact=truth, seed=seed,
        seconds=result.seconds)
