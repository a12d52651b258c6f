"""Shared construction: k uniform points in each cell of a product grid."""

from __future__ import annotations

import functools

import torch


@functools.lru_cache(maxsize=64)
def cell_corners(counts: tuple[int, ...]) -> torch.Tensor:
    """Lower corners of every cell of the grid ``counts``, in cell units: shape (cells, dim)."""
    axes = [torch.arange(c, dtype=torch.float64) for c in counts]
    return torch.cartesian_prod(*axes).reshape(-1, len(counts))


def jitter_cells(
    counts: tuple[int, ...], per_cell: int, trials: int, generator: torch.Generator
) -> torch.Tensor:
    """``per_cell`` uniform points in each cell of the grid with ``counts[i]`` cells along axis i.

    Returns
    -------
    torch.Tensor
        Shape ``(trials, per_cell * prod(counts), len(counts))``, cell-major order, float64.
    """
    corners = cell_corners(tuple(counts))
    n = corners.shape[0] * per_cell
    scale = torch.tensor(counts, dtype=torch.float64)
    offsets = torch.rand(trials, n, len(counts), generator=generator, dtype=torch.float64)
    if per_cell > 1:
        corners = corners.repeat_interleave(per_cell, dim=0)
    return offsets.add_(corners).div_(scale)
