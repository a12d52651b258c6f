"""Correlated multi-jittered sampling (Kensler 2013), for any n."""

from __future__ import annotations

import math

import torch

from ..core.hash_constants import KENSLER_CMJ_MULTIPLIERS, MASK32
from ..core.params import real
from . import compiled, in_place, rates
from .base import Sampler
from .cell_points import point_index, uniform_range
from .multi_jittered import kensler_grid, pair_strata
from .pairs import dimension_blocks
from .permutations import HashedPermutationCounts, kensler_permute


def correlated_rate(smoothness: str, dim: int) -> float | None:
    """The slope of correlated multi-jittered sampling within one pair of axes.

    Kensler's layout [1]_ shares one sub-row permutation across all columns (and one
    sub-column permutation across all rows): every point of row j sits at the same relative
    x-offset delta_j, of size 1/m. A constant gradient cancels (the offsets form a
    permutation), but the mixed part of a smooth non-additive f does not: the row sums G_j
    of df/dx differ by O(m) between rows, so Var ~ (1/N^2) * q * m^2 * (1/m)^2 = 1 / (m^2 q)
    = N^-1.5 for m = q = sqrt(N). Measured: -1.51 with an independent implementation of
    Kensler's swap listing on exp(x + y), against -2.14 with independent per-column shuffles
    (multi-jittered).

    Parameters
    ----------
    smoothness : {"smooth", "discontinuous", "singular"}
        The class of the integrand on the cube.
    dim : int
        Dimension of the block (1 or 2).

    Returns
    -------
    float or None
        -1.5 for smooth f in dim 2, jittered sampling's slope otherwise (None for
        singular f).

    References
    ----------
    .. [1] A. Kensler, "Correlated multi-jittered sampling", Pixar Technical Memo 13-01, 2013.
    """
    if dim > 1 and smoothness == rates.SMOOTH:
        return -1.5
    return rates.jittered(smoothness, dim)


def cmj_points(n: int, index: torch.Tensor, pattern: torch.Tensor, jitter: torch.Tensor,
               aspect: float = 1.0) -> torch.Tensor:
    """Kensler's ``cmj(s, N, p)`` [1]_ for the sample numbers ``index``, one set per pattern word.

    Column permutation ``sx`` and row permutation ``sy`` are Kensler's hashed permutations
    selected by the pattern; every row of cells shares ``sx`` and every column shares ``sy``
    (the correlation). Both are tabulated per set (about sqrt(n) entries each) and gathered,
    so any range of sample numbers costs in proportion to its length.

    Parameters
    ----------
    n : int
        Points per set.
    index : torch.Tensor
        int64 sample numbers, ``(m,)`` shared by all sets or ``(sets, m)``.
    pattern : torch.Tensor
        int64 32-bit pattern words, shape ``(sets,)``.
    jitter : torch.Tensor
        Uniforms ``(sets, m, 2)``, possibly a strided view: the position inside each
        sub-cell (overwritten in place).
    aspect : float, default 1.0
        Width / height of the grid of cells (:func:`~stratbench.samplers.multi_jittered.
        kensler_grid`).

    Returns
    -------
    torch.Tensor
        ``jitter``, now ``(sets, m, 2)`` points in its dtype.

    References
    ----------
    .. [1] A. Kensler, "Correlated multi-jittered sampling", Pixar Technical Memo 13-01, 2013.
    """
    m, q = kensler_grid(n, aspect)
    p = pattern.view(-1, 1)
    device = jitter.device
    to_x, to_y = KENSLER_CMJ_MULTIPLIERS
    sx = kensler_permute(torch.arange(m, device=device).view(1, -1), m, (p * to_x) & MASK32)
    sy = kensler_permute(torch.arange(q, device=device).view(1, -1), q, (p * to_y) & MASK32)
    # rows and columns before broadcasting (one shared index costs m, not sets * m), tables
    # and offsets in the points' dtype (adding int64 to a float view converts on every add);
    # each offset is a product then a sum, two roundings on every device (an add with a
    # scale factor may fuse them into one where the CPU has FMA)
    row = torch.div(index, m, rounding_mode="floor")
    column = index - row * m
    shape = (len(p), index.shape[-1])
    dtype = jitter.dtype
    sx, sy = sx.to(dtype), sy.to(dtype)
    scale = 1.0 / (m * q)
    jitter[..., 0].add_(sy.gather(1, row.expand(shape))).mul_(scale)
    jitter[..., 0].add_(column.to(dtype).mul_(1.0 / m).expand(shape))
    jitter[..., 1].add_(sx.gather(1, column.expand(shape))).mul_(scale)
    jitter[..., 1].add_(row.to(dtype).mul_(1.0 / q).expand(shape))
    return jitter


#: key words per block of axes (see :meth:`CorrelatedMultiJittered.key_words`)
WORDS_PER_BLOCK = 3


class CorrelatedMultiJittered(HashedPermutationCounts, Sampler):
    """Correlated multi-jittered sampling: one shared row and column permutation; any n.

    Kensler's layout [1]_. Every trial and every dimension pair has its own 32-bit pattern word
    (the set's key words, never the trial index), which selects Kensler's hashed permutations,
    so randomisations are independent; the jitter inside each sub-cell comes from the chunk's
    stream. Every point is a function of its index and the key words (Kensler's construction is
    index-wise), so sets of any n stream in chunks. For dim > 2 the layout is applied to
    dimension pairs, each pair after the first shuffled by an independent permutation (the role
    of Kensler's ``permute(s, N, p * 0x51633e2d)``), with a 1D Latin set for an odd last
    dimension. For n = m * q (m = floor(sqrt(n * aspect))) every cell and every Latin row holds
    one point; other n use Kensler's grid of m * q > n cells and take, per set and pair, the n
    cells a hashed permutation of all of them puts first (no cell or Latin row holds two points,
    and every cell is as likely to be sampled); that choice adds a variance of about (m q - n)
    Var f / n^2.

    Parameters
    ----------
    aspect : float, default 1.0
        Width / height of the grid of cells (1: square cells), in [1e-6, 1e6].

    Raises
    ------
    StratbenchValueError
        If ``aspect`` lies outside [1e-6, 1e6] or is not finite.

    Notes
    -----
    The shared permutations cost the smooth 2D rate: -1.5, not multi-jittered's -2 (see
    :func:`correlated_rate`). Latin rows give 1D jittered sampling's rate for additive f;
    pairs of axes are joined at random, so non-additive f in dim > 2 see -1.

    References
    ----------
    .. [1] A. Kensler, "Correlated multi-jittered sampling", Pixar Technical Memo 13-01, 2013.
    """

    sorts = False
    index_wise = True
    rate_source = ("Kensler 2013's layout, with the smooth 2D rate -1.5, not -2 (its shared "
                   "permutations; see correlated_rate); 1D jittered's rate for additive f, -1 "
                   "for non-additive f in dim > 2")

    def expected_slope(self, smoothness, dim, additive=False):
        return rates.latin(smoothness, dim, additive,
                           lambda s, d: rates.blocks(s, d, False, 2, correlated_rate))

    def __init__(self, aspect: float = 1.0):
        self.aspect = real(aspect, "aspect", "correlated_multi_jittered", low=1e-6, high=1e6)

    def permuted_length(self, n):
        """n, or the cells of Kensler's grid where it has more."""
        return math.prod(kensler_grid(n, self.aspect))

    def strata(self, n, dim):
        m, q = kensler_grid(n, self.aspect)
        full = m * q == n
        return [s for dims in dimension_blocks(dim) if full or len(dims) == 1
                for s in pair_strata(dims, n, m, q)]

    def key_words(self, n, dim):
        """Per block of axes: the pattern, the shuffle of its cells (a 1D set's rotation) and
        that shuffle's rotation, drawn independently (an image of Kensler's own rotation,
        ``pattern mod n``, is not uniform)."""
        return WORDS_PER_BLOCK * len(dimension_blocks(dim))

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        jitter = uniform_range(generators, stop - start, dim, dtype)
        if compiled.enabled(jitter, keys):
            return compiled.grid_range("cmj", jitter, start, n, *kensler_grid(n, self.aspect), keys)
        index = point_index(start, stop, jitter.device)
        cells = math.prod(kensler_grid(n, self.aspect))
        full = cells == n
        for block, dims in enumerate(dimension_blocks(dim)):
            pattern, shuffle, turn = (keys[:, WORDS_PER_BLOCK * block + k].view(-1, 1)
                                      for k in range(WORDS_PER_BLOCK))
            lo = dims[0]
            if len(dims) == 1:  # a 1D Latin set: (pi(i) + u) / n
                rows = kensler_permute(index.view(1, -1), n, pattern, rotation=shuffle)
                jitter[:, :, lo].add_(rows).div_(n)
                continue
            # Kensler's permute(s, N, p * 0x51633e2d) decorrelates the pairs; where the grid has
            # more cells than points, each set and pair takes the cells the first n indices
            # of a hashed permutation of all m * q name (a fixed choice would leave cells that
            # no set ever samples, and bias the estimate)
            if full and block == 0:
                where = index
            else:
                where = kensler_permute(index.view(1, -1), n if full else cells, shuffle,
                                        rotation=turn)
            cmj_points(n, where, pattern.view(-1), jitter[:, :, lo:lo + 2], self.aspect)  # in place
        return jitter

    def _form_into(self, n, dim, start, stop, keys, generators, out):
        """The jitter drawn into ``out`` and moved into its cells there
        (:func:`~stratbench.samplers.in_place.grid_into`); a subclass that forms its points
        its own way is formed that way and copied in."""
        if not compiled.enabled(keys) or type(self)._sample_range is not CorrelatedMultiJittered._sample_range:
            return False
        return in_place.grid_into("cmj", start, n, *kensler_grid(n, self.aspect), keys, generators,
                                  self.strata(n, dim), out, self.name)
