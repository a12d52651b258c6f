"""Moments of trial estimates: variance with its standard error, and tail diagnostics."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class SampleMoments:
    """Summary of R independent trial estimates (float64, shifted two-pass formulas).

    Attributes
    ----------
    mean, variance : float
        Sample mean and unbiased sample variance.
    variance_stderr : float
        Standard error of ``variance`` from the fourth central moment:
        Var(s^2) = (m4 - (R - 3) / (R - 1) * s^4) / R.
    kurtosis : float
        m4 / m2^2 (3 for a normal law); huge values flag heavy tails.
    max_share : float
        Fraction of the sum of squared deviations due to the single largest one; near 1/R for
        light tails, O(1) when the variance is infinite or dominated by rare trials.
    """

    trials: int
    mean: float
    variance: float
    variance_stderr: float
    kurtosis: float
    max_share: float


def sample_moments(estimates: torch.Tensor) -> SampleMoments:
    """Moments of ``estimates`` (shape ``(trials,)``), computed in float64 around the mean."""
    x = estimates.to(torch.float64)
    r = x.numel()
    mean = x.mean()
    dev = x - mean
    mean = float(mean + dev.mean())  # one refinement step: exact for f + 1e8 shifts
    dev = x - mean
    sq = dev * dev
    total = float(sq.sum())
    if r < 2:
        return SampleMoments(r, mean, math.nan, math.nan, math.nan, math.nan)
    variance = total / (r - 1)
    m2 = total / r
    m4 = float((sq * sq).mean())
    var_of_var = (m4 - (r - 3) / (r - 1) * variance**2) / r
    stderr = math.sqrt(max(var_of_var, 0.0))
    kurtosis = m4 / m2**2 if m2 > 0 else math.nan
    max_share = float(sq.max()) / total if total > 0 else math.nan
    return SampleMoments(r, mean, variance, stderr, kurtosis, max_share)
