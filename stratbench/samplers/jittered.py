"""Jittered sampling: M^dim equal cells (or explicit per-axis counts), k points in each."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..core.errors import StratbenchTypeError
from ..core.params import positive_int
from . import in_place, rates
from .base import Sampler, Stratification, integer_root
from .cell_points import jitter_range, point_index, uniform_range


class Jittered(Sampler):
    """Jittered (stratified) sampling: M^dim equal cells, ``per_stratum`` uniform points in each.

    n = per_stratum * M^dim, or per_stratum * prod(strata) with explicit cells per axis.
    Index-wise: point i lies in cell i // per_stratum (the first axis varies slowest), its
    corner computed from i, so a chunk needs no table of the grid.

    Parameters
    ----------
    per_stratum : int, default 1
        Points in each cell (k), >= 1.
    strata : list of int, optional
        Explicit cells per dimension (e.g. ``[4, 4, 2]``), so n = k * prod(strata) is the
        only admissible count and dim = len(strata); makes high dimensions usable. When
        omitted, M = (n / k)^(1/dim) cells along every axis.

    Raises
    ------
    StratbenchTypeError
        If ``strata`` is not a non-empty list, or ``per_stratum`` or an entry of ``strata``
        is not an int.
    StratbenchValueError
        If ``per_stratum`` or an entry of ``strata`` is below 1.

    Notes
    -----
    With one point in each of N cells of side N^(-1/d), the variance falls like N^-(1+2/d)
    for smooth f and like N^-(1+1/d) for the indicator of a set with a smooth boundary [1]_
    (:func:`~stratbench.samplers.rates.jittered`). Explicit ``strata`` admit one n only, so
    no sweep and no rate; singular f have none either.

    References
    ----------
    .. [1] D. P. Mitchell, "Consequences of stratified sampling in graphics", Proceedings of
       SIGGRAPH 96, 1996.
    """

    index_wise = True
    rate_source = ("Mitchell 1996: -(1 + 2/d) smooth, -(1 + 1/d) discontinuous; none with "
                   "explicit strata (one admissible n, no sweep) and for singular f")

    discrepancy_from_cells = True

    def expected_slope(self, smoothness, dim, additive=False):
        return None if self.strata_per_axis is not None else rates.jittered(smoothness, dim)

    def __init__(self, per_stratum: int = 1, strata: Sequence[int] | None = None):
        self.per_stratum = positive_int(per_stratum, "per_stratum", "jittered")
        if strata is not None:
            if isinstance(strata, (str, bytes)) or not isinstance(strata, Sequence) or not strata:
                raise StratbenchTypeError(
                    f"jittered: parameter strata must be a non-empty list of ints, got {strata!r}"
                )
            strata = [positive_int(s, f"strata[{i}]", "jittered") for i, s in enumerate(strata)]
        self.strata_per_axis = None if strata is None else tuple(strata)

    def cells(self, n: int, dim: int) -> tuple[int, ...] | None:
        """The grid of cells that ``n`` points fill in ``dim`` dimensions.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.

        Returns
        -------
        tuple of int or None
            Cells per axis, or None if ``n`` is not admissible in ``dim`` dimensions.
        """
        if self.strata_per_axis is not None:
            if len(self.strata_per_axis) != dim:
                return None
            ok = n == self.per_stratum * math.prod(self.strata_per_axis)
            return self.strata_per_axis if ok else None
        if n % self.per_stratum:
            return None
        m = integer_root(n // self.per_stratum, dim)
        return (m,) * dim if m else None

    def admits(self, n, dim):
        return self.cells(n, dim) is not None

    def admissible_rule(self, dim):
        if self.strata_per_axis is not None:
            if len(self.strata_per_axis) != dim:
                return f"dim = len(strata) = {len(self.strata_per_axis)}"
            return f"n = {self.per_stratum}*prod(strata) = {self.per_stratum * math.prod(self.strata_per_axis)}"
        return f"n = {self.per_stratum}*M^{dim}"

    def nearest(self, n, dim):
        if self.strata_per_axis is not None:
            if len(self.strata_per_axis) != dim:
                return []
            return [self.per_stratum * math.prod(self.strata_per_axis)]
        root = max(1, int((n / self.per_stratum) ** (1.0 / dim)))
        options = {self.per_stratum * m**dim for m in (root - 1, root, root + 1, root + 2) if m >= 1}
        below = [m for m in options if m < n]
        above = [m for m in options if m > n]
        return ([max(below)] if below else []) + ([min(above)] if above else [])

    def strata(self, n, dim):
        counts = self.cells(n, dim)
        return [Stratification(tuple(range(dim)), counts, self.per_stratum)]

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        offsets = uniform_range(generators, stop - start, dim, dtype)
        index = point_index(start, stop, offsets.device)
        return jitter_range(self.cells(n, dim), self.per_stratum, index, offsets)

    def _form_into(self, n, dim, start, stop, keys, generators, out):
        """The uniforms drawn into ``out`` and moved into their cells there
        (:func:`~stratbench.samplers.in_place.jitter_into`); a subclass that forms its points
        its own way is formed that way and copied in."""
        if not self.index_wise or type(self)._sample_range is not Jittered._sample_range:
            return False
        return in_place.jitter_into(self.cells(n, dim), self.per_stratum, start, generators,
                                    self.strata(n, dim), out, self.name)
