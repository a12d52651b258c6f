"""Randomly shifted Kronecker (Weyl) sequences: x_i = frac(i alpha + shift), any n."""

from __future__ import annotations

import functools
import math
from fractions import Fraction

import torch

from ..core.errors import StratbenchValueError
from ..core.params import real_or_list
from . import rates
from .base import Sampler
from .shifted import ShiftedSets

#: a given alpha_j is refused as rational when a fraction p/q with q <= this lies within
#: RATIONAL_TOLERANCE of it (the sequence would then repeat, or nearly repeat, after q points)
MAX_DENOMINATOR = 10_000
RATIONAL_TOLERANCE = 1e-12
#: bits of alpha_j multiplied exactly by the index (the rest, below 2^-26, adds a rounding
#: error of about i * 2^-79): frac(i alpha) stays accurate to 2^-52 for i < 2^27
SPLIT_BITS = 26


@functools.lru_cache(maxsize=64)
def generalized_golden_ratio(dim: int) -> float:
    """phi_d, the unique positive root of x^(d+1) = x + 1 (Roberts 2018), by Newton's method."""
    x = 2.0
    for _ in range(100):
        step = (x ** (dim + 1) - x - 1.0) / ((dim + 1) * x**dim - 1.0)
        x -= step
        if abs(step) < 1e-16:
            break
    return x


def roberts_alpha(dim: int) -> tuple[float, ...]:
    """Roberts' R_d generator alpha_j = frac(phi_d^-j), j = 1..dim."""
    phi = generalized_golden_ratio(dim)
    return tuple(math.fmod(phi ** -(j + 1), 1.0) for j in range(dim))


def rational_approximation(alpha: float) -> Fraction | None:
    """p/q with q <= :data:`MAX_DENOMINATOR` within :data:`RATIONAL_TOLERANCE` of frac(alpha),
    or None (no such fraction: alpha counts as irrational)."""
    value = alpha - math.floor(alpha)
    best = Fraction(value).limit_denominator(MAX_DENOMINATOR)
    return best if abs(float(best) - value) <= RATIONAL_TOLERANCE else None


class Kronecker(ShiftedSets, Sampler):
    """Kronecker sequence with a uniform random shift per trial: x_i = frac(i alpha + shift).

    Index-wise and extensible: any n, and point i depends only on i (:meth:`points_at`).

    Parameters
    ----------
    alpha : float or list of float, optional
        The generator, one irrational per dimension (a single number serves dim 1). Default
        Roberts' R_d sequence: alpha_j = frac(phi_d^-j) with phi_d the positive root of
        x^(d+1) = x + 1, the d-dimensional generalisation of the golden ratio (Roberts 2018,
        "The unreasonable effectiveness of quasirandom sequences"). A value within 1e-12 of a
        fraction with denominator <= 10^4 is refused: a Kronecker sequence must use irrationals.
    """

    exemptions = {"declared_stratification": "a Kronecker set is equidistributed but fills no "
                  "fixed partition evenly at general n (the three-gap theorem bounds its 1D "
                  "gaps only)"}

    def __init__(self, alpha=None):
        if alpha is None:
            self.alpha = None
        else:
            given = real_or_list(alpha, "alpha", "kronecker")
            self.alpha = (given,) if isinstance(given, float) else tuple(given)
            for j, a in enumerate(self.alpha):
                fraction = rational_approximation(a)
                if fraction is not None:
                    name = "alpha" if isinstance(given, float) else f"alpha[{j}]"
                    raise StratbenchValueError(
                        f"kronecker: parameter {name} must be irrational, got {a!r} = "
                        f"{fraction.numerator}/{fraction.denominator} (a rational generator "
                        f"repeats after {fraction.denominator} points)")

    @property
    def max_dim(self) -> int | None:  # type: ignore[override]
        return None if self.alpha is None else len(self.alpha)

    def expected_slope(self, smoothness, dim, additive=False):
        """A randomly shifted Kronecker set is, like a lattice rule, a shifted orbit of a
        rotation: its variance is sum_{h != 0} |f_hat(h)|^2 |S_N(h . alpha)|^2 / N^2, which for
        badly approximable alpha behaves like a lattice rule's up to log factors (Niederreiter
        1992, Ch. 5; Roberts 2018 for R_d): -2 for smooth non-periodic integrands, as for
        :class:`~stratbench.samplers.lattice.Lattice`; no rate for other classes (None)."""
        return -2.0 if smoothness == rates.SMOOTH else None

    def log_power(self, smoothness, dim, additive=False):
        """The Koksma-Hlawka route gives the square of a discrepancy O((log N)^d / N), the bound
        for badly approximable generators (proven in d = 1; for algebraic alpha in d > 1 the
        known bound is N^(-1 + eps), Schmidt 1970): (log N)^(2d), and (log N)^2 for additive
        f, which sees the 1D sets."""
        if smoothness != rates.SMOOTH:
            return 0.0
        return 2.0 if additive else float(2 * dim)

    def generator(self, dim: int) -> tuple[float, ...]:
        """alpha for ``dim`` dimensions."""
        return roberts_alpha(dim) if self.alpha is None else self.alpha[:dim]

    def points_at(self, index: torch.Tensor, shifts: torch.Tensor) -> torch.Tensor:
        """Points ``index`` under each shift: ``index`` int64 ``(k,)``, ``shifts`` float64
        ``(sets, dim)`` in [0, 1) -> float64 ``(sets, k, dim)`` in [0, 1).

        frac(i alpha) is computed as frac(i alpha_high) + i alpha_low with alpha_high the top
        :data:`SPLIT_BITS` bits of alpha, so the integer-sized product i * alpha_high is exact.
        """
        return self.shifted(_orbit(self.generator(shifts.shape[-1]), index), shifts)

    def base_points(self, index: torch.Tensor, n: int, dim: int) -> torch.Tensor:
        """frac(i alpha) at the indices: float64 ``(k, dim)``."""
        return _orbit(self.generator(dim), index)

    def whole_base(self, n: int, dim: int) -> torch.Tensor:
        return _prefix(self.generator(dim), n)


def _orbit(alpha: tuple[float, ...], index: torch.Tensor) -> torch.Tensor:
    """frac(i alpha) for the indices: float64 ``(k, dim)`` in [0, 1)."""
    alpha_t = torch.tensor(alpha, dtype=torch.float64)
    scale = 2.0**SPLIT_BITS
    high = torch.floor(alpha_t * scale) / scale
    low = alpha_t - high
    i = index.to(torch.float64).view(-1, 1)
    x = i * high
    x = x - x.floor() + i * low
    return x.sub_(x.floor())


@functools.lru_cache(maxsize=4)
def _prefix(alpha: tuple[float, ...], n: int) -> torch.Tensor:
    """frac(i alpha) for i < n, reused by every call."""
    return _orbit(alpha, torch.arange(n, dtype=torch.int64))
