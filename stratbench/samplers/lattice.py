"""Randomly shifted rank-1 lattice rules, n = 2^m, from an embedded generating vector."""

from __future__ import annotations

import functools
import numbers

import numpy as np
import torch

from ..core.errors import StratbenchTypeError, StratbenchValueError
from ..core.params import choice, positive_int, real, vector as real_vector
from . import rates
from .base import Sampler, Stratification
from .shifted import ShiftedSets
from .lattice_cbc import MAX_LOG2_N, cached_vector

#: components built by default (the CBC prefix property: the first d of a longer vector are the
#: vector CBC builds for d, so one construction serves every dim up to this)
DEFAULT_DIMS = 32
#: default largest log2 n of the embedded rules
DEFAULT_LOG2_N = 20
#: smallest level of the embedding the construction weighs (coarser rules are all alike)
EMBEDDED_FROM = 4


def default_weights(dims: int) -> tuple[float, ...]:
    """Product weights gamma_j = 1 / j^2, summable as the theory of [1]_ asks.

    Parameters
    ----------
    dims : int
        Number of components.

    Returns
    -------
    tuple of float
        ``(1, 1/4, 1/9, ...)``, ``dims`` entries.

    References
    ----------
    .. [1] I. H. Sloan and H. Woźniakowski, "When are quasi-Monte Carlo algorithms efficient
       for high dimensional integrals?", Journal of Complexity 14(1), 1998.
    """
    return tuple(1.0 / j**2 for j in range(1, dims + 1))


def tent(x: torch.Tensor) -> torch.Tensor:
    """The baker's (tent) transformation ``1 - abs(2x - 1)``, in place.

    Parameters
    ----------
    x : torch.Tensor
        Values in [0, 1], overwritten.

    Returns
    -------
    torch.Tensor
        ``x``, transformed.
    """
    return x.mul_(2.0).sub_(1.0).abs_().neg_().add_(1.0)


class Lattice(ShiftedSets, Sampler):
    """Rank-1 lattice rule x_i = frac(i z / n + shift), n = 2^m, one uniform shift per trial.

    The Cranley-Patterson shift makes the estimate unbiased. The generating vector z is built
    by the fast component-by-component construction [3]_ for the embedded rules of 2^4 ..
    2^max_log2_n points [4]_ (see :mod:`stratbench.samplers.lattice_cbc`), once per (range,
    dims, weights, kernel), and
    cached on disk in the user cache directory (:mod:`stratbench.core.cache`). The 2^m-point
    rule uses z mod 2^m, so the sets are the prefixes of one extensible lattice sequence.
    Points are index-wise (:meth:`points_at`): point i needs only i, never the rest of the set.

    Parameters
    ----------
    periodize : {"none", "tent"}
        "tent" applies the baker's transformation ``1 - abs(2x - 1)`` after the shift [1]_:
        integrands that are smooth but not periodic then see the rate of periodic ones of
        half their smoothness, variance about N^-4 instead of N^-2. Its vector is built for
        the Korobov space of smoothness 2 (kernel B_4), the plain one for smoothness 1 (B_2).
    weights : float or list of float, optional
        Product weights gamma_j > 0 of the construction: one number for all components, or
        one per component (which also bounds the dimension). Default 1 / j^2
        (:func:`default_weights`).
    max_log2_n : int, default 20
        Largest m of the embedded rules, at most 30.
    vector : list of int, optional
        A published generating vector to use instead of the construction (e.g. Cools, Kuo and
        Nuyens' ``lattice-39102-1024-1048576.3600``), entries in [1, 2^max_log2_n); n = 2^m
        with m <= ``max_log2_n``, the n it was built for, and dim <= its length.

    Raises
    ------
    StratbenchValueError
        For an unknown ``periodize``, a ``max_log2_n`` outside [1, 30], a weight <= 0 or a
        vector entry outside [1, 2^max_log2_n).
    StratbenchTypeError
        For weights or a vector that are not numbers, or lists of them.

    Notes
    -----
    A randomly shifted lattice rule has variance O(N^(-2 alpha + eps)) for integrands of
    Korobov smoothness alpha [1]_ [2]_: smooth non-periodic integrands have Fourier
    coefficients of order prod 1 / abs(h_j), so -2; after the tent transform their cosine
    coefficients decay like prod 1 / h_j^2 [5]_, so -4. Periodic smooth integrands converge
    faster still; no rate is proven for discontinuous or singular ones. The bounds hold up to
    (log N)^(2 alpha (d - 1)) for good lattice rules in fixed dimension [6]_, the log factor
    declared; none for additive f, whose 1D projections are shifted grids.

    References
    ----------
    .. [1] F. J. Hickernell, "Obtaining O(N^(-2+epsilon)) convergence for lattice quadrature
       rules", Monte Carlo and Quasi-Monte Carlo Methods 2000, Springer, 2002.
    .. [2] I. H. Sloan and S. Joe, "Lattice Methods for Multiple Integration", Oxford
       University Press, 1994.
    .. [3] D. Nuyens and R. Cools, "Fast component-by-component construction of rank-1
       lattice rules with a non-prime number of points", Journal of Complexity 22(1), 2006.
    .. [4] R. Cools, F. Y. Kuo and D. Nuyens, "Constructing embedded lattice rules for
       multivariate integration", SIAM Journal on Scientific Computing 28(6), 2006.
    .. [5] J. Dick, D. Nuyens and F. Pillichshammer, "Lattice rules for nonperiodic smooth
       integrands", Numerische Mathematik 126(2), 2014.
    .. [6] H. Niederreiter, "Random Number Generation and Quasi-Monte Carlo Methods", SIAM,
       1992.
    """

    rate_source = ("Hickernell 2002; Sloan and Joe 1994: -2 for smooth non-periodic f under a "
                   "random shift, -4 after the tent transform (Dick, Nuyens and Pillichshammer "
                   "2014), up to log factors; none for discontinuous or singular f")

    def __init__(self, periodize: str = "none", weights=None, max_log2_n: int = DEFAULT_LOG2_N,
                 vector=None):
        self.periodize = choice(periodize, "periodize", "lattice", ("none", "tent"))
        self.max_log2_n = positive_int(max_log2_n, "max_log2_n", "lattice")
        if self.max_log2_n > MAX_LOG2_N:
            raise StratbenchValueError(
                f"lattice: parameter max_log2_n must be <= {MAX_LOG2_N}, got {max_log2_n}")
        self.weights = None if weights is None else _weights(weights)
        self.vector = None if vector is None else _published(vector, self.max_log2_n)

    @property
    def alpha(self) -> int:
        """Smoothness of the Korobov space the vector is built for (2 with the tent)."""
        return 2 if self.periodize == "tent" else 1

    @property
    def max_dim(self) -> int | None:  # type: ignore[override]
        if self.vector is not None:
            return len(self.vector)
        if isinstance(self.weights, tuple) and len(self.weights) > 1:
            return len(self.weights)
        return None

    def expected_slope(self, smoothness, dim, additive=False):
        if smoothness != rates.SMOOTH:
            return None
        return -4.0 if self.periodize == "tent" else -2.0

    def log_power(self, smoothness, dim, additive=False):
        if smoothness != rates.SMOOTH or additive:
            return 0.0
        return float(2 * self.alpha * (dim - 1))

    def admits(self, n, dim):
        return n >= 1 and n & (n - 1) == 0 and n <= 2**self.max_log2_n

    def admissible_rule(self, dim):
        return f"n = 2^m with m <= {self.max_log2_n}"

    def nearest(self, n, dim):
        top = 2**self.max_log2_n
        if n >= top:
            return [top]
        low = 1 << (max(n, 1).bit_length() - 1)
        return [low] if low * 2 > top else [low, low * 2]

    def generating_vector(self, dim: int) -> np.ndarray:
        """The first ``dim`` components of the generating vector z.

        Parameters
        ----------
        dim : int
            Dimension of the cube.

        Returns
        -------
        numpy.ndarray
            int64 ``(dim,)``: the vector for 2^max_log2_n points (the 2^m-point rule uses it
            mod 2^m), built on first use and cached.
        """
        if self.vector is not None:
            return np.asarray(self.vector[:dim], dtype=np.int64)
        dims = max(dim, DEFAULT_DIMS)
        if self.weights is None:
            weights = default_weights(dims)
        elif len(self.weights) == 1:
            weights = self.weights * dims
        else:
            weights = self.weights
        return _built(min(EMBEDDED_FROM, self.max_log2_n), self.max_log2_n, weights,
                      self.alpha)[:dim]

    def strata(self, n, dim):
        """Each coordinate with z_j odd is a shifted 1D grid: n strata of one point (with the
        tent, which folds the circle onto itself, n / 2 strata of two)."""
        z = self.generating_vector(dim) % n
        out = []
        for j in range(dim):
            if n == 1 or z[j] % 2 == 1:
                if self.periodize == "tent" and n >= 2:
                    out.append(Stratification((j,), (n // 2,), 2))
                else:
                    out.append(Stratification((j,), (n,), 1))
        return out

    def points_at(self, index: torch.Tensor, n: int, shifts: torch.Tensor) -> torch.Tensor:
        """Points ``index`` of the n-point rule under each shift.

        Parameters
        ----------
        index : torch.Tensor
            int64 ``(k,)``, values in [0, n).
        n : int
            Admissible number of points of the rule.
        shifts : torch.Tensor
            float64 ``(sets, dim)`` in [0, 1).

        Returns
        -------
        torch.Tensor
            float64 ``(sets, k, dim)`` in [0, 1].
        """
        return self.shifted(self.base_points(index, n, shifts.shape[-1]), shifts)

    def base_points(self, index: torch.Tensor, n: int, dim: int) -> torch.Tensor:
        """The unshifted rule {i z / n} at the indices, exact.

        Parameters
        ----------
        index : torch.Tensor
            int64 ``(k,)``, values in [0, n).
        n : int
            Admissible number of points of the rule.
        dim : int
            Dimension of the cube.

        Returns
        -------
        torch.Tensor
            float64 ``(k, dim)`` in [0, 1).
        """
        z = torch.from_numpy(self.generating_vector(dim) % n)
        return (index.view(-1, 1) * z).remainder_(n).to(torch.float64).div_(n)

    def whole_base(self, n: int, dim: int) -> torch.Tensor:
        return _rule(tuple(int(v) for v in self.generating_vector(dim) % n), n)

    def folds(self):
        """Whether the tent map follows the wrap (``periodize="tent"``).

        Returns
        -------
        bool
        """
        return self.periodize == "tent"

    def shifted(self, base: torch.Tensor, shifts: torch.Tensor) -> torch.Tensor:
        x = super().shifted(base, shifts)
        return tent(x) if self.periodize == "tent" else x


@functools.lru_cache(maxsize=4)
def _rule(z: tuple[int, ...], n: int) -> torch.Tensor:
    """The unshifted n-point rule {i z / n}: float64 ``(n, dim)``, reused by every call."""
    index = torch.arange(n, dtype=torch.int64).view(-1, 1)
    return (index * torch.tensor(z, dtype=torch.int64)).remainder_(n).to(torch.float64).div_(n)


@functools.lru_cache(maxsize=16)
def _built(m_min: int, m_max: int, weights: tuple[float, ...], alpha: int) -> np.ndarray:
    vector = cached_vector(m_min, m_max, weights, alpha)
    vector.setflags(write=False)
    return vector


def _weights(value) -> tuple[float, ...]:
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return (real(value, "weights", "lattice", low=0.0, low_open=True),)
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) == 0:
        raise StratbenchTypeError(
            f"lattice: parameter weights must be a positive number or a non-empty list of them,"
            f" got {value!r}")
    return tuple(real_vector(value, "weights", "lattice", len(value), low=0.0, low_open=True))


def _published(value, max_log2_n: int) -> tuple[int, ...]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) == 0:
        raise StratbenchTypeError(
            f"lattice: parameter vector must be a non-empty list of ints, got {value!r}")
    items = list(value.tolist() if hasattr(value, "tolist") else value)
    out = []
    for i, z in enumerate(items):
        if isinstance(z, bool) or not isinstance(z, numbers.Integral):
            raise StratbenchTypeError(
                f"lattice: parameter vector[{i}] must be an int, got {z!r}")
        if not 0 < z < 2**max_log2_n:
            raise StratbenchValueError(
                f"lattice: parameter vector[{i}] must be in [1, 2^max_log2_n = "
                f"{2**max_log2_n}), got {z}")
        out.append(int(z))
    return tuple(out)
