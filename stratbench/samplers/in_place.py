"""Compiled loops that form finished points straight into an output buffer.

:meth:`Sampler.sample_chunk(..., out=buffer) <stratbench.samplers.base.Sampler.sample_chunk>`
writes a chunk into memory the caller reuses, with no temporary the size of the chunk. A
layout serves it through its own ``_form_into``; those of the digital nets (Sobol' without a
scramble, with a digital shift or with the linear matrix scramble) and of the shifted sets
(lattice rules, Kronecker sequences) run the loops here, which compute, bit for bit, what
their torch operations and :meth:`~stratbench.samplers.base.Sampler._finish` compute: the
same float64 operations in the same order, then, for float32, the rounding of
:func:`~stratbench.samplers.strata.round_into_strata` (nearest float32, one step back
towards the float64 value where that left one of the coordinate's declared cells) and the
open-cube nudge of exact 0 or 1 (:func:`~stratbench.core.numerics.open_unit_interval`). The
tests compare both paths on every layout served.

:func:`over_sets` cuts a batch of sets into contiguous slices, one per torch thread: the loops
release the GIL, so the slices run side by side (inside the engine's worker threads, which
run with one torch thread each, a call stays on its own thread).
"""

from __future__ import annotations

import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import torch

from .compiled import AVAILABLE, _inlined, _loop, _lowest_set_bit, _uint64, enabled
from .strata import Stratification, axis_counts

#: below this many coordinates a call stays on the calling thread (a slice's hand-off costs
#: tens of microseconds)
SPLIT_COORDINATES = 2**16

_POOL: list[ThreadPoolExecutor] = []
_POOL_LOCK = threading.Lock()


def served(out: torch.Tensor) -> bool:
    """Whether the loops here can write into ``out``.

    Parameters
    ----------
    out : torch.Tensor
        The caller's buffer.

    Returns
    -------
    bool
        True when the compiled loops serve CPU tensors (:func:`compiled.enabled
        <stratbench.samplers.compiled.enabled>`) and ``out`` is a contiguous CPU float64 or
        float32 tensor.
    """
    return (AVAILABLE and enabled(out) and out.is_contiguous()
            and out.dtype in (torch.float64, torch.float32))


def _pool() -> ThreadPoolExecutor:
    with _POOL_LOCK:
        if not _POOL:
            _POOL.append(ThreadPoolExecutor(max_workers=max(1, (os.cpu_count() or 1) - 1),
                                            thread_name_prefix="stratbench-in-place"))
        return _POOL[0]


def over_sets(run, sets: int, coordinates: int) -> None:
    """Call ``run(lo, hi)`` on contiguous slices of ``range(sets)``, one per torch thread.

    Parameters
    ----------
    run : callable
        ``run(lo, hi)`` forms sets ``lo .. hi - 1`` (a compiled loop that releases the GIL).
    sets : int
        Sets in the batch.
    coordinates : int
        Coordinates in the batch: below :data:`SPLIT_COORDINATES` (or on one torch thread)
        everything runs on the calling thread.
    """
    parts = min(torch.get_num_threads(), sets)
    if parts <= 1 or coordinates < SPLIT_COORDINATES:
        run(0, sets)
        return
    bounds = [sets * k // parts for k in range(parts + 1)]
    futures = [_pool().submit(run, lo, hi) for lo, hi in zip(bounds[1:-1], bounds[2:])]
    run(bounds[0], bounds[1])
    for future in futures:
        future.result()


def cell_counts(strata: list[Stratification], dim: int, dtype: torch.dtype) -> np.ndarray | None:
    """Each axis's finest declared cell count, for the float32 rounding of the loops.

    Parameters
    ----------
    strata : list of Stratification
        The layout's declared partitions at ``(n, dim)``.
    dim : int
        Dimension of the cube.
    dtype : torch.dtype
        The output's dtype: float64 needs no rounding (all 0).

    Returns
    -------
    numpy.ndarray or None
        float64 ``(dim,)``: axis d's count (:func:`axis_counts`; 0: none), or None where an
        axis has several counts none of which refines the others (the loops take one).
    """
    per_axis = axis_counts(strata) if dtype == torch.float32 else {}
    if any(len(counts) > 1 for counts in per_axis.values()):
        return None
    table = np.zeros(dim, dtype=np.float64)
    for axis, (count,) in per_axis.items():
        table[axis] = count
    return table


#: the open cube's bounds in float64 and float32 (open_unit_interval's)
_TINY64, _HIGH64 = torch.finfo(torch.float64).tiny, 1.0 - torch.finfo(torch.float64).eps / 2
_TINY32 = np.float32(torch.finfo(torch.float32).tiny)
_HIGH32 = np.float32(1.0 - torch.finfo(torch.float32).eps / 2)
_ZERO32, _ONE32 = np.float32(0.0), np.float32(1.0)


@_inlined
def _finished64(v):  # pragma: no cover - compiled
    """A float64 coordinate in [0, 1] nudged into the open cube."""
    if v == 0.0:
        return _TINY64
    if v == 1.0:
        return _HIGH64
    return v


@_inlined
def _off_cell(r, v, c):  # pragma: no cover - compiled
    """Whether the float32 ``r`` left float64 ``v``'s cell of ``c`` cells (c = 0: none)."""
    if c == 0.0:
        return False
    k = math.floor(v * c)
    x = np.float64(r) * c
    return (x < k) | (x >= k + 1.0)


@_inlined
def _finished32(v, c):  # pragma: no cover - compiled
    """A float64 coordinate in [0, 1] as float32 in its cell of ``c`` cells (0: none), in
    the open cube; NaN where no float32 value lies in its cell (the caller raises)."""
    r = np.float32(v)
    if _off_cell(r, v, c):  # rare: rounding crossed a cell edge
        r = np.nextafter(r, _ZERO32 if np.float64(r) > v else _ONE32)
        if _off_cell(r, v, c):
            r = np.float32(np.nan)
    if r == _ZERO32 or r == _ONE32:  # rare
        r = _TINY32 if r == _ZERO32 else _HIGH32
    return r


@_loop
def _step_columns(start, count, m, out):  # pragma: no cover - compiled
    """``out[i]``: the Gray-code column point start + i steps by (its lowest set bit); point
    start steps by column m, the zero column the callers append."""
    if count:
        out[0] = m
    for i in range(1, count):
        out[i] = _lowest_set_bit(start + i)


@_loop
def _gray_into(columns, first, steps, scale, offset, counts, single, out):  # pragma: no cover
    """Sets of a Gray-code net: word * scale + offset, finished into ``out``; one dimension
    at a time, its word in a register, the columns' steps shared by every set."""
    sets, count, dim = out.shape
    shared = columns.shape[0] == 1
    bad = 0
    for s in range(sets):
        c = 0 if shared else s
        for d in range(dim):
            w = first[s, d]
            column = columns[c, :, d]
            counted = counts[d]
            if single:
                for i in range(count):
                    w ^= column[steps[i]]
                    r = _finished32(float(np.int64(w)) * scale + offset, counted)
                    bad += r != r
                    out[s, i, d] = r
            else:
                for i in range(count):
                    w ^= column[steps[i]]
                    out[s, i, d] = _finished64(float(np.int64(w)) * scale + offset)
    return bad


@_loop
def _shifted_into(base, shifts, tent, counts, single, out):  # pragma: no cover - compiled
    """frac(base + shift) of each set (then the tent), finished into ``out``; one dimension
    at a time."""
    sets, count, dim = out.shape
    bad = 0
    for s in range(sets):
        for d in range(dim):
            shift = shifts[s, d]
            counted = counts[d]
            for i in range(count):
                v = base[i, d] + shift
                if v >= 1.0:
                    v -= 1.0
                if tent:
                    v = 1.0 - abs(v * 2.0 - 1.0)
                if single:
                    r = _finished32(v, counted)
                    bad += r != r
                    out[s, i, d] = r
                else:
                    out[s, i, d] = _finished64(v)
    return bad


@_loop
def _rounded_into(points, counts, out):  # pragma: no cover - compiled
    """float64 points (flat, ``dim`` innermost) as float32 in their cells, into ``out``."""
    dim = counts.shape[0]
    bad = 0
    for j in range(points.shape[0]):
        r = _finished32(points[j], counts[j % dim])
        bad += r != r
        out[j] = r
    return bad


@_loop
def _rounded_into_many(points, counts, out):  # pragma: no cover - compiled
    """:func:`_rounded_into` where an axis has several counts (``counts`` ``(dim, k)``,
    0-padded): the nudge is tried once, as in round_into_strata."""
    dim = counts.shape[0]
    bad = 0
    for j in range(points.shape[0]):
        v = points[j]
        row = counts[j % dim]
        r = np.float32(v)
        for attempt in range(2):
            off = False
            for k in range(row.shape[0]):
                off = off or _off_cell(r, v, row[k])
            if not off:
                break
            if attempt:
                r = np.float32(np.nan)
            else:
                r = np.nextafter(r, _ZERO32 if np.float64(r) > v else _ONE32)
        bad += r != r
        if r == _ZERO32 or r == _ONE32:
            r = _TINY32 if r == _ZERO32 else _HIGH32
        out[j] = r
    return bad


def round_into(points: torch.Tensor, strata: list[Stratification], out: torch.Tensor,
               name: str) -> None:
    """float64 points in [0, 1] as float32 into ``out``, each coordinate kept in its cells
    of the declared partitions and exact 0 or 1 nudged into the open cube: what
    :func:`~stratbench.samplers.strata.round_into_strata` and the base class's finishing
    compute, in one pass.

    Parameters
    ----------
    points : torch.Tensor
        float64 ``(..., dim)`` in the closed cube (checked by the caller).
    strata : list of Stratification
        The layout's declared partitions.
    out : torch.Tensor
        float32 of ``points``' shape, contiguous (:func:`served`).
    name : str
        The layout, for messages.

    Raises
    ------
    ValueError
        If a coordinate's cells hold no float32 value.
    """
    dim = points.shape[-1]
    per_axis = axis_counts(strata)
    width = max((len(c) for c in per_axis.values()), default=1)
    counts = np.zeros((dim, width), dtype=np.float64)
    for axis, values in per_axis.items():
        counts[axis, :len(values)] = values
    source = points.contiguous().view(-1).numpy()
    target = out.view(-1).numpy()
    if width == 1:
        _raise_if_unrounded(_rounded_into(source, counts[:, 0].copy(), target), name)
    else:
        _raise_if_unrounded(_rounded_into_many(source, counts, target), name)


@_loop
def _picked_xor(columns, matrix, shifts, out):  # pragma: no cover - compiled
    """out[s, d, j] = XOR of matrix[s, d, q] over the digits q set in columns[d, j]."""
    sets, dim, digits = matrix.shape
    for s in range(sets):
        for d in range(dim):
            for j in range(columns.shape[1]):
                c = columns[d, j]
                acc = np.uint64(0)
                for q in range(digits):
                    if (c >> shifts[q]) & np.uint64(1):
                        acc ^= matrix[s, d, q]
                out[s, d, j] = acc


def picked_xor(columns: torch.Tensor, matrix: torch.Tensor, shifts: torch.Tensor) -> torch.Tensor:
    """Each set's generator columns times its GF(2) matrix: column j of set s and dimension
    d is the XOR of the matrix columns ``matrix[s, d, q]`` whose digit q (bit ``shifts[q]``)
    is set in ``columns[d, j]`` (what :func:`~stratbench.samplers.digital.
    linear_scramble_columns` XOR-reduces; XOR is associative, so the words are the same).

    Parameters
    ----------
    columns : torch.Tensor
        int64 ``(dim, m)``.
    matrix : torch.Tensor
        int64 ``(sets, dim, q)``: the matrices' columns.
    shifts : torch.Tensor
        int64 ``(q,)``: the bit of each digit q.

    Returns
    -------
    torch.Tensor
        int64 ``(sets, dim, m)``.
    """
    sets, dim, _ = matrix.shape
    out = torch.empty(sets, dim, columns.shape[1], dtype=torch.int64)
    _picked_xor(_uint64(columns.contiguous()), _uint64(matrix.contiguous()),
                _uint64(shifts.contiguous()), _uint64(out))
    return out


def _raise_if_unrounded(bad: int, name: str) -> None:
    if bad:
        raise ValueError(f"{name}: {bad} coordinates have a cell that holds no float32 value")


def gray_into(columns: torch.Tensor, first: torch.Tensor, start: int, digits: int,
              offset: float, counts: np.ndarray, out: torch.Tensor, name: str) -> None:
    """Points ``[start, start + count)`` of a digital net, ``word * 2^-digits + offset``,
    finished into ``out`` (as :func:`compiled.gray_unit
    <stratbench.samplers.compiled.gray_unit>` and the base class's finishing compute them).

    Parameters
    ----------
    columns : torch.Tensor
        int64 ``(1 or sets, dim, m)``: the generator columns, their kept digits only.
    first : torch.Tensor
        int64 ``(sets, dim)``: the word of point ``start`` (``start + count <= 2^m``).
    start : int
        The first point's index.
    digits : int
        Digits of each word (the scale is 2^-digits).
    offset : float
        Added to every coordinate before finishing.
    counts : numpy.ndarray
        :func:`cell_counts` of the layout's strata in ``out``'s dtype (not None).
    out : torch.Tensor
        ``(sets, count, dim)``, contiguous, float64 or float32 (:func:`served`).
    name : str
        The layout, for messages.

    Raises
    ------
    ValueError
        If a float32 coordinate's cell holds no float32 value.
    """
    zero = torch.zeros(*columns.shape[:2], 1, dtype=torch.int64)
    by_column = _uint64(torch.cat([columns, zero], dim=2).transpose(1, 2).contiguous())
    first_words = _uint64(first.contiguous())
    shared = columns.shape[0] == 1
    target, single = out.numpy(), out.dtype == torch.float32
    steps = np.zeros(out.shape[1], dtype=np.int64)
    _step_columns(start, out.shape[1], columns.shape[2], steps)

    def run(lo, hi):
        _raise_if_unrounded(_gray_into(by_column if shared else by_column[lo:hi],
                                       first_words[lo:hi], steps, 2.0**-digits, offset, counts,
                                       single, target[lo:hi]), name)

    over_sets(run, out.shape[0], out.numel())


def shifted_into(base: torch.Tensor, shifts: torch.Tensor, tent: bool, counts: np.ndarray,
                 out: torch.Tensor, name: str) -> None:
    """``frac(base + shift)`` (then the tent map, if asked) of each set, finished into
    ``out``, as :meth:`ShiftedSets.shifted
    <stratbench.samplers.shifted.ShiftedSets.shifted>` and the base class compute it.

    Parameters
    ----------
    base : torch.Tensor
        float64 ``(count, dim)`` in [0, 1): the unshifted points.
    shifts : torch.Tensor
        float64 ``(sets, dim)`` in [0, 1).
    tent : bool
        Apply the tent map ``1 - |2x - 1|`` after the wrap.
    counts : numpy.ndarray
        :func:`cell_counts` of the layout's strata in ``out``'s dtype (not None).
    out : torch.Tensor
        ``(sets, count, dim)``, contiguous, float64 or float32 (:func:`served`).
    name : str
        The layout, for messages.

    Raises
    ------
    ValueError
        If a float32 coordinate's cell holds no float32 value.
    """
    points = base.contiguous().numpy()
    offsets = shifts.contiguous().numpy()
    target, single = out.numpy(), out.dtype == torch.float32

    def run(lo, hi):
        _raise_if_unrounded(_shifted_into(points, offsets[lo:hi], bool(tent), counts,
                                          single, target[lo:hi]), name)

    over_sets(run, out.shape[0], out.numel())


__all__ = ["SPLIT_COORDINATES", "served", "over_sets", "cell_counts", "gray_into", "round_into",
           "picked_xor",
           "shifted_into"]
