"""Experiment configs: a strict YAML loader, the typed schema, and full validation.

>>> from stratbench.experiment.config import parse_config
>>> exp = parse_config({"name": "demo", "trials": 10, "dims": [2], "ns": [16, 64],
...                     "integrands": [{"name": "genz_gaussian"}],
...                     "layouts": ["independent"]})
>>> exp.layouts[0].name
'independent'
"""

from ...core.errors import ConfigError
from ...core.strict_yaml import StrictLoader, load_yaml, read_yaml
from .schema import DEFAULT_TECHNIQUE, DEFAULT_WARP, Entry, Experiment, IntegrandEntry, NRange, resolve_ns
from .validate import parse_config

__all__ = ["Experiment", "Entry", "IntegrandEntry", "NRange", "DEFAULT_WARP", "DEFAULT_TECHNIQUE",
           "parse_config",
           "load_yaml", "read_yaml", "StrictLoader", "ConfigError", "resolve_ns"]
