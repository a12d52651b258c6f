"""Composing 2D layouts into higher dimensions: dimension pairs with shuffled sample order."""

from __future__ import annotations

from collections.abc import Callable

import torch

from .permutations import random_permutations

Block = Callable[[int, int, int, torch.Generator], torch.Tensor]


def dimension_blocks(dim: int, block: int = 2) -> list[tuple[int, ...]]:
    """Split ``range(dim)`` into consecutive blocks of ``block`` dims (the last may be shorter)."""
    return [tuple(range(s, min(s + block, dim))) for s in range(0, dim, block)]


def compose_blocks(
    n: int, dim: int, trials: int, generator: torch.Generator, make_block: Block, block: int = 2
) -> torch.Tensor:
    """Fill ``(trials, n, dim)`` block by block; ``make_block(n, width, trials, generator)``
    gives one block's points. Every block after the first has its sample order shuffled
    independently per trial, so that blocks are decorrelated (pbrt-v4's padding).
    """
    out = torch.empty(trials, n, dim, dtype=torch.float64)
    for index, dims in enumerate(dimension_blocks(dim, block)):
        points = make_block(n, len(dims), trials, generator)
        if index > 0:
            order = random_permutations(trials, n, generator)
            points = torch.gather(points, 1, order.unsqueeze(-1).expand(-1, -1, len(dims)))
        out[:, :, dims[0] : dims[-1] + 1] = points
    return out
