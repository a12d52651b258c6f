"""Composing low-dimensional layouts into higher dimensions: blocks with shuffled order."""

from __future__ import annotations

from collections.abc import Callable

import torch

from .permutations import permutation_streams

#: ``make_block(n, width, generators)`` -> float64 ``(len(generators), n, width)``
Block = Callable[[int, int, list], torch.Tensor]


def dimension_blocks(dim: int, block: int = 2) -> list[tuple[int, ...]]:
    """Split ``range(dim)`` into consecutive blocks of ``block`` dims (the last may be shorter)."""
    return [tuple(range(s, min(s + block, dim))) for s in range(0, dim, block)]


def compose_blocks(n: int, dim: int, generators: list, make_block: Block, block: int = 2) -> torch.Tensor:
    """Fill ``(len(generators), n, dim)`` block by block from ``make_block``. Every block after
    the first has its sample order shuffled by an independent permutation per set, which
    decorrelates the blocks (pbrt-v4's padding).
    """
    out = torch.empty(len(generators), n, dim, dtype=torch.float64)
    for index, dims in enumerate(dimension_blocks(dim, block)):
        points = make_block(n, len(dims), generators)
        if index > 0:
            order = permutation_streams(generators, 1, n)[:, 0]
            points = torch.gather(points, 1, order.unsqueeze(-1).expand(-1, -1, len(dims)))
        out[:, :, dims[0] : dims[-1] + 1] = points
    return out
