"""Analysis: sweeps over N, power-law fits with intervals, theory and verdicts."""

from .power_law import ConvergenceFit, fit_convergence, fit_power_law, verdict
from .moments import SampleMoments, sample_moments
from .coverage import BlockCoverage, CoverageResult, block_coverage, coverage
from .integrate import IntegrationResult, IntegrationStep, integrate
from .sweep import COLUMNS, summarise, sweep
from .tails import TailEstimate, hill_tail_index, integrand_tail
from .theory import expected_slope, halving_factor

__all__ = ["ConvergenceFit", "fit_convergence", "fit_power_law", "verdict", "SampleMoments",
           "sample_moments", "TailEstimate", "hill_tail_index", "integrand_tail", "COLUMNS", "summarise", "sweep", "expected_slope", "halving_factor",
           "BlockCoverage", "CoverageResult", "block_coverage", "coverage", "IntegrationResult",
           "IntegrationStep", "integrate"]
