"""Importance densities (warps): the registry and every built-in warp.

>>> import stratbench as sb
>>> "identity" in sb.warps.names()
True
"""

from __future__ import annotations

from ..errors import StratbenchTypeError
from ..registry import Registry
from .base import Warp
from .identity import Identity

registry: Registry[Warp] = Registry("warp")
register = registry.register
names = registry.names
get = registry.get
lookup = registry.lookup
parameters = registry.parameters

register("identity")(Identity)


def resolve(warp, default: str) -> Warp:
    """A Warp from None (the ``default`` registered name), a registered name or an instance."""
    if warp is None:
        return get(default)
    if isinstance(warp, Warp):
        return warp
    if isinstance(warp, str):
        return get(warp)
    raise StratbenchTypeError(f"warp must be None, a registered name or a Warp, got {type(warp).__name__}")


__all__ = ["Warp", "register", "names", "get", "lookup", "parameters", "resolve", "registry"]
