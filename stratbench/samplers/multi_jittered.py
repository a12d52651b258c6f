"""Multi-jittered sampling (Chiu, Shirley and Wang 1994): 2D jitter and Latin rows at once."""

from __future__ import annotations

import math

import torch

from . import compiled, in_place, rates
from .base import Sampler, Stratification
from .cell_points import point_index, uniform_range
from .pairs import dimension_blocks
from .permutations import HashedPermutationCounts, indexed_pattern, kensler_permute, rotated_permute


#: the most elongated exact grid (rows / columns) a multi-jittered set uses; an n whose most
#: nearly square factorisation is longer (a prime, 2 x 2239) takes Kensler's near-square grid
#: instead (n = 3 has no grid but 1 x 3)
MAX_ASPECT = 2
#: key words of a pair of axes: patterns of the column and row permutations, their two
#: rotations, and the pattern and rotation of the order in which the pair takes its cells
PAIR_WORDS = 6


def kensler_grid(n: int, aspect: float = 1.0) -> tuple[int, int]:
    """Kensler's near-square grid for n points [1]_.

    Parameters
    ----------
    n : int
        Points per set, >= 1.
    aspect : float, default 1.0
        Width / height of the cells' grid.

    Returns
    -------
    tuple of (int, int)
        m = floor(sqrt(n * aspect)) columns (at least 1) and ceil(n / m) rows.

    References
    ----------
    .. [1] A. Kensler, "Correlated multi-jittered sampling", Pixar Technical Memo 13-01, 2013.
    """
    m = max(1, int(math.sqrt(n * aspect)))
    return m, (n + m - 1) // m


def grid_shape(n: int) -> tuple[int, int]:
    """Columns m and rows q of a multi-jittered set of n points.

    The most nearly square factorisation m * q = n (m the largest divisor not above sqrt(n))
    while q <= MAX_ASPECT * m; otherwise Kensler's near-square grid [1]_ with m * q > n, of
    which each set keeps n cells chosen at random. Exact grids of slivers (2 x 2239 for
    n = 4478) stratify one axis finely and the other hardly at all.

    Parameters
    ----------
    n : int
        Points per set, >= 1.

    Returns
    -------
    tuple of (int, int)
        ``(m, q)``: columns and rows, m * q >= n.

    References
    ----------
    .. [1] A. Kensler, "Correlated multi-jittered sampling", Pixar Technical Memo 13-01, 2013.
    """
    m = math.isqrt(n)
    while n % m:
        m -= 1
    if n // m <= MAX_ASPECT * m:
        return m, n // m
    return kensler_grid(n)


def pair_strata(dims: tuple[int, ...], n: int, columns: int, rows: int) -> list[Stratification]:
    """What a multi-jittered block of axes promises: its 2D cells and its Latin rows.

    Parameters
    ----------
    dims : tuple of int
        The block's axes: two, or one for an odd last axis.
    n : int
        Points per set.
    columns, rows : int
        The block's grid of cells (columns * rows = n).

    Returns
    -------
    list of Stratification
        The grid of ``columns x rows`` cells and n rows along each axis of a pair; n rows
        for a single axis.
    """
    if len(dims) == 1:
        return [Stratification(dims, (n,), 1)]
    return [
        Stratification(dims, (columns, rows), 1),
        Stratification(dims[:1], (n,), 1),
        Stratification(dims[1:], (n,), 1),
    ]


class MultiJittered(HashedPermutationCounts, Sampler):
    """Multi-jittered sampling: an m x q grid of jittered cells with Latin rows; any n.

    The layout of [1]_; the grid is the most nearly square factorisation m * q = n where that is
    at most :data:`MAX_ASPECT` times longer than wide; other n (primes, 2 x 2239) take Kensler's
    near-square grid with m * q > n, of which each set keeps n cells chosen at random (unbiased;
    no cell or Latin row holds two points, and no 2D strata are declared). The choice adds a
    variance of about (m q - n) Var f / n^2, as many independent points' worth of noise as cells
    are dropped.

    Index-wise: point k lies in cell (column i, row j) of the grid, k = j * m + i, at
    ``x = (i + (x_sub + u) / q) / m`` and ``y = (j + (y_sub + v) / m) / q``. Column i's
    sub-rows ``x_sub`` over its q rows are its own hashed permutation of range(q), and row j's
    sub-columns ``y_sub`` over its m columns its own of range(m): Kensler's permute
    (:func:`~stratbench.samplers.permutations.kensler_permute`) with a pattern per column
    (per row) hashed from one key word (:func:`~stratbench.samplers.permutations.indexed_pattern`),
    each rotated by a second key word. These independent shuffles per column and row are what
    separate multi-jittered from correlated multi-jittered, which shares one. Each sub-stratum
    index, and so each point, is uniform in its cell, whatever the hash; sets of any n stream
    in chunks. For dim > 2 the layout is applied to dimension pairs (0, 1), (2, 3), ..., with
    a 1D Latin set for an odd last dimension; every pair after the first takes its points in
    the order of a rotated hashed permutation of range(n) (where the grid has more cells than
    points, every pair takes the cells the first n entries of one of range(m q) name).

    Notes
    -----
    Each pair of axes holds 2D jittered cells and Latin rows: the Latin rows give 1D
    jittered sampling's rate for additive f, the cells the 2D rate in dim 2, and the random
    pairing of pairs plain Monte Carlo's -1 for non-additive f in dim > 2. Kensler's
    permutations and near-square grid are those of [2]_.

    References
    ----------
    .. [1] K. Chiu, P. Shirley and C. Wang, "Multi-jittered sampling", Graphics Gems IV, 1994.
    .. [2] A. Kensler, "Correlated multi-jittered sampling", Pixar Technical Memo 13-01, 2013.
    """

    sorts = False
    index_wise = True
    rate_source = ("Chiu, Shirley and Wang 1994: 2D jittered cells and Latin rows in each pair "
                   "of axes: 1D jittered's rate for additive f, the 2D rate in dim 2, -1 for "
                   "non-additive f in dim > 2 (pairs joined at random)")

    def expected_slope(self, smoothness, dim, additive=False):
        return rates.latin(smoothness, dim, additive,
                           lambda s, d: rates.blocks(s, d, False, 2))

    def permuted_length(self, n):
        """n, or the cells of Kensler's grid where it has more."""
        return math.prod(grid_shape(n))

    def strata(self, n, dim):
        m, q = grid_shape(n)
        full = m * q == n
        return [s for dims in dimension_blocks(dim) if full or len(dims) == 1
                for s in pair_strata(dims, n, m, q)]

    def key_words(self, n, dim):
        """Six per pair of axes (column and row patterns, their rotations, the cell order's
        pattern and rotation), two for an odd last axis."""
        return PAIR_WORDS * (dim // 2) + 2 * (dim % 2)

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        jitter = uniform_range(generators, stop - start, dim, dtype)
        m, q = grid_shape(n)
        if compiled.enabled(jitter, keys):
            return compiled.grid_range("mj", jitter, start, n, m, q, keys)
        index = point_index(start, stop, jitter.device).view(1, -1)
        cells = m * q
        for block, dims in enumerate(dimension_blocks(dim)):
            words = keys[:, PAIR_WORDS * block:PAIR_WORDS * (block + 1)].view(len(keys), -1, 1, 2)
            lo = dims[0]
            if len(dims) == 1:  # a 1D Latin set: (pi(i) + u) / n
                jitter[:, :, lo].add_(rotated_permute(index, n, words[:, 0]).to(dtype)).div_(n)
                continue
            cell = index
            if block or cells != n:
                cell = rotated_permute(index, n if cells == n else cells, words[:, 2])
            row = torch.div(cell, m, rounding_mode="floor")
            column = cell - row * m
            x_sub = kensler_permute(row, q, indexed_pattern(words[:, 0, :, 0], column),
                                    rotation=words[:, 1, :, 0])
            y_sub = kensler_permute(column, m, indexed_pattern(words[:, 0, :, 1], row),
                                    rotation=words[:, 1, :, 1])
            x, y = jitter[:, :, lo], jitter[:, :, lo + 1]
            x.add_(x_sub).div_(q).add_(column).div_(m)
            y.add_(y_sub).div_(m).add_(row).div_(q)
        return jitter

    def _form_into(self, n, dim, start, stop, keys, generators, out):
        """The jitter drawn into ``out`` and moved into its cells there
        (:func:`~stratbench.samplers.in_place.grid_into`); a subclass that forms its points
        its own way is formed that way and copied in."""
        if not compiled.enabled(keys) or type(self)._sample_range is not MultiJittered._sample_range:
            return False
        return in_place.grid_into("mj", start, n, *grid_shape(n), keys, generators,
                                  self.strata(n, dim), out, self.name)
