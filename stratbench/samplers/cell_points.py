"""Shared construction: per-stream uniforms, and k uniform points in each cell of a grid
(whole sets, or points ``[start, stop)`` of a set for index-wise layouts).

Cell corners are computed from the point indices of each chunk, never tabulated for the whole
set, so a grid of any size costs memory in proportion to one chunk only.

How :func:`uniform_range` draws is set by the caller of a layout, not by the layout:
:meth:`Sampler.sample_chunk <stratbench.samplers.base.Sampler.sample_chunk>` forms float32 sets
that declare strata in float64 from float32 uniforms (:func:`drawing`), and a chunk asked for
in a buffer draws its uniforms straight into that buffer, so a layout that forms its points in
place of its uniforms writes no other memory the size of the chunk.
"""

from __future__ import annotations

import math
import threading
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

import torch


@dataclass
class _Drawing:
    """How :func:`uniform_range` draws inside :func:`drawing`."""

    native: torch.dtype | None
    into: torch.Tensor | None
    holds_scratch: bool = False


_DRAWING: ContextVar[_Drawing | None] = ContextVar("stratbench_uniform_drawing", default=None)
#: float64 scratch for float32 uniforms widened in a buffer's place, one per thread, kept
#: up to this many coordinates
SCRATCH_COORDINATES = 2**23
_SCRATCH = threading.local()


@contextmanager
def drawing(native: torch.dtype | None, into: torch.Tensor | None = None):
    """Within the block, :func:`uniform_range` draws ``native`` uniforms, into ``into``.

    A float64 block asked for while ``native`` is float32 is drawn in float32 and widened
    (exactly) to float64: the set is formed in float64 and rounded once into float32, its
    uniforms as a float32 set draws them (so ``with drawing(torch.float32):`` around a
    float64 call gives the float64 set that a float32 set is rounded from). The first block
    whose shape is ``into``'s is drawn into ``into`` (float32 ones are then widened into a
    scratch tensor this thread reuses: valid until the next such block on the thread); a
    later block is drawn into memory of its own.

    Parameters
    ----------
    native : torch.dtype or None
        float64 or float32: the dtype the uniforms are drawn in; None keeps the enclosing
        block's (none: the dtype each call asks for).
    into : torch.Tensor, optional
        A contiguous buffer of dtype ``native`` to draw the set's uniforms into.

    Yields
    ------
    None
    """
    outer = _DRAWING.get()
    if native is None and outer is not None:
        native = outer.native
    state = _Drawing(native, into)
    token = _DRAWING.set(state)
    try:
        yield
    finally:
        _DRAWING.reset(token)
        if state.holds_scratch:
            _SCRATCH.busy = False


def widening(dtype: torch.dtype) -> bool:
    """Whether a ``dtype`` block is drawn in float32 and widened here (a float64 block inside
    ``drawing(torch.float32)``).

    Parameters
    ----------
    dtype : torch.dtype
        The dtype a call asks for.

    Returns
    -------
    bool
        True for float64 inside an enclosing ``drawing(torch.float32)``.
    """
    draws = _DRAWING.get()
    return dtype == torch.float64 and draws is not None and draws.native == torch.float32


def _scratch(shape: tuple[int, ...], draws: _Drawing) -> torch.Tensor:
    """A float64 tensor of ``shape`` (contents undefined): this thread's reused scratch, held
    by ``draws`` until its block ends, or new memory where the scratch is held already (a
    set formed inside another's forming) or ``shape`` is larger than it is kept."""
    size = math.prod(shape)
    if size > SCRATCH_COORDINATES or getattr(_SCRATCH, "busy", False):
        return torch.empty(shape, dtype=torch.float64)
    _SCRATCH.busy = draws.holds_scratch = True
    held = getattr(_SCRATCH, "tensor", None)
    if held is None or held.numel() < size:
        held = _SCRATCH.tensor = torch.empty(size, dtype=torch.float64)
    return held[:size].view(shape)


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
        ``generators[k]`` (``out`` itself when given); inside :func:`drawing`, drawn as it
        says.
    """
    device = generators[0].device
    shape = (len(generators), rows, cols)
    draws, native, buffered = _DRAWING.get(), dtype, False
    if out is None and draws is not None:
        if dtype == torch.float64 and draws.native is not None:
            native = draws.native
        into = draws.into
        if into is not None and into.dtype == native and tuple(into.shape) == shape \
                and into.device == device:
            out, draws.into, buffered = into, None, True
    if out is None:
        out = torch.empty(shape, dtype=native, device=device)
    for row, generator in zip(out, generators):
        torch.rand((rows, cols), generator=generator, dtype=native, device=device, out=row)
    if native == dtype:
        return out
    if buffered and device.type == "cpu":
        return _scratch(shape, draws).copy_(out)
    return out.to(dtype)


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


def points_cell_lower(counts: tuple[int, ...], per_cell: int, index: torch.Tensor,
                      dtype: torch.dtype) -> torch.Tensor:
    """Lower corners of the cells that numbered points of a jittered grid lie in.

    Parameters
    ----------
    counts : tuple of int
        Cells per axis.
    per_cell : int
        Points in each cell: point i lies in cell ``i // per_cell``.
    index : torch.Tensor
        Point indices, integers of any shape (below 2^52).
    dtype : torch.dtype
        The dtype of the corners.

    Returns
    -------
    torch.Tensor
        ``(*index.shape, len(counts))``: :func:`cell_lower` of each point's cell.
    """
    index = index.to(torch.float64)
    cell = _floor_div(index, per_cell) if per_cell > 1 else index
    return cell_lower(cell, counts, dtype)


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
    lower = points_cell_lower(counts, per_cell, index, offsets.dtype)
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
