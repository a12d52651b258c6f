"""stratbench: measure how stratified layouts reduce Monte Carlo variance.

The public names load where first used (a module ``__getattr__``): ``import stratbench`` costs
next to nothing, ``sb.samplers`` imports torch and the layouts, ``sb.run_experiment`` the
pipeline (pandas, pydantic), so the command line starts at once.
"""

from __future__ import annotations

import importlib
import importlib.util

from .core.errors import (ConfigError, InadmissibleSampleCount, NonFiniteValueError,
                          StratbenchError, StratbenchTypeError, StratbenchValueError,
                          UnknownNameError)

__version__ = "0.1.0"

#: public name -> (module it lives in, attribute of that module, or None for the module)
_LAZY = {
    "samplers": ("stratbench.samplers", None),
    "integrands": ("stratbench.integrands", None),
    "warps": ("stratbench.warps", None),
    "techniques": ("stratbench.techniques", None),
    "quality": ("stratbench.quality", None),
    "numerics": ("stratbench.core.numerics", None),
    "adapters": ("stratbench.adapters", None),
    "ConvergenceFit": ("stratbench.analysis", "ConvergenceFit"),
    "expected_slope": ("stratbench.analysis", "expected_slope"),
    "fit_convergence": ("stratbench.analysis", "fit_convergence"),
    "fit_power_law": ("stratbench.analysis", "fit_power_law"),
    "halving_factor": ("stratbench.analysis", "halving_factor"),
    "sweep": ("stratbench.analysis", "sweep"),
    "verdict": ("stratbench.analysis", "verdict"),
    "coverage": ("stratbench.analysis", "coverage"),
    "CoverageResult": ("stratbench.analysis", "CoverageResult"),
    "integrate": ("stratbench.analysis", "integrate"),
    "IntegrationResult": ("stratbench.analysis", "IntegrationResult"),
    "TrialResult": ("stratbench.engine.trials", "TrialResult"),
    "run_trials": ("stratbench.engine.trials", "run_trials"),
    "load_config": ("stratbench.experiment.run", "load_config"),
    "run_experiment": ("stratbench.pipeline", "run_experiment"),
}

__all__ = ["samplers", "integrands", "warps", "techniques", "quality", "run_trials", "TrialResult", "sweep",
           "fit_convergence", "fit_power_law", "ConvergenceFit", "expected_slope",
           "halving_factor", "verdict", "StratbenchError",
           "StratbenchTypeError", "StratbenchValueError", "UnknownNameError",
           "InadmissibleSampleCount", "NonFiniteValueError", "ConfigError", "__version__",
           "run_experiment", "load_config", "coverage", "CoverageResult", "integrate",
           "IntegrationResult", "adapters"]


def __getattr__(name: str):
    try:
        module, attribute = _LAZY[name]
    except KeyError:
        if name.startswith("_") or importlib.util.find_spec(f"{__name__}.{name}") is None:
            raise AttributeError(f"module 'stratbench' has no attribute {name!r}") from None
        module, attribute = f"{__name__}.{name}", None  # a subpackage: sb.analysis, sb.testing
    value = importlib.import_module(module)
    if attribute is not None:
        value = getattr(value, attribute)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
