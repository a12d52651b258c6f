"""pbrt-v4 style padded strata: 1D/2D jittered blocks joined by random permutations."""

from __future__ import annotations

import torch

from ..core.errors import StratbenchValueError
from ..core.params import positive_int
from . import in_place, rates
from .base import Sampler, Stratification, integer_root
from .cell_points import jitter_range, point_index, uniform_range
from .pairs import dimension_blocks
from .permutations import rotated_permute


class Padded(Sampler):
    """Padded 1D/2D strata (pbrt-v4's ``StratifiedSampler``): each block jittered on its own.

    Dimensions are grouped as in [1]_, in blocks of ``block_size`` (1 or 2; an odd last
    dimension forms a 1D block); each block is a jittered set of n points and every block after
    the first is shuffled by an independent random permutation per trial. Only the blocks'
    marginals are stratified, so a non-separable integrand across blocks sees plain Monte
    Carlo's rate.

    Parameters
    ----------
    block_size : {2, 1}
        Dimensions per block (n = per_stratum * M^block_size, or M^2 where an odd last
        dimension makes a 1D block beside 2D ones).
    per_stratum : int, default 1
        Points in each block cell, >= 1.

    Index-wise: point i of block b is the jittered point pi_b(i) of that block (pi_0 the
    identity), pi_b Kensler's hashed permutation selected by a key word of the set and
    rotated by another, drawn independently, so that pi_b(i) is uniform over range(n) for
    every i (Kensler's own rotation, by the pattern mod n, is not). Every n, whole or in
    chunks, uses this one family of permutations: not uniform draws from all n!
    permutations, but each point's cell in each block is uniform.

    Raises
    ------
    StratbenchValueError
        If ``block_size`` is not 1 or 2, or ``per_stratum`` is below 1.
    StratbenchTypeError
        If ``per_stratum`` is not an int.

    Notes
    -----
    Blocks of ``block_size`` jittered dimensions joined by random permutations [1]_ [2]_:
    an additive f, or any f in dim <= ``block_size``, sees the block's jittered rate (-3
    smooth with 1D blocks); a non-additive f across blocks sees plain Monte Carlo's -1
    (:func:`~stratbench.samplers.rates.blocks`).

    References
    ----------
    .. [1] M. Pharr, W. Jakob and G. Humphreys, "Physically Based Rendering: From Theory to
       Implementation", 4th edition, MIT Press, 2023.
    .. [2] W. Jarosz, A. Enayet, A. Kensler, C. Kilpatrick and P. Christensen, "Orthogonal
       array sampling for Monte Carlo rendering", Computer Graphics Forum 38(4), 2019.
    """

    sorts = False
    index_wise = True
    rate_source = ("pbrt-v4; Jarosz et al. 2019: the block's jittered rate for additive f (-3 "
                   "smooth with 1D blocks) or dim <= block_size, -1 for non-additive f across "
                   "blocks")

    def expected_slope(self, smoothness, dim, additive=False):
        return rates.blocks(smoothness, dim, additive, self.block_size)

    def __init__(self, block_size: int = 2, per_stratum: int = 1):
        if block_size not in (1, 2) or isinstance(block_size, bool) or not isinstance(block_size, int):
            raise StratbenchValueError(f"padded: parameter block_size must be 1 or 2, got {block_size!r}")
        self.block_size = block_size
        self.per_stratum = positive_int(per_stratum, "per_stratum", "padded")

    def _cells(self, n, width):
        if n % self.per_stratum:
            return None
        m = integer_root(n // self.per_stratum, width)
        return (m,) * width if m else None

    def _widths(self, dim):
        return {len(dims) for dims in dimension_blocks(dim, self.block_size)}

    def admits(self, n, dim):
        return all(self._cells(n, w) for w in self._widths(dim))

    def admissible_rule(self, dim):
        width = max(self._widths(dim))
        return f"n = {self.per_stratum}*M^{width}"

    def nearest(self, n, dim):
        width = max(self._widths(dim))
        root = max(1, int((n / self.per_stratum) ** (1.0 / width)))
        options = sorted({self.per_stratum * m**width for m in (root - 1, root, root + 1, root + 2) if m >= 1})
        below = [m for m in options if m < n]
        above = [m for m in options if m > n]
        return ([below[-1]] if below else []) + ([above[0]] if above else [])

    def strata(self, n, dim):
        return [
            Stratification(dims, self._cells(n, len(dims)), self.per_stratum)
            for dims in dimension_blocks(dim, self.block_size)
        ]

    def key_words(self, n, dim):
        """A pattern and an independent rotation per block joined to the first."""
        return 2 * (len(dimension_blocks(dim, self.block_size)) - 1)

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        offsets = uniform_range(generators, stop - start, dim, dtype)
        index = point_index(start, stop, offsets.device)
        for block, dims in enumerate(dimension_blocks(dim, self.block_size)):
            where = index if block == 0 else rotated_permute(
                index.view(1, -1), n, keys[:, 2 * block - 2:2 * block].unsqueeze(1))
            lo, hi = dims[0], dims[-1] + 1
            offsets[:, :, lo:hi] = jitter_range(self._cells(n, len(dims)), self.per_stratum, where,
                                                offsets[:, :, lo:hi].contiguous())
        return offsets

    def _form_into(self, n, dim, start, stop, keys, generators, out):
        """The jitter drawn into ``out`` and moved into each block's cells there
        (:func:`~stratbench.samplers.in_place.padded_into`); a subclass that forms its points
        its own way is formed that way and copied in."""
        if type(self)._sample_range is not Padded._sample_range or \
                keys.dtype != torch.int64 or keys.device.type != "cpu":
            return False
        blocks = dimension_blocks(dim, self.block_size)
        cells = [self._cells(n, len(dims))[0] for dims in blocks]
        return in_place.padded_into(start, n, keys, blocks, cells, self.per_stratum,
                                    self.strata(n, dim), generators, out, self.name)
