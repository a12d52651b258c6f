"""Confidence intervals for the mean of R independent replicates: Student's t, and the
bootstrap-t (studentised bootstrap) beside it, each batched over many blocks of replicates.

An estimate from a randomized layout (a scrambled net, a shifted lattice, jittered points) is
one draw; R independent randomizations give R replicates ``y_1 .. y_R`` and the interval
``mean ± t_{R-1, 1-alpha/2} s / sqrt(R)`` (the within-set iid standard error means nothing
for such points; the replicates are the unit). The bootstrap-t resamples the R replicates of
each block with replacement :data:`BOOTSTRAP_RESAMPLES` times, studentises each resample's
mean by its own standard error, and reads the interval's ends off the order statistics of
that pivot.
"""

from __future__ import annotations

import math

import torch

from ..core.errors import StratbenchTypeError, StratbenchValueError
from ..core.params import choice, real
from ..core.stats import student_t_isf
from .group_fits import HEAVY_ERRORS_Z
from .moments import kurtosis_z

#: the interval kinds (YAML ``coverage.interval``)
INTERVALS = ("t", "bootstrap_t")
#: bootstrap-t resamples per block: (B + 1) alpha / 2 is an integer at the usual levels
#: (B = 999: the 25th and 975th order statistics of a 95% interval)
BOOTSTRAP_RESAMPLES = 999
#: resampled values held at once by the bootstrap (blocks are done in slices of this size)
BOOTSTRAP_SLICE = 2**22


def check_level(level, name: str = "level", owner: str = "interval") -> float:
    """Check a two-sided confidence level in the open interval (0, 1).

    Parameters
    ----------
    level : float
        The confidence level, e.g. 0.95.
    name, owner : str
        How messages name the parameter and its owner.

    Returns
    -------
    float
        ``level`` as a float.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If ``level`` is not a real number in (0, 1).
    """
    return real(level, name, owner, low=0.0, high=1.0, low_open=True, high_open=True)


def _blocks(values: torch.Tensor) -> torch.Tensor:
    if not isinstance(values, torch.Tensor):
        raise StratbenchTypeError(f"interval: replicates must be a torch.Tensor, got "
                                  f"{type(values).__name__}")
    if values.dim() != 2 or values.shape[1] < 2:
        raise StratbenchValueError(f"interval: replicates must have shape (blocks, R) with "
                                   f"R >= 2, got {tuple(values.shape)}")
    return values.to(torch.float64)


def t_quantile(level: float, replicates: int) -> float:
    """Student's t quantile of a two-sided interval from ``replicates`` values.

    Parameters
    ----------
    level : float
        Two-sided confidence level in (0, 1).
    replicates : int
        R >= 2 (the interval has R - 1 degrees of freedom).

    Returns
    -------
    float
        ``t_{R-1}`` with upper-tail probability ``(1 - level) / 2``.

    Examples
    --------
    >>> round(t_quantile(0.95, 10), 4)
    2.2622
    """
    return student_t_isf((1.0 - check_level(level)) / 2.0, replicates - 1)


def t_intervals(values: torch.Tensor, level: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Student-t intervals for the mean of each block of replicates.

    Parameters
    ----------
    values : torch.Tensor
        ``(blocks, R)``: R independent replicates per block (R >= 2).
    level : float
        Two-sided confidence level in (0, 1).

    Returns
    -------
    center : torch.Tensor
        float64 ``(blocks,)``: each block's mean.
    half_width : torch.Tensor
        float64 ``(blocks,)``: ``t_{R-1, 1-alpha/2} s / sqrt(R)``.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If ``values`` is not a ``(blocks, R)`` tensor with R >= 2, or ``level`` is not in
        (0, 1).

    Examples
    --------
    >>> center, half = t_intervals(torch.tensor([[1.0, 2.0, 3.0]]), 0.95)
    >>> float(center[0]), round(float(half[0]), 4)
    (2.0, 2.4841)
    """
    values = _blocks(values)
    replicates = values.shape[1]
    center = values.mean(1)
    spread = (values - center[:, None]).square().sum(1).div(replicates - 1).sqrt()
    return center, t_quantile(level, replicates) * spread / math.sqrt(replicates)


def bootstrap_t_intervals(values: torch.Tensor, level: float, generator: torch.Generator,
                          resamples: int = BOOTSTRAP_RESAMPLES) -> tuple[torch.Tensor, torch.Tensor]:
    """Bootstrap-t (studentised bootstrap) intervals for the mean of each block of replicates.

    Each block's R values are resampled with replacement ``resamples`` times; each resample
    gives ``T* = (mean* - mean) / (s* / sqrt(R))`` (a resample of equal values has s* = 0:
    its T* is 0 if mean* = mean, else ±inf, so it lands at an end of the order). With the
    order statistics ``T*_(1) <= ... <= T*_(B)``, the interval is ``[mean - T*_(hi) s /
    sqrt(R), mean - T*_(lo) s / sqrt(R)]`` with ``lo = floor((B + 1) alpha / 2)`` and ``hi =
    B + 1 - lo`` [1]_.

    Parameters
    ----------
    values : torch.Tensor
        ``(blocks, R)``: R independent replicates per block (R >= 2).
    level : float
        Two-sided confidence level in (0, 1).
    generator : torch.Generator
        The resampling stream (CPU).
    resamples : int, default :data:`BOOTSTRAP_RESAMPLES`
        B, resamples per block; ``(B + 1) (1 - level) / 2`` must be at least 1.

    Returns
    -------
    low, high : torch.Tensor
        float64 ``(blocks,)``: each block's interval (``high - low`` may be infinite when a
        block's resamples are degenerate).

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If ``values`` is not a ``(blocks, R)`` tensor with R >= 2, ``level`` is not in
        (0, 1), or ``resamples`` is too few for the level.

    References
    ----------
    .. [1] B. Efron and R. J. Tibshirani, An Introduction to the Bootstrap, Chapman & Hall,
       1993, chapter 12.
    """
    values = _blocks(values)
    alpha = 1.0 - check_level(level)
    lo = int(math.floor((resamples + 1) * alpha / 2 + 1e-9))
    if lo < 1:
        raise StratbenchValueError(f"bootstrap_t: resamples must make (B + 1) (1 - level) / 2 "
                                   f">= 1; got B = {resamples} at level {level}")
    blocks, replicates = values.shape
    center = values.mean(1)
    spread = (values - center[:, None]).square().sum(1).div(replicates - 1).sqrt()
    root = math.sqrt(replicates)
    low, high = torch.empty(blocks, dtype=torch.float64), torch.empty(blocks, dtype=torch.float64)
    step = max(1, BOOTSTRAP_SLICE // (resamples * replicates))
    for first in range(0, blocks, step):
        part = values[first:first + step]
        index = torch.randint(0, replicates, (len(part), resamples, replicates),
                              generator=generator)
        drawn = torch.gather(part[:, None, :].expand(-1, resamples, -1), 2, index)
        mean = drawn.mean(2)
        error = (drawn - mean[..., None]).square().sum(2).div(replicates - 1).sqrt() / root
        offset = mean - center[first:first + step, None]
        pivot = torch.where(error > 0, offset / error.clamp_min(torch.finfo(torch.float64).tiny),
                            torch.sign(offset) * math.inf)
        pivot = torch.where(torch.isnan(pivot), torch.zeros_like(pivot), pivot)
        ordered = pivot.sort(1).values
        scale = spread[first:first + step] / root
        low[first:first + step] = center[first:first + step] - ordered[:, resamples - lo] * scale
        high[first:first + step] = center[first:first + step] - ordered[:, lo - 1] * scale
    return low, high


def block_intervals(values: torch.Tensor, level: float, interval: str = "t",
                    generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Intervals of one kind for each block of replicates.

    Parameters
    ----------
    values : torch.Tensor
        ``(blocks, R)``: R independent replicates per block (R >= 2).
    level : float
        Two-sided confidence level in (0, 1).
    interval : {"t", "bootstrap_t"}
        Student's t (:func:`t_intervals`) or the bootstrap-t (:func:`bootstrap_t_intervals`).
    generator : torch.Generator, optional
        The bootstrap's resampling stream (required for ``"bootstrap_t"``).

    Returns
    -------
    low, high : torch.Tensor
        float64 ``(blocks,)``: each block's interval.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If an argument is invalid (an unknown ``interval`` names the valid ones).
    """
    choice(interval, "interval", "coverage", INTERVALS)
    if interval == "t":
        center, half = t_intervals(values, level)
        return center - half, center + half
    if generator is None:
        raise StratbenchValueError("bootstrap_t: needs a generator for its resamples")
    return bootstrap_t_intervals(values, level, generator)


def mean_interval(estimates: torch.Tensor, level: float) -> tuple[float, float]:
    """The Student-t interval of the mean of all of a cell's trial estimates.

    Parameters
    ----------
    estimates : torch.Tensor
        ``(trials,)``: independent trial estimates (trials >= 2).
    level : float
        Two-sided confidence level in (0, 1).

    Returns
    -------
    tuple of (float, float)
        ``(ci_low, ci_high)``: ``mean ± t_{trials-1} s / sqrt(trials)``.

    Examples
    --------
    >>> mean_interval(torch.tensor([1.0, 2.0, 3.0]), 0.95)  # doctest: +ELLIPSIS
    (-0.48..., 4.48...)
    """
    center, half = t_intervals(estimates.reshape(1, -1), level)
    return float(center[0] - half[0]), float(center[0] + half[0])


def interval_warning(tail_variance: str | None, tail_index: float, kurtosis: float,
                     trials: int) -> str:
    """Why a t interval of trial estimates may not hold its level ("" when no reason is seen).

    The t interval rests on a finite variance and on a mean close to normal. Two measured
    signs say otherwise: the integrand's tail index (:mod:`stratbench.analysis.tails`; an
    infinite variance leaves no standard error to estimate), and the estimates' own kurtosis
    above what as many normal trials reach with a 1e-5 chance (the heavy-errors rule of
    :data:`stratbench.analysis.group_fits.HEAVY_ERRORS_RULE`: rare trials dominate, as for
    linear matrix scrambles).

    Parameters
    ----------
    tail_variance : str or None
        The tail diagnostic's verdict: "finite", "infinite" or "undecided".
    tail_index : float
        The estimated tail index of h.
    kurtosis : float
        The kurtosis m4 / m2^2 of the trial estimates.
    trials : int
        Number of trial estimates.

    Returns
    -------
    str
        "" or the reasons, joined by "; ".
    """
    reasons = []
    if tail_variance == "infinite":
        reasons.append(f"infinite variance (tail index {tail_index:.2f} < 2)")
    elif tail_variance == "undecided":
        reasons.append(f"variance may be infinite (tail index {tail_index:.2f})")
    if kurtosis == kurtosis and kurtosis_z(float(kurtosis), int(trials)) > HEAVY_ERRORS_Z:
        reasons.append(f"heavy-tailed estimates (kurtosis {kurtosis:.3g})")
    return "; ".join(reasons)
