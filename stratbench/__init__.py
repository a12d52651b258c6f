"""stratbench: measure how stratified layouts reduce Monte Carlo variance."""

from . import integrands, quality, samplers, techniques, warps  # noqa: F401  (public modules)
from .core import numerics  # noqa: F401  (public module)
from .analysis import (ConvergenceFit, CoverageResult, IntegrationResult, coverage,
                       expected_slope, fit_convergence, fit_power_law, halving_factor,
                       integrate, sweep, verdict)
from .engine.trials import TrialResult, run_trials
from .core.errors import (ConfigError, InadmissibleSampleCount, NonFiniteValueError, StratbenchError,
                     StratbenchTypeError, StratbenchValueError, UnknownNameError)
from .experiment.run import load_config
from .pipeline import run_experiment

__version__ = "0.1.0"

__all__ = ["samplers", "integrands", "warps", "techniques", "quality", "run_trials", "TrialResult", "sweep",
           "fit_convergence", "fit_power_law", "ConvergenceFit", "expected_slope",
           "halving_factor", "verdict", "StratbenchError",
           "StratbenchTypeError", "StratbenchValueError", "UnknownNameError",
           "InadmissibleSampleCount", "NonFiniteValueError", "ConfigError", "__version__",
           "run_experiment", "load_config", "coverage", "CoverageResult", "integrate",
           "IntegrationResult"]
