"""Shared construction: per-stream uniforms, and k uniform points in each cell of a grid
(whole sets, or points ``[start, stop)`` of a set for index-wise layouts).

Cell corners are computed from the point indices of each chunk, never tabulated for the whole
set, so a grid of any size costs memory in proportion to one chunk only.
"""

from __future__ import annotations

import torch


def uniform_streams(generators: list[torch.Generator], *shape: int) -> torch.Tensor:
    """Float64 uniforms, one block per generator.

    Parameters
    ----------
    generators : list of torch.Generator
        CPU generators, one per set.
    *shape : int
        Shape of each set's block.

    Returns
    -------
    torch.Tensor
        float64 ``(len(generators), *shape)`` in [0, 1), block k from ``generators[k]``.
    """
    out = torch.empty(len(generators), *shape, dtype=torch.float64)
    for row, generator in zip(out, generators):
        torch.rand(shape, generator=generator, dtype=torch.float64, out=row)
    return out


def uniform_range(generators: list[torch.Generator], rows: int, cols: int,
                  dtype: torch.dtype = torch.float64, out: torch.Tensor | None = None
                  ) -> torch.Tensor:
    """Uniforms in ``dtype``, drawn natively (float32 from float32 draws), one set per generator.

    Parameters
    ----------
    generators : list of torch.Generator
        One per set, all on the same device.
    rows : int
        Points per set.
    cols : int
        Coordinates per point.
    dtype : torch.dtype, default torch.float64
        float64 or float32.
    out : torch.Tensor, optional
        A contiguous ``(len(generators), rows, cols)`` tensor of ``dtype`` to draw into.

    Returns
    -------
    torch.Tensor
        ``(len(generators), rows, cols)`` in [0, 1) on the generators' device, set k from
        ``generators[k]`` (``out`` itself when given).
    """
    device = generators[0].device
    if out is None:
        out = torch.empty(len(generators), rows, cols, dtype=dtype, device=device)
    for row, generator in zip(out, generators):
        torch.rand((rows, cols), generator=generator, dtype=dtype, device=device, out=row)
    return out


def _floor_div(value: torch.Tensor, divisor: int) -> torch.Tensor:
    """``floor(value / divisor)`` for float64 tensors of exact integers below 2^52: the quotient
    of ``value + 0.5`` is at least ``0.5 / divisor`` from an integer, far more than its rounding
    error, so the floor is exact (and cheaper than integer division)."""
    return torch.floor((value + 0.5) * (1.0 / divisor))


def cell_lower(cell: torch.Tensor, counts: tuple[int, ...], dtype: torch.dtype) -> torch.Tensor:
    """Lower corners of numbered cells of a grid.

    Parameters
    ----------
    cell : torch.Tensor
        Cell numbers, integers in an int64 or float64 tensor of any shape (below 2^52); the
        first axis varies slowest.
    counts : tuple of int
        Cells per axis.
    dtype : torch.dtype
        The dtype of the corners.

    Returns
    -------
    torch.Tensor
        ``(*cell.shape, len(counts))``: each cell's lower corner, coordinate i its index on
        axis i divided by ``counts[i]``.
    """
    lower = torch.empty(*cell.shape, len(counts), dtype=dtype, device=cell.device)
    rest = cell.to(torch.float64)
    for axis in range(len(counts) - 1, -1, -1):
        if axis:
            above = _floor_div(rest, counts[axis])
            digit = rest - above * counts[axis]
            rest = above
        else:
            digit = rest
        lower[..., axis].copy_(digit).mul_(1.0 / counts[axis])
    return lower


def jitter_range(counts: tuple[int, ...], per_cell: int, index: torch.Tensor,
                 offsets: torch.Tensor) -> torch.Tensor:
    """Points of a jittered grid, formed from their indices.

    Point ``index`` lies in cell ``index // per_cell`` at the relative position ``offsets``.

    Parameters
    ----------
    counts : tuple of int
        Cells per axis (``counts[i]`` on axis i).
    per_cell : int
        Points in each cell.
    index : torch.Tensor
        Point indices, ``(m,)`` shared by all sets or ``(sets, m)``.
    offsets : torch.Tensor
        ``(sets, m, len(counts))`` uniforms in [0, 1): each point's position inside its
        cell; overwritten with the result.

    Returns
    -------
    torch.Tensor
        ``offsets``, now holding the points, ``(sets, m, len(counts))``.
    """
    index = index.to(torch.float64)
    cell = _floor_div(index, per_cell) if per_cell > 1 else index
    lower = cell_lower(cell, counts, offsets.dtype)
    scale = 1.0 / torch.tensor(counts, dtype=offsets.dtype, device=offsets.device)
    return torch.addcmul(lower, offsets, scale, out=offsets)


def point_index(start: int, stop: int, device) -> torch.Tensor:
    """The indices of a chunk's points.

    Parameters
    ----------
    start, stop : int
        The range of indices.
    device : str or torch.device
        Where the tensor lives.

    Returns
    -------
    torch.Tensor
        int64 ``[start, stop)``.
    """
    return torch.arange(start, stop, dtype=torch.int64, device=device)
