"""Integrands with exact values: the registry and every built-in integrand.

>>> import stratbench as sb
>>> f = sb.integrands.get("genz_gaussian", dim=2, a=5.0, u=0.5)
>>> f.smoothness
'smooth'
"""

from __future__ import annotations

from ..errors import StratbenchTypeError
from ..registry import Registry
from .base import SMOOTHNESS, CallableIntegrand, Integrand

registry: Registry[Integrand] = Registry("integrand")
register = registry.register
names = registry.names
lookup = registry.lookup
parameters = registry.parameters


def get(name: str, dim: int, **params) -> Integrand:
    """Construct the integrand ``name`` in ``dim`` dimensions with keyword ``params``."""
    registry.check_parameters(name, {"dim": dim, **params})
    return registry.lookup(name)(dim=dim, **params)


def resolve(integrand, dim: int) -> Integrand:
    """An Integrand from a registered name, an Integrand (dim checked) or any callable."""
    if isinstance(integrand, Integrand):
        if integrand.dim != dim:
            raise StratbenchTypeError(
                f"integrand {integrand.name} was built for dim {integrand.dim}; got dim {dim}"
            )
        return integrand
    if isinstance(integrand, str):
        return get(integrand, dim=dim)
    if callable(integrand):
        return CallableIntegrand(integrand, dim=dim)
    raise StratbenchTypeError(
        f"integrand must be a registered name, an Integrand or a callable, got {type(integrand).__name__}"
    )


__all__ = ["Integrand", "CallableIntegrand", "SMOOTHNESS", "register", "names", "get", "lookup",
           "parameters", "resolve", "registry"]
