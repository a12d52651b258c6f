"""Antithetic variates: half the layout's points and their reflections ``1 - u``."""

from __future__ import annotations

import torch

from ..core.numerics import open_unit_interval
from .base import Part, Technique, weighted


def reflect(u: torch.Tensor) -> torch.Tensor:
    """The antithetic points ``1 - u``, kept in the open cube.

    Parameters
    ----------
    u : torch.Tensor
        ``(..., dim)`` points of the open unit cube.

    Returns
    -------
    torch.Tensor
        ``1 - u``, clamped into the open interval (a ``u`` below half an ulp of 1 would
        otherwise reflect onto 1 itself).
    """
    return open_unit_interval(1.0 - u)


class Antithetic(Technique):
    """Antithetic variates: the layout draws n/2 points, f is evaluated at each and at its
    reflection ``1 - u``; the estimate is the mean of ``(h(u) + h(1 - u)) / 2``.

    The reflection is applied to the layout's own points before the warp, so the technique
    composes with every layout and warp. ``n`` counts integrand evaluations: it must be even
    and ``n / 2`` admissible for the layout.

    For a monotone f of one variable the pair's values are negatively correlated and the
    variance falls below plain Monte Carlo's; for f symmetric about the centre
    (``f(u) = f(1 - u)``) the pair is one value twice and the variance doubles (half as many
    distinct points).

    Which strata survive the reflection: a jittered grid's cells map onto cells (the
    reflected set is again jittered on the same grid); an elementary interval of base b maps
    onto an elementary interval of the same shape (digit ``a -> b^k - 1 - a``), so the
    reflection of a (t, m, s)-net, scrambled or not, is a (t, m, s)-net, and a Latin
    hypercube's rows map onto rows; a rank-1 lattice shifted by Delta reflects onto the same
    lattice shifted by -Delta. What is lost is the finer stratification of n points: the
    union of n/2 points and their reflections is stratified like n/2 points (pairs in
    mirrored cells), and the union of a net and its reflection is in general not a
    (t, m+1, s)-net. See ``docs/techniques.md``.

    Examples
    --------
    >>> import math, stratbench as sb
    >>> anti = sb.techniques.get("antithetic")
    >>> res = sb.run_trials(lambda x: x[..., 0].exp(), "independent", dim=1, n=64,
    ...                     trials=400, seed=0, technique=anti)
    >>> abs(res.mean - (math.e - 1)) < 5 * res.stderr
    True
    """

    def _splits(self, n, layout, dim):
        return n % 2 == 0

    def _parts(self, n, layout, dim):
        return [Part(n // 2, dim, layout, evaluations=2)]

    def _nearest(self, n, layout, dim):
        return [2 * m for m in layout.nearest(max(1, n // 2), dim)] + \
               [2 * m for m in layout.nearest(max(1, -(-n // 2)), dim)]

    def admissible_rule(self, layout, dim):
        return f"n = 2 m, m admissible for {layout.name} ({layout.admissible_rule(dim)})"

    def composition(self, layout):
        if layout == "independent":
            return ("pays where f is monotone (the pair's values are negatively correlated: "
                    "30.9x on e^x); doubles the variance where f is symmetric about the centre")
        if layout in ("jittered", "grid", "latin_hypercube", "multi_jittered",
                      "correlated_multi_jittered", "orthogonal_array", "padded"):
            return ("the reflection maps cells onto mirrored cells, so the set stays "
                    "stratified, but on the strata of n/2 points: pairs in mirrored cells "
                    "replace the n-cell stratification, and only f's part that is odd about "
                    "the centre within the coarser cells is cancelled")
        if layout in ("sobol", "halton", "pmj02"):
            return ("the reflection of a (t, m, s)-net is a (t, m, s)-net (each digit "
                    "complemented), but the union of a net and its reflection is in general "
                    "not a (t, m+1, s)-net: the finer strata of n points are lost")
        if layout in ("lattice", "lattice_cbc", "kronecker"):
            return ("a lattice shifted by Delta reflects onto the same lattice shifted by "
                    "-Delta: the union is the n/2-point rule at two shifts, a coarser rule "
                    "than n points; an unshifted rank-1 lattice is symmetric "
                    "(1 - x_i = x_(n-i)), where the reflection adds no new point at all")
        return ""

    def _statistics(self, index, f, warp, u):
        ahead, x, _ = weighted(f, warp, u)
        behind, _, _ = weighted(f, warp, reflect(u))
        return 0.5 * (ahead.to(torch.float64) + behind.to(torch.float64)), x

    def _combine(self, means):
        return means[0][:, 0]
