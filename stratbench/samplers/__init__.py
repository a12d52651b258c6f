"""Strata layouts (samplers): the registry and every built-in layout.

>>> import stratbench as sb
>>> "jittered" in sb.samplers.names()
True
"""

from __future__ import annotations

from ..core.errors import StratbenchTypeError
from ..core.registry import Registry
from ..core.numerics import open_unit_interval
from .base import RandomizedSets, Sampler, Stratification
from .correlated_multi_jittered import CorrelatedMultiJittered
from .from_file import FromFile
from .grid import Grid
from .independent import Independent
from .jittered import Jittered
from .kronecker import Kronecker
from .lattice import Lattice
from .latin_hypercube import LatinHypercube
from .multi_jittered import MultiJittered
from .orthogonal_array import OrthogonalArray
from .padded import Padded
from .poisson_disk import PoissonDisk
from .sobol import Sobol
from .halton import Halton
from .pmj02 import PMJ02

registry: Registry[Sampler] = Registry("sampler")
register = registry.register
names = registry.names
buildable = registry.buildable
get = registry.get
lookup = registry.lookup
parameters = registry.parameters

register("independent")(Independent)
register("jittered")(Jittered)
register("grid")(Grid)
register("latin_hypercube")(LatinHypercube)
register("multi_jittered")(MultiJittered)
register("correlated_multi_jittered")(CorrelatedMultiJittered)
register("padded")(Padded)
register("sobol")(Sobol)
register("lattice")(Lattice)
register("kronecker")(Kronecker)
register("orthogonal_array")(OrthogonalArray)
register("poisson_disk")(PoissonDisk)
register("from_file")(FromFile)
register("halton")(Halton)
register("pmj02")(PMJ02)


def resolve(sampler: str | Sampler) -> Sampler:
    """A Sampler from a registered name or an instance (passed through)."""
    if isinstance(sampler, Sampler):
        return sampler
    if isinstance(sampler, str):
        return get(sampler)
    raise StratbenchTypeError(f"sampler must be a registered name or a Sampler, got {type(sampler).__name__}")


__all__ = ["Sampler", "RandomizedSets", "Stratification", "open_unit_interval", "register",
           "names", "get", "lookup", "parameters", "resolve", "registry", "buildable"]
