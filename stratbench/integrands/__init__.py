"""Integrands with exact values: the registry and every built-in integrand.

>>> import stratbench as sb
>>> f = sb.integrands.get("genz_gaussian", dim=2, a=5.0, u=0.5)
>>> f.smoothness
'smooth'
"""

from __future__ import annotations

from ..core.errors import StratbenchTypeError
from ..core.registry import Registry
from . import asian_option, genz, geometric, image_scene, periodic, polynomial, qmc_classics, scenes
from .base import SMOOTHNESS, CallableIntegrand, Integrand

registry: Registry[Integrand] = Registry("integrand")
register = registry.register
names = registry.names
lookup = registry.lookup
parameters = registry.parameters

register("genz_oscillatory")(genz.GenzOscillatory)
register("genz_product_peak")(genz.GenzProductPeak)
register("genz_corner_peak")(genz.GenzCornerPeak)
register("genz_gaussian")(genz.GenzGaussian)
register("genz_continuous")(genz.GenzContinuous)
register("genz_discontinuous")(genz.GenzDiscontinuous)
register("ball")(geometric.Ball)
register("halfspace")(geometric.HalfSpace)
register("singular_product")(geometric.SingularProduct)
register("sum_squared")(geometric.SumSquared)
register("sum_exp")(geometric.SumExp)
register("product_exp")(geometric.ProductExp)
register("bilinear")(polynomial.Bilinear)
register("pixel_edge")(scenes.PixelEdge)
register("pixel_disk")(scenes.PixelDisk)
register("pixel_lens_time")(scenes.PixelLensTime)
register("cosine_lobe")(scenes.CosineLobe)
register("disk_light")(scenes.DiskLight)
register("periodic_product")(periodic.PeriodicProduct)
register("keister")(qmc_classics.Keister)
register("sobol_g")(qmc_classics.SobolG)
register("morokoff_caflisch")(qmc_classics.MorokoffCaflisch)
register("ishigami")(qmc_classics.Ishigami)
register("asian_geometric")(asian_option.AsianGeometric)
register("image_disk")(image_scene.ImageDisk)


def get(name: str, dim: int, **params) -> Integrand:
    """Build a registered integrand in ``dim`` dimensions.

    Parameters
    ----------
    name : str
        A registered integrand name (:func:`names` lists them).
    dim : int
        Dimension of the primary sample space (the unit cube the layout stratifies).
    **params
        The integrand's own keyword parameters (:func:`parameters` lists them), e.g.
        ``a`` and ``u`` of the Genz families.

    Returns
    -------
    Integrand
        The integrand.

    Raises
    ------
    StratbenchTypeError
        If a parameter is unknown or of the wrong kind.
    StratbenchValueError
        If ``name`` is not registered (:class:`~stratbench.core.errors.UnknownNameError`),
        or ``dim`` or a parameter's value is invalid.

    Examples
    --------
    >>> get("sum_squared", dim=3).exact    # d/3 + d(d-1)/4
    2.5
    """
    registry.check_parameters(name, {"dim": dim, **params})
    return registry.lookup(name)(dim=dim, **params)


def resolve(integrand, dim: int) -> Integrand:
    """Return an Integrand for a registered name, an Integrand or any callable.

    Parameters
    ----------
    integrand : str, Integrand or callable
        A registered name (built with default parameters for ``dim``), an Integrand built
        for ``dim`` (returned as it is), or a callable ``x[..., dim] -> [...]`` on the unit
        cube (wrapped in a :class:`CallableIntegrand` without an exact value).
    dim : int
        Dimension of the primary sample space.

    Returns
    -------
    Integrand
        The integrand.

    Raises
    ------
    StratbenchTypeError
        If ``integrand`` is none of these, or an Integrand was built for another ``dim``.
    StratbenchValueError
        If the name is not registered or ``dim`` is invalid for it.
    """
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
