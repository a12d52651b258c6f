"""Test functions of the quasi-Monte Carlo literature with exact integrals: Keister's
radial cosine, Sobol's g-function, a Morokoff-Caflisch product, and the Ishigami function."""

from __future__ import annotations

import math

import torch
from scipy import special

from ..core.numerics import open_unit_interval
from ..core.params import as_tensor, choice, per_dim, real
from .base import Integrand


def keister_exact(dim: int) -> float:
    """The Keister integral ``int_{R^d} cos(|x|) exp(-|x|^2) dx`` in ``dim`` dimensions.

    In polar coordinates it is ``2 pi^(d/2) / Gamma(d/2) * C_d`` with
    ``C_j = int_0^inf r^(j-1) exp(-r^2) cos r dr`` and ``S_j`` the same with ``sin r``.
    Integrating by parts gives ``C_j = ((j-2) C_(j-2) - S_(j-1)) / 2`` and
    ``S_j = ((j-2) S_(j-2) + C_(j-1)) / 2``, from ``C_1 = sqrt(pi) exp(-1/4) / 2`` and
    ``S_1 = F(1/2)`` (Dawson's integral), with ``C_2 = (1 - S_1) / 2`` and ``S_2 = C_1 / 2``
    (the recursion of GAIL's ``Keistertrue``, which QMCPy's Keister integrand follows).

    Parameters
    ----------
    dim : int
        Dimension, >= 1.

    Returns
    -------
    float
        The integral (1.3803884470431429 in dim 1, 1.8081864292636195 in dim 2).

    Examples
    --------
    >>> round(keister_exact(2), 12)
    1.808186429264
    """
    cos_, sin_ = [0.0] * (dim + 1), [0.0] * (dim + 1)
    cos_[1] = math.sqrt(math.pi) * math.exp(-0.25) / 2
    sin_[1] = float(special.dawsn(0.5))
    if dim >= 2:
        cos_[2], sin_[2] = (1 - sin_[1]) / 2, cos_[1] / 2
    for j in range(3, dim + 1):
        cos_[j] = ((j - 2) * cos_[j - 2] - sin_[j - 1]) / 2
        sin_[j] = ((j - 2) * sin_[j - 2] + cos_[j - 1]) / 2
    return 2 * math.pi ** (dim / 2) / math.gamma(dim / 2) * cos_[dim]


class Keister(Integrand):
    """Keister's integrand (Keister 1996): ``pi^(d/2) cos(|Phi^-1(u)| / sqrt 2)``.

    It is ``int_{R^d} cos(|x|) exp(-|x|^2) dx`` written as an expectation over
    ``x ~ N(0, I/2)``, mapped from the cube by the normal inverse CDF, as in QMCPy's
    ``Keister``. Its effective dimension is high (every coordinate matters equally).

    Parameters
    ----------
    dim : int
        Dimension of the unit cube.

    Notes
    -----
    The exact value comes from the recursion of :func:`keister_exact`. Points are clamped
    into the open interval before the inverse CDF.

    References
    ----------
    B. D. Keister, "Multidimensional quadrature algorithms", Computers in Physics 10 (1996).
    """

    smoothness = "smooth"
    nonnegative = False

    def _evaluate(self, x):
        z = torch.special.ndtri(open_unit_interval(x))
        return math.pi ** (self.dim / 2) * torch.cos(z.norm(dim=-1) / math.sqrt(2.0))

    def _exact(self):
        return keister_exact(self.dim)


class SobolG(Integrand):
    """Sobol's g-function ``prod (|4 x_i - 2| + a_i) / (1 + a_i)``, exact integral 1.

    Coordinate i matters less as ``a_i`` grows (its first-order Sobol' index is
    ``1 / (3 (1 + a_i)^2)`` over the sum of such terms plus products), the standard test of
    sensitivity analysis and of QMC's effective dimension.

    Parameters
    ----------
    dim : int
        Dimension of the unit cube.
    a : float or list of float, optional
        The coefficients, each >= 0; a number applies to every axis. Default
        ``a_i = (i - 1) / 2`` for ``i = 1..d`` (coordinate importance falling steadily, the
        choice of Kucherenko et al.).

    Raises
    ------
    StratbenchTypeError
        If ``a`` is neither a number nor a list of numbers.
    StratbenchValueError
        If an ``a_i`` is negative or not finite, or the list's length is not ``dim``.

    Notes
    -----
    Each factor integrates to 1 (``int_0^1 |4x - 2| dx = 1``). The factors have a kink at
    x = 1/2 (Lipschitz, not differentiable there); the class is "smooth" for the rate
    theory, which needs Lipschitz continuity only for the jittered and Latin rates.
    """

    smoothness = "smooth"

    def __init__(self, dim: int, a=None):
        super().__init__(dim)
        if a is None:
            a = [(i - 1) / 2 for i in range(1, dim + 1)]
        self.a = per_dim(a, "a", self.name, dim, low=0.0)

    def _evaluate(self, x):
        a = as_tensor(self.a, x)
        return ((4 * x - 2).abs().add(a) / (1 + a)).prod(-1)

    def _exact(self):
        return 1.0


#: the two product functions of Morokoff and Caflisch (1995) with integral 1
MOROKOFF_CAFLISCH_VARIANTS = ("power", "reciprocal")


class MorokoffCaflisch(Integrand):
    """A product test function of Morokoff and Caflisch (1995), exact integral 1.

    ``variant="power"``: their first function ``f_1 = (1 + 1/d)^d prod x_i^(1/d)``, every
    coordinate equally important and the product concentrating near the corner (1, ..., 1)
    as d grows; ``variant="reciprocal"``: their second, ``f_2 = (d - 1/2)^-d prod (d - x_i)``
    (nearly constant, dominated by its additive part).

    Parameters
    ----------
    dim : int
        Dimension of the unit cube.
    variant : {"power", "reciprocal"}, default "power"
        Which of the two functions.

    Raises
    ------
    StratbenchValueError
        If ``variant`` is not one of the two.

    Notes
    -----
    ``int_0^1 x^(1/d) dx = d / (d + 1)`` and ``int_0^1 (d - x) dx = d - 1/2`` give 1 for both.
    ``x^(1/d)`` has an infinite derivative at 0 (square root in dim 2): bounded and
    continuous, "smooth" for the theory of the jittered rate only loosely.

    References
    ----------
    W. J. Morokoff and R. E. Caflisch, "Quasi-Monte Carlo integration", Journal of
    Computational Physics 122 (1995), 218-230.
    """

    smoothness = "smooth"

    def __init__(self, dim: int, variant: str = "power"):
        super().__init__(dim)
        self.variant = choice(variant, "variant", self.name, MOROKOFF_CAFLISCH_VARIANTS)

    def _evaluate(self, x):
        d = self.dim
        if self.variant == "power":
            return (1 + 1 / d) ** d * x.pow(1 / d).prod(-1)
        return ((d - x) / (d - 0.5)).prod(-1)

    def _exact(self):
        return 1.0


class Ishigami(Integrand):
    """The Ishigami function ``sin y1 + a sin^2 y2 + b y3^4 sin y1`` on ``[-pi, pi]^3``.

    The cube is mapped onto ``[-pi, pi]^3`` by ``y = pi (2u - 1)``; the integrand is the mean
    over the box (the uniform expectation), ``a / 2``. The classic test of sensitivity
    analysis: strongly non-linear, non-monotone, with an interaction of y1 and y3.

    Parameters
    ----------
    dim : int
        Must be 3.
    a : float, default 7.0
        Weight of ``sin^2 y2``.
    b : float, default 0.1
        Weight of ``y3^4 sin y1``.

    Raises
    ------
    StratbenchTypeError
        If ``a`` or ``b`` is not a number.
    StratbenchValueError
        If ``dim`` is not 3, or ``a`` or ``b`` is not finite.

    Notes
    -----
    ``sin y1`` and ``y3^4 sin y1`` integrate to 0 (odd in y1), ``sin^2 y2`` to 1/2.

    References
    ----------
    T. Ishigami and T. Homma, "An importance quantification technique in uncertainty
    analysis for computer models", ISUMA 1990.
    """

    smoothness = "smooth"
    nonnegative = False
    fixed_dim = 3

    def __init__(self, dim: int, a: float = 7.0, b: float = 0.1):
        super().__init__(dim)
        self.a = real(a, "a", self.name)
        self.b = real(b, "b", self.name)

    def _evaluate(self, x):
        y = math.pi * (2 * x - 1)
        s1 = torch.sin(y[..., 0])
        return s1 + self.a * torch.sin(y[..., 1]) ** 2 + self.b * y[..., 2] ** 4 * s1

    def _exact(self):
        return self.a / 2


__all__ = ["Keister", "SobolG", "MorokoffCaflisch", "Ishigami", "keister_exact",
           "MOROKOFF_CAFLISCH_VARIANTS"]
