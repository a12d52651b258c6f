"""stratbench: measure how stratified layouts reduce Monte Carlo variance."""

from . import integrands, samplers, warps
from .engine import TrialResult, run_trials
from .errors import (ConfigError, InadmissibleSampleCount, NonFiniteValueError, StratbenchError,
                     StratbenchTypeError, StratbenchValueError, UnknownNameError)

__version__ = "0.1.0"

__all__ = ["samplers", "integrands", "warps", "run_trials", "TrialResult", "StratbenchError",
           "StratbenchTypeError", "StratbenchValueError", "UnknownNameError",
           "InadmissibleSampleCount", "NonFiniteValueError", "ConfigError", "__version__"]
