"""Plain Monte Carlo: independent uniform points."""

from __future__ import annotations

from . import rates
from .base import Sampler
from .cell_points import uniform_range


class Independent(Sampler):
    """Independent uniform points: plain Monte Carlo, any n.

    Index-wise: a chunk is its own uniforms, drawn in the requested dtype.

    Notes
    -----
    The variance of the estimate is Var f / N for any square-integrable f (the central limit
    theorem applies), a slope of -1; a singular f may have infinite variance, so no rate is
    stated for it.
    """

    index_wise = True
    rate_source = ("-1 for any square-integrable f (the central limit theorem); none for "
                   "singular f, whose variance may be infinite")

    exemptions = {"declared_stratification": "plain Monte Carlo: independent points promise no "
                                             "stratification"}

    discrepancy_from_cells = True

    def expected_slope(self, smoothness, dim, additive=False):
        return rates.plain(smoothness, dim)

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        return uniform_range(generators, stop - start, dim, dtype)

    def _form_into(self, n, dim, start, stop, keys, generators, out):
        """The uniforms drawn straight into ``out``, then finished there."""
        self._finish_in_place(uniform_range(generators, stop - start, dim, out.dtype, out))
        return True
