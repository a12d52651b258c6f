"""Latin hypercube (N-rooks) sampling."""

from __future__ import annotations

from ..core.params import flag
from . import compiled, in_place, rates
from .base import Sampler, Stratification
from .cell_points import point_index, uniform_range
from .permutations import HashedPermutationCounts, rotated_permute


class LatinHypercube(HashedPermutationCounts, Sampler):
    """Latin hypercube (N-rooks) sampling: each axis cut into n rows holding one point each.

    Any n up to 2^32, the range of Kensler's 32-bit hashed permutation [3]_.

    Index-wise: coordinate j of point i is ``(pi_j(i) + u) / n``, ``pi_j`` Kensler's hashed
    permutation of range(n) selected by the set's key word 2j and rotated by key word 2j + 1
    (:func:`~stratbench.samplers.permutations.rotated_permute`). The rotation makes every
    point's row on each axis uniform, so each point is uniform in the cube whatever the hash;
    the permutation is the one a 32-bit pattern selects, not a uniform draw from all n! of
    them (that would cost a second random number per coordinate). Every chunk of a set
    computes its rows alike, so sets of any n stream.

    Parameters
    ----------
    centered : bool, default False
        Put each point at its row's centre instead of jittering it inside the row.

    Raises
    ------
    StratbenchTypeError
        If ``centered`` is not a bool.

    Notes
    -----
    Every one-dimensional projection is a stratified set of n rows [1]_ [2]_: an additive f,
    or any f in dim 1, sees 1D jittered sampling's rate (-3 smooth, -2 discontinuous); the
    non-additive rest of f keeps plain Monte Carlo's -1 (:func:`~stratbench.samplers.rates.
    latin`). No rate for singular f.

    References
    ----------
    .. [1] M. Stein, "Large sample properties of simulations using Latin hypercube
       sampling", Technometrics 29(2), 1987.
    .. [2] A. B. Owen, "A central limit theorem for Latin hypercube sampling", Journal of
       the Royal Statistical Society, Series B 54(2), 1992.
    .. [3] A. Kensler, "Correlated multi-jittered sampling", Pixar Technical Memo 13-01,
       2013.
    """

    sorts = False
    index_wise = True
    rate_source = ("Stein 1987, Owen 1992: 1D jittered's rate for additive f (or dim 1), -1 "
                   "for the non-additive rest; none for singular f")

    def expected_slope(self, smoothness, dim, additive=False):
        return rates.latin(smoothness, dim, additive, rates.plain)

    def __init__(self, centered: bool = False):
        self.centered = flag(centered, "centered", "latin_hypercube")

    def strata(self, n, dim):
        return [Stratification((d,), (n,), 1) for d in range(dim)]

    def key_words(self, n, dim):
        """A pattern and a rotation per axis."""
        return 2 * dim

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        words = keys.view(len(keys), 1, dim, 2)
        if not self.centered:
            jitter = uniform_range(generators, stop - start, dim, dtype)
            if compiled.enabled(jitter, keys):
                return compiled.latin_range(jitter, start, n, words[:, 0])
        rows = rotated_permute(point_index(start, stop, keys.device).view(1, -1, 1), n, words)
        if self.centered:
            return rows.to(dtype).add_(0.5).div_(n)
        return jitter.add_(rows.to(dtype)).div_(n)

    def _form_into(self, n, dim, start, stop, keys, generators, out):
        """Jittered sets: the jitter drawn into ``out`` and moved into its rows there
        (:func:`~stratbench.samplers.in_place.latin_into`); centred sets, and a subclass that
        forms its points its own way, are formed that way and copied in."""
        if self.centered or not in_place.served(out) or not compiled.enabled(keys) or \
                type(self)._sample_range is not LatinHypercube._sample_range:
            return False
        return in_place.latin_into(start, n, keys.view(len(keys), dim, 2), generators,
                                   self.strata(n, dim), out, self.name)
