"""A fixed grid of M^dim strata filled with n / M^dim points each (the CGAFaq entry's pseudocode integrateMCStratified)."""

from __future__ import annotations

from ..core.errors import StratbenchValueError
from ..core.params import positive_int
from . import in_place, rates
from .base import Sampler, Stratification
from .cell_points import jitter_range, point_index, uniform_range


class Grid(Sampler):
    """Fixed strata: M cells per axis, each holding n / M^dim uniform points.

    n is a multiple of M^dim (the CGAFaq pseudocode's ``integrateMCStratified(f, M, N)``).
    Index-wise: point i lies in cell i // (n / M^dim).

    Parameters
    ----------
    strata : int, default 2
        Cells per dimension (M), >= 1, fixed while n grows; at most 2^24 cells in all.

    Raises
    ------
    StratbenchTypeError
        If ``strata`` is not an int.
    StratbenchValueError
        If ``strata`` is below 1 (or, when sampling, the grid has more than
        :attr:`max_cells` cells).

    Notes
    -----
    The strata stay fixed as n grows, so more points per cell only average within cells:
    the variance is that of Monte Carlo within each stratum, a slope of -1 with a smaller
    constant; no rate for singular f.
    """

    index_wise = True
    rate_source = ("-1: the strata are fixed, so more points per cell only average within "
                   "cells (the central limit theorem within each); none for singular f")

    discrepancy_from_cells = True

    def expected_slope(self, smoothness, dim, additive=False):
        return rates.plain(smoothness, dim)

    #: cells a grid may hold before it is refused (memory for the cell table)
    max_cells = 2**24

    def __init__(self, strata: int = 2):
        self.strata_per_axis = positive_int(strata, "strata", "grid")

    def _cells(self, dim):
        cells = self.strata_per_axis**dim
        if cells > self.max_cells:
            raise StratbenchValueError(
                f"grid strata={self.strata_per_axis} in dim {dim} makes {cells} cells "
                f"(more than {self.max_cells}); lower strata"
            )
        return cells

    def admits(self, n, dim):
        return n % self._cells(dim) == 0

    def admissible_rule(self, dim):
        return f"n a multiple of {self.strata_per_axis}^{dim} = {self._cells(dim)}"

    def nearest(self, n, dim):
        cells = self._cells(dim)
        below = (n // cells) * cells
        return ([below] if below >= cells else []) + [below + cells]

    def strata(self, n, dim):
        cells = self._cells(dim)
        return [Stratification(tuple(range(dim)), (self.strata_per_axis,) * dim, n // cells)]

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        offsets = uniform_range(generators, stop - start, dim, dtype)
        index = point_index(start, stop, offsets.device)
        per_cell = n // self._cells(dim)
        return jitter_range((self.strata_per_axis,) * dim, per_cell, index, offsets)

    def _form_into(self, n, dim, start, stop, keys, generators, out):
        """The uniforms drawn into ``out`` and moved into their cells there
        (:func:`~stratbench.samplers.in_place.jitter_into`); a subclass that forms its points
        its own way is formed that way and copied in."""
        if not self.index_wise or type(self)._sample_range is not Grid._sample_range:
            return False
        return in_place.jitter_into((self.strata_per_axis,) * dim, n // self._cells(dim), start,
                                    generators, self.strata(n, dim), out, self.name)
