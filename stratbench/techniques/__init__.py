"""Variance-reduction techniques beside layouts and warps: the registry and the built-ins.

A technique decides how a trial spends its n integrand evaluations (``plain``: all at the
layout's points; ``antithetic``: pairs ``u, 1 - u``; ``control_variate``: minus beta times a
known function's error; ``mis``: several warps combined). ``n`` always counts integrand
evaluations, so a comparison at equal n is a comparison at equal cost.

>>> import stratbench as sb
>>> sb.techniques.names()
['antithetic', 'control_variate', 'mis', 'plain']
"""

from __future__ import annotations

from ..core.errors import StratbenchTypeError
from ..core.registry import Registry
from .antithetic import Antithetic
from .base import Part, Technique, part_seed
from .control_variate import ControlVariate
from .mis import MultipleImportance
from .plain import Plain

registry: Registry[Technique] = Registry("technique")
register = registry.register
names = registry.names
get = registry.get
lookup = registry.lookup
parameters = registry.parameters

register("plain")(Plain)
register("antithetic")(Antithetic)
register("control_variate")(ControlVariate)
register("mis")(MultipleImportance)

#: the technique of a run that names none
DEFAULT_TECHNIQUE = "plain"


def resolve(technique) -> Technique:
    """Return a Technique for a registered name, an instance or None.

    Parameters
    ----------
    technique : str, Technique or None
        A registered name (built with default parameters), a Technique (returned as it is),
        or None for ``plain``.

    Returns
    -------
    Technique
        The technique.

    Raises
    ------
    StratbenchTypeError
        If ``technique`` is neither None, a string nor a Technique.
    UnknownNameError
        If the name is not registered (the message suggests the closest).
    """
    if technique is None:
        return get(DEFAULT_TECHNIQUE)
    if isinstance(technique, Technique):
        return technique
    if isinstance(technique, str):
        return get(technique)
    raise StratbenchTypeError(
        f"technique must be None, a registered name or a Technique, got {type(technique).__name__}")


__all__ = ["Technique", "Part", "part_seed", "register", "names", "get", "lookup", "parameters",
           "resolve", "registry", "DEFAULT_TECHNIQUE"]
