"""Shared construction: per-stream uniforms, and k uniform points in each cell of a grid."""

from __future__ import annotations

import functools

import torch


def uniform_streams(generators: list[torch.Generator], *shape: int) -> torch.Tensor:
    """float64 uniforms of shape ``(len(generators), *shape)``, row k from ``generators[k]``."""
    out = torch.empty(len(generators), *shape, dtype=torch.float64)
    for row, generator in zip(out, generators):
        torch.rand(shape, generator=generator, dtype=torch.float64, out=row)
    return out


@functools.lru_cache(maxsize=64)
def cell_corners(counts: tuple[int, ...], per_cell: int = 1) -> torch.Tensor:
    """Lower corners of the grid ``counts`` in cell units, each repeated ``per_cell`` times:
    shape ``(per_cell * cells, dim)``, cell-major order.
    """
    axes = [torch.arange(c, dtype=torch.float64) for c in counts]
    corners = torch.cartesian_prod(*axes).reshape(-1, len(counts))
    return corners.repeat_interleave(per_cell, dim=0) if per_cell > 1 else corners


@functools.lru_cache(maxsize=64)
def _scaled_corners(counts: tuple[int, ...], per_cell: int) -> tuple[torch.Tensor, torch.Tensor]:
    scale = 1.0 / torch.tensor(counts, dtype=torch.float64)
    return cell_corners(counts, per_cell) * scale, scale


def jitter_cells(counts: tuple[int, ...], per_cell: int, generators: list[torch.Generator]) -> torch.Tensor:
    """``per_cell`` uniform points in each cell of the grid with ``counts[i]`` cells on axis i,
    one set per generator: float64 ``(len(generators), per_cell * prod(counts), len(counts))``.
    """
    lower, scale = _scaled_corners(tuple(counts), per_cell)
    offsets = uniform_streams(generators, lower.shape[0], len(counts))
    return torch.addcmul(lower, offsets, scale, out=offsets)  # corner + offset / count, one pass


def latin_rows(n: int, generators: list[torch.Generator]) -> torch.Tensor:
    """A 1D Latin (jittered) set of n points per generator: float64 ``(len(generators), n, 1)``."""
    from .permutations import permutation_streams

    rows = permutation_streams(generators, 1, n)[:, 0].unsqueeze(-1)
    return uniform_streams(generators, n, 1).add_(rows).div_(n)
