"""Strata layouts (samplers): the registry and every built-in layout.

Layouts
-------
Independent, Jittered, Grid, LatinHypercube, MultiJittered, CorrelatedMultiJittered, Padded,
Sobol, Lattice, Kronecker, OrthogonalArray, PoissonDisk, FromFile, Halton, PMJ02, SlicedOT,
GaussianBlueNoise, ZSobol, ScipyQMC (any ``scipy.stats.qmc`` engine), QMCPyPoints (QMCPy's
distributions): each a
:class:`Sampler` subclass, registered under its YAML name (``"jittered"``, ``"sobol"``, ...).

Registry
--------
``names()``, ``buildable()``, ``get(name, **params)``, ``lookup(name)``,
``parameters(name)``, ``register(name)`` and :func:`resolve`, all over ``registry``.

Base types
----------
:class:`Sampler` (the base class of every layout), :class:`RandomizedSets` (the mixin of
layouts that randomize one fixed point set) and :class:`Stratification` (a declared
partition).

Examples
--------
>>> import stratbench as sb
>>> "jittered" in sb.samplers.names()
True
>>> type(sb.samplers.get("sobol")) is sb.samplers.Sobol
True
"""

from __future__ import annotations

import importlib.util

from ..core.errors import StratbenchTypeError
from ..core.registry import Registry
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
from .scipy_qmc import ScipyQMC
from .qmcpy_points import QMCPyPoints
from .sliced_ot import SlicedOT
from .gaussian_blue_noise import GaussianBlueNoise
from .zsobol import ZSobol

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
register("sliced_ot")(SlicedOT)
register("gaussian_blue_noise")(GaussianBlueNoise)
register("zsobol")(ZSobol)
register("scipy")(ScipyQMC)
if importlib.util.find_spec("qmcpy") is not None:  # the qmcpy extra (imported when used)
    register("qmcpy")(QMCPyPoints)


def resolve(sampler: str | Sampler, **params) -> Sampler:
    """The layout a name or an instance stands for.

    Parameters
    ----------
    sampler : str or Sampler
        A registered name (built with ``params``, else its defaults) or a Sampler instance.
    **params
        The layout's parameters, for a name only.

    Returns
    -------
    Sampler
        The instance: passed through, or built by :func:`get`.

    Raises
    ------
    UnknownNameError
        For a name that is not registered (with a did-you-mean).
    StratbenchTypeError
        For parameters given with an instance, or anything else.
    """
    if isinstance(sampler, Sampler):
        if params:
            raise StratbenchTypeError(f"parameters {sorted(params)} are for a layout name; "
                                      f"{sampler!r} is built already")
        return sampler
    if isinstance(sampler, str):
        return get(sampler, **params)
    raise StratbenchTypeError(f"sampler must be a registered name or a Sampler, got {type(sampler).__name__}")


__all__ = ["Sampler", "RandomizedSets", "Stratification",
           "Independent", "Jittered", "Grid", "LatinHypercube", "MultiJittered",
           "CorrelatedMultiJittered", "Padded", "Sobol", "Lattice", "Kronecker",
           "OrthogonalArray", "PoissonDisk", "FromFile", "Halton", "PMJ02", "SlicedOT",
           "GaussianBlueNoise", "ZSobol", "ScipyQMC", "QMCPyPoints",
           "registry", "register", "names", "buildable", "get", "lookup", "parameters",
           "resolve"]
