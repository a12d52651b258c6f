"""The discretely monitored geometric-average Asian call under Black-Scholes, in closed form."""

from __future__ import annotations

import functools
import math

import numpy as np
import torch

from ..core.numerics import open_unit_interval
from ..core.params import as_tensor, choice, real
from .base import Integrand


def _normal_cdf(x: float) -> float:
    """The standard normal distribution function (by the complementary error function, exact
    to rounding in both tails)."""
    return 0.5 * math.erfc(-x / math.sqrt(2.0))

#: how the Brownian path is built from the d normals
CONSTRUCTIONS = ("standard", "brownian_bridge", "pca")


def monitoring_times(dim: int, maturity: float) -> np.ndarray:
    """The monitoring dates ``t_j = j T / d``, ``j = 1..d``.

    Parameters
    ----------
    dim : int
        Number of dates.
    maturity : float
        The maturity T.

    Returns
    -------
    numpy.ndarray
        ``(dim,)`` float64 dates.
    """
    return maturity * np.arange(1, dim + 1) / dim


def brownian_bridge_matrix(times: np.ndarray) -> np.ndarray:
    """The matrix ``A`` of the Brownian-bridge construction, ``W(t) = A z``.

    The first normal sets the last date, each later one the midpoint (in index) of the
    widest gap still open between two set dates, given its neighbours: the ordering of
    Moskowitz and Caflisch, as QuantLib's ``BrownianBridge`` lays it out for any
    number of dates.

    Parameters
    ----------
    times : numpy.ndarray
        ``(d,)`` increasing positive dates.

    Returns
    -------
    numpy.ndarray
        ``(d, d)`` float64: column i is the path's response to normal ``z_i``.
    """
    d = len(times)
    placed = np.zeros(d, dtype=bool)
    a = np.zeros((d, d))
    a[d - 1, 0] = math.sqrt(times[-1])
    placed[d - 1] = True
    left_start = 0
    for i in range(1, d):
        j = left_start
        while placed[j]:
            j += 1
        k = j
        while not placed[k]:
            k += 1
        mid = j + ((k - 1 - j) >> 1)
        t_left = times[j - 1] if j else 0.0
        span = times[k] - t_left
        right_weight = (times[mid] - t_left) / span
        left_weight = (times[k] - times[mid]) / span
        sd = math.sqrt((times[mid] - t_left) * (times[k] - times[mid]) / span)
        a[mid] = right_weight * a[k] + (left_weight * a[j - 1] if j else 0.0)
        a[mid, i] += sd
        placed[mid] = True
        left_start = k + 1 if k + 1 < d else 0
    return a


def path_matrix(construction: str, times: np.ndarray) -> np.ndarray:
    """The matrix ``A`` with ``W(t_1..t_d) = A z`` for ``z ~ N(0, I)``: ``A A^T = min(t_i, t_j)``.

    Parameters
    ----------
    construction : {"standard", "brownian_bridge", "pca"}
        ``standard``: cumulative sums of increments (lower triangular); ``brownian_bridge``:
        :func:`brownian_bridge_matrix`; ``pca``: eigenvectors of the covariance times the
        square roots of its eigenvalues, largest first (the first normals carry the most
        variance).
    times : numpy.ndarray
        ``(d,)`` increasing dates.

    Returns
    -------
    numpy.ndarray
        ``(d, d)`` float64.
    """
    if construction == "standard":
        steps = np.sqrt(np.diff(np.concatenate([[0.0], times])))
        return np.tril(np.ones((len(times), len(times)))) * steps[None, :]
    if construction == "brownian_bridge":
        return brownian_bridge_matrix(times)
    cov = np.minimum.outer(times, times)
    values, vectors = np.linalg.eigh(cov)
    order = np.argsort(values)[::-1]
    return vectors[:, order] * np.sqrt(np.clip(values[order], 0.0, None))[None, :]


class AsianGeometric(Integrand):
    """Discretely monitored geometric-average Asian call under Black-Scholes.

    The discounted payoff ``exp(-r T) max(G - K, 0)`` with ``G = (prod_j S(t_j))^(1/d)``,
    ``S(t) = s0 exp((r - sigma^2/2) t + sigma W(t))`` at the ``d = dim`` dates
    ``t_j = j T / d``; the path ``W = A Phi^-1(u)`` is built from the cube by the
    ``construction``, which changes nothing in the integral and everything in the effective
    dimension: with ``brownian_bridge`` or ``pca`` the first coordinates carry most of the
    variance, the classic demonstration of why QMC works in high nominal dimension (Caflisch,
    Morokoff and Owen 1997; Glasserman 2004, section 5.5).

    Parameters
    ----------
    dim : int
        Number of monitoring dates (the dimension of the cube).
    s0 : float, default 100.0
        Spot price, > 0.
    strike : float, default 100.0
        Strike K, > 0.
    rate : float, default 0.05
        Risk-free rate r.
    volatility : float, default 0.2
        Volatility sigma, > 0.
    maturity : float, default 1.0
        Maturity T in years, > 0.
    construction : {"standard", "brownian_bridge", "pca"}, default "standard"
        How the path is built from the normals.

    Raises
    ------
    StratbenchTypeError
        If a number is not a real number.
    StratbenchValueError
        If ``s0``, ``strike``, ``volatility`` or ``maturity`` is not positive, a number is
        not finite, or ``construction`` is unknown.

    Notes
    -----
    ``log G`` is normal with mean ``mu = log s0 + (r - sigma^2/2) T (d + 1) / (2d)`` and
    variance ``v = sigma^2 T (d + 1)(2d + 1) / (6 d^2)`` (the mean of ``min(t_i, t_j)``), so
    the price is the Black-Scholes-type closed form
    ``exp(-r T) (exp(mu + v/2) Phi(d1) - K Phi(d2))``, ``d2 = (mu - log K) / sqrt v``,
    ``d1 = d2 + sqrt v`` (Kemna and Vorst 1990 for the continuous average).

    References
    ----------
    A. G. Z. Kemna and A. C. F. Vorst, "A pricing method for options based on average asset
    values", Journal of Banking and Finance 14 (1990); R. E. Caflisch, W. Morokoff and
    A. B. Owen, "Valuation of mortgage backed securities using Brownian bridges to reduce
    effective dimension", Journal of Computational Finance 1 (1997); P. Glasserman, "Monte
    Carlo Methods in Financial Engineering", Springer 2004.
    """

    smoothness = "smooth"
    bounded = False

    def __init__(self, dim: int, s0: float = 100.0, strike: float = 100.0, rate: float = 0.05,
                 volatility: float = 0.2, maturity: float = 1.0, construction: str = "standard"):
        super().__init__(dim)
        self.s0 = real(s0, "s0", self.name, low=0.0, low_open=True)
        self.strike = real(strike, "strike", self.name, low=0.0, low_open=True)
        self.rate = real(rate, "rate", self.name, low=-1.0, high=1.0)
        self.volatility = real(volatility, "volatility", self.name, low=0.0, low_open=True,
                               high=5.0)
        self.maturity = real(maturity, "maturity", self.name, low=0.0, low_open=True, high=100.0)
        self.construction = choice(construction, "construction", self.name, CONSTRUCTIONS)

    @functools.cached_property
    def _matrix(self) -> tuple[float, ...]:
        """``A^T`` flattened (row i: the path's response to z_i), for :func:`as_tensor`."""
        times = monitoring_times(self.dim, self.maturity)
        return tuple(path_matrix(self.construction, times).T.reshape(-1).tolist())

    def _log_average_moments(self) -> tuple[float, float]:
        d, t = self.dim, self.maturity
        mean = math.log(self.s0) + (self.rate - self.volatility ** 2 / 2) * t * (d + 1) / (2 * d)
        var = self.volatility ** 2 * t * (d + 1) * (2 * d + 1) / (6 * d * d)
        return mean, var

    def _evaluate(self, x):
        d = self.dim
        z = torch.special.ndtri(open_unit_interval(x))
        a = as_tensor(self._matrix, x).reshape(d, d)
        mean_w = (z @ a).mean(-1)  # the average of W(t_1..t_d)
        times_mean = self.maturity * (d + 1) / (2 * d)
        log_g = (math.log(self.s0) + (self.rate - self.volatility ** 2 / 2) * times_mean
                 + self.volatility * mean_w)
        return math.exp(-self.rate * self.maturity) * (log_g.exp() - self.strike).clamp(min=0.0)

    def _exact(self):
        mean, var = self._log_average_moments()
        sd = math.sqrt(var)
        d2 = (mean - math.log(self.strike)) / sd
        d1 = d2 + sd
        return math.exp(-self.rate * self.maturity) * (
            math.exp(mean + var / 2) * _normal_cdf(d1)
            - self.strike * _normal_cdf(d2))


__all__ = ["AsianGeometric", "CONSTRUCTIONS", "path_matrix", "brownian_bridge_matrix",
           "monitoring_times"]
