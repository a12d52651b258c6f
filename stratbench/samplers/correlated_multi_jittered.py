"""Correlated multi-jittered sampling (Kensler 2013), hash-based, for any n."""

from __future__ import annotations

import math

import torch

from .base import Sampler
from .multi_jittered import pair_strata
from .pairs import dimension_blocks
from .permutations import MASK32, kensler_permute, kensler_randfloat, random_words


def kensler_grid(n: int, aspect: float = 1.0) -> tuple[int, int]:
    """Kensler's grid for n points: m = floor(sqrt(n * aspect)) columns, ceil(n / m) rows."""
    m = max(1, int(math.sqrt(n * aspect)))
    return m, (n + m - 1) // m


def cmj_points(n: int, pattern: torch.Tensor, aspect: float = 1.0) -> torch.Tensor:
    """Kensler's ``cmj(s, N, p)`` for s = 0..n-1 and one pattern per row of ``pattern``.

    Parameters
    ----------
    n : int
        Points per set.
    pattern : torch.Tensor
        int64 32-bit pattern words, shape ``(sets,)``; each selects one randomisation.

    Returns
    -------
    torch.Tensor
        float64 ``(sets, n, 2)``.
    """
    m, q = kensler_grid(n, aspect)
    p = pattern.view(-1, 1)
    s = kensler_permute(torch.arange(n, dtype=torch.int64).view(1, -1), n, (p * 0x51633E2D) & MASK32)
    sx = kensler_permute(s % m, m, (p * 0xA511E9B3) & MASK32)
    sy = kensler_permute(s // m, q, (p * 0x63D83595) & MASK32)
    jx = kensler_randfloat(s, (p * 0xA399D265) & MASK32)
    jy = kensler_randfloat(s, (p * 0x711AD6A5) & MASK32)
    x = ((s % m) + (sy + jx) / q) / m
    y = ((s // m) + (sx + jy) / m) / q
    return torch.stack([x, y], dim=-1)


def latin_points(n: int, pattern: torch.Tensor) -> torch.Tensor:
    """A 1D Latin (jittered) set from Kensler's permutation: float64 ``(sets, n, 1)``."""
    p = pattern.view(-1, 1)
    s = torch.arange(n, dtype=torch.int64).view(1, -1)
    rows = kensler_permute(s, n, (p * 0x68BC21EB) & MASK32)
    jitter = kensler_randfloat(s, (p * 0x02E5BE93) & MASK32)
    return ((rows + jitter) / n).unsqueeze(-1)


class CorrelatedMultiJittered(Sampler):
    """Correlated multi-jittered (Kensler 2013): one shared row and column permutation; any n.

    Every trial and every dimension pair draws its own 32-bit pattern word from the generator,
    so randomisations are independent; within a pair, Kensler's final permutation of the
    sample index (``p * 0x51633e2d``) shuffles the order, which also decorrelates pairs. For
    n = m * q (m = floor(sqrt(n * aspect))) the set fills every cell and every Latin row; other
    n leave the last row partly filled (Kensler's construction for arbitrary N).

    Parameters
    ----------
    aspect : float
        Width / height of the grid of cells (1: square cells).
    """

    def __init__(self, aspect: float = 1.0):
        aspect = float(aspect)
        if not (math.isfinite(aspect) and aspect > 0):
            raise ValueError(f"aspect must be a positive finite number, got {aspect}")
        self.aspect = aspect

    def strata(self, n, dim):
        m, q = kensler_grid(n, self.aspect)
        if m * q != n:
            return [s for dims in dimension_blocks(dim) if len(dims) == 1 for s in pair_strata(dims, n, m, q)]
        return [s for dims in dimension_blocks(dim) for s in pair_strata(dims, n, m, q)]

    def _sample(self, n, dim, trials, generator):
        blocks = dimension_blocks(dim)
        patterns = random_words((len(blocks), trials), generator)
        parts = [
            cmj_points(n, patterns[b], self.aspect) if len(dims) == 2 else latin_points(n, patterns[b])
            for b, dims in enumerate(blocks)
        ]
        return torch.cat(parts, dim=-1)
