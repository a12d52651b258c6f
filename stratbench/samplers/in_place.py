"""Compiled loops that form finished points straight into an output buffer.

:meth:`Sampler.sample_chunk(..., out=buffer) <stratbench.samplers.base.Sampler.sample_chunk>`
writes a chunk into memory the caller reuses, with no temporary the size of the chunk. A
layout serves it through its own ``_form_into``; those of the digital nets (Sobol' without a
scramble, with a digital shift or with the linear matrix scramble), of the shifted sets
(lattice rules, Kronecker sequences) and of the jittering layouts (jittered, grid, Latin,
multi-jittered, correlated multi-jittered, padded: their uniforms drawn into the buffer,
then moved into their cells there) run the loops here, which compute, bit for bit, what
their torch operations and :meth:`~stratbench.samplers.base.Sampler._finish` compute: the
same float64 operations in the same order (a fused multiply-add where ``torch.addcmul``
fuses one), then, for float32, the rounding of
:func:`~stratbench.samplers.strata.round_into_strata` (nearest float32, one step back
towards the float64 value where that left one of the coordinate's declared cells) and the
open-cube nudge of exact 0 or 1 (:func:`~stratbench.core.numerics.open_unit_interval`). The
tests compare both paths on every layout served.

The loops that vectorise run over flat tiles of fixed length with offsets that numba need
not wrap (a ``range`` with a step, a ``min`` bound or a possibly negative index keeps LLVM
from vectorising); float32 is rounded a tile at a time, again through the careful rounding
only in a tile where a rounding crossed a cell edge.

:func:`over_sets` cuts a batch of sets into contiguous slices, one per torch thread, and
:func:`drawn_and_formed` forms groups of sets on the other threads while the calling thread
draws the next: the loops release the GIL, so the work runs side by side (inside the
engine's worker threads, which run with one torch thread each, a call stays on its own
thread).
"""

from __future__ import annotations

import math
import os
import queue
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import torch

from . import compiled
from .cell_points import point_index, points_cell_lower, uniform_range
from .compiled import (_HIGH32, _MASK32, _ONE32, _ROUNDING_TILE, _TINY32, _ZERO32, AVAILABLE,
                       _crossed, _fill_range, _finished32, _finished_row,
                       _fused_multiply_add, _inlined, _loop, _lowest_set_bit, _off_cell,
                       _opened32, _opened64, _permute_array, _scratch, _uint64,
                       addcmul_is_fused, enabled)
from .strata import Stratification, axis_counts

#: below this many coordinates a call stays on the calling thread (a slice's hand-off costs
#: tens of microseconds)
SPLIT_COORDINATES = 2**16

#: coordinates of uniforms drawn before a loop moves them, on another thread while the next
#: group is drawn (about the L2 cache in float64)
GROUP_COORDINATES = 2**17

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


def drawn_and_formed(generators: list, out: torch.Tensor, form) -> None:
    """Draw each set's uniforms into ``out`` and call ``form(lo, hi)`` on sets ``lo .. hi - 1``
    once they are drawn.

    The sets' streams are drawn on the calling thread, one group of about
    :data:`GROUP_COORDINATES` after another; the other torch threads form each group while
    the next is drawn (its uniforms still in cache), and the calling thread joins them once
    everything is drawn. On one torch thread, or below :data:`SPLIT_COORDINATES`,
    everything runs on the calling thread.

    Parameters
    ----------
    generators : list of torch.Generator
        One per set.
    out : torch.Tensor
        ``(sets, count, dim)``, contiguous: the uniforms are drawn into it in its dtype.
    form : callable
        ``form(lo, hi)`` moves sets ``lo .. hi - 1`` of ``out`` into their points (a compiled
        loop that releases the GIL); what it raises is raised here.
    """
    sets, count, dim = out.shape
    group = max(1, GROUP_COORDINATES // max(1, count * dim))
    groups = [(lo, min(sets, lo + group)) for lo in range(0, sets, group)]
    helpers = min(torch.get_num_threads() - 1, len(groups) - 1)
    if helpers < 1 or out.numel() < SPLIT_COORDINATES:
        uniform_range(generators, count, dim, out.dtype, out)
        form(0, sets)
        return
    drawn: queue.SimpleQueue = queue.SimpleQueue()

    def formed_while_drawn():
        for lo, hi in iter(drawn.get, None):
            form(lo, hi)

    futures = []
    try:
        futures.extend(_pool().submit(formed_while_drawn) for _ in range(helpers))
        for lo, hi in groups:
            uniform_range(generators[lo:hi], count, dim, out.dtype, out[lo:hi])
            drawn.put((lo, hi))
        while True:  # everything drawn: form what the helpers have not taken
            try:
                taken = drawn.get_nowait()
            except queue.Empty:
                break
            form(*taken)
    finally:
        for _ in futures:
            drawn.put(None)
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


#: the dtype witness of the loops that compute in float64 whatever they store
_FLOAT64 = np.empty(0, np.float64)


@_inlined
def _jittered(u, scale, lower, fused):  # pragma: no cover - compiled
    """``u * scale + lower``, rounded once where ``fused`` (both computed: a select, not a
    branch, keeps the loops vectorised)."""
    once = _fused_multiply_add(np.float64(u), scale, lower)
    twice = np.float64(u) * scale + lower
    return once if fused else twice


#: the low bits of a point's index that one tile of a Gray-code net spans (2^6 points)
_GRAY_TILE_BITS = 6


@_inlined
def _column(columns, c, bit, d):  # pragma: no cover - compiled
    """Generator column ``bit`` of dimension d (the zero column past the last)."""
    return columns[c, min(bit, columns.shape[1] - 1), d]


@_inlined
def _gray_set(columns, c, key, start, count, scale, offset, counts, mode, low, steps, tile,
              row):  # pragma: no cover - compiled
    """One set of a Gray-code net, ``word * scale + offset`` finished into ``row``: mode 1
    float64, mode 2 float32, a tile branch-free and, where a rounding crossed a cell edge,
    again through :func:`_finished32` (returns how many coordinates have no float32 value in
    their cell). word(g) = key ^ P(gray(g)), P the XOR of the columns over the bits set, formed
    a tile of 2^6 points at a time as ``low[l] ^ pattern``; consecutive tiles' Gray codes
    differ in one high bit and the parity bit, so the tile steps by ``steps[bit]`` (that
    column and the parity column, laid out for the tile). Offsets into ``row`` are unsigned:
    numba then indexes without the negative-index wrap, and the full tiles vectorise."""
    dim = key.shape[0]
    points = 1 << _GRAY_TILE_BITS
    width = points * dim
    first, last = start >> _GRAY_TILE_BITS, (start + count - 1) >> _GRAY_TILE_BITS
    high = first ^ (first >> 1)
    for d in range(dim):  # the pattern of the first tile: its high bits and its parity
        w = key[d]
        for bit in range(64 - _GRAY_TILE_BITS):
            if (high >> bit) & 1:
                w ^= _column(columns, c, bit + _GRAY_TILE_BITS, d)
        if first & 1:
            w ^= _column(columns, c, _GRAY_TILE_BITS - 1, d)
        for l in range(points):
            tile[l * dim + d] = low[l * dim + d] ^ w
    total = 0
    for h in range(first, last + 1):
        if h > first:
            step = steps[_lowest_set_bit(h)]
            for k in range(width):
                tile[k] ^= step[k]
        lo = max(start, h << _GRAY_TILE_BITS) - (h << _GRAY_TILE_BITS)
        hi = min(start + count, (h + 1) << _GRAY_TILE_BITS) - (h << _GRAY_TILE_BITS)
        o = np.uint64(((h << _GRAY_TILE_BITS) + lo - start) * dim)
        if lo == 0 and hi == points and mode == 1:
            for k in range(width):
                row[o + np.uint64(k)] = _opened64(float(np.int64(tile[k])) * scale + offset)
        elif lo == 0 and hi == points:
            crossed = 0
            for k in range(width):
                v = float(np.int64(tile[k])) * scale + offset
                r = np.float32(v)
                crossed += _crossed(r, v, counts[o + np.uint64(k)])
                row[o + np.uint64(k)] = _opened32(r)
            if crossed:  # the tile again, through _finished32
                for k in range(width):
                    r = _finished32(float(np.int64(tile[k])) * scale + offset,
                                    counts[o + np.uint64(k)])
                    total += r != r
                    row[o + np.uint64(k)] = r
        else:
            for k in range((hi - lo) * dim):
                v = float(np.int64(tile[lo * dim + k])) * scale + offset
                j = o + np.uint64(k)
                if mode == 1:
                    row[j] = _opened64(v)
                else:
                    r = _finished32(v, counts[j])
                    total += r != r
                    row[j] = r
    return total


@_loop
def _gray_into(columns, first, start, count, scale, offset, counts, single, out):
    # pragma: no cover - compiled
    """Sets of a Gray-code net, ``word * scale + offset``, finished into ``out``
    (``(sets, count * dim)``, ``counts`` flat): :func:`_gray_set` writes each set."""
    sets = out.shape[0]
    dim = first.shape[1]
    shared = columns.shape[0] == 1
    points = 1 << _GRAY_TILE_BITS
    low = np.empty(points * dim, np.uint64)
    tile = np.empty(points * dim, np.uint64)
    last = (start + count - 1) >> _GRAY_TILE_BITS
    bits = 1
    while (last >> bits) > 0:
        bits += 1
    steps = np.empty((bits, points * dim), np.uint64)
    key = np.empty(dim, np.uint64)
    g0 = start ^ (start >> 1)
    bad = 0
    for s in range(sets):
        c = 0 if shared else s
        if s == 0 or not shared:
            for d in range(dim):  # the words of a tile's low bits, and each tile step
                w = np.uint64(0)
                low[d] = w
                for l in range(1, points):
                    w ^= _column(columns, c, _lowest_set_bit(l), d)
                    low[l * dim + d] = w
                for bit in range(bits):
                    step = _column(columns, c, bit + _GRAY_TILE_BITS, d) ^ \
                        _column(columns, c, _GRAY_TILE_BITS - 1, d)
                    for l in range(points):
                        steps[bit, l * dim + d] = step
        for d in range(dim):  # key = first ^ P(gray(start))
            k = first[s, d]
            for bit in range(64):
                if (g0 >> bit) & 1:
                    k ^= _column(columns, c, bit, d)
            key[d] = k
        row = out[s]
        bad += _gray_set(columns, c, key, start, count, scale, offset, counts,
                         2 if single else 1, low, steps, tile, row)
    return bad


#: points per tile of the loops that add a per-set pattern: each set's pattern is laid out
#: once for a tile, then every full tile of the set runs one flat loop of fixed length (it
#: vectorises; the partial last tile runs the same element helper on its own)
_TILE_POINTS = 64


@_inlined
def _wrapped(v, tent):  # pragma: no cover - compiled
    """frac of a sum in [0, 2), then the tent map where ``tent``."""
    v = v - 1.0 if v >= 1.0 else v
    folded = 1.0 - abs(v * 2.0 - 1.0)
    return folded if tent else v


@_loop
def _shifted_into(base, shifts, tent, counts, single, out):  # pragma: no cover - compiled
    """frac(base + shift) of each set (then the tent), finished into ``out``
    (``(sets, count * dim)``; ``base`` and ``counts`` flat, one entry per coordinate). A
    float32 tile is written branch-free and, where a rounding crossed a cell edge (about
    2^-13 of the coordinates at 2^12 cells per axis), again through :func:`_finished32`."""
    sets, size = out.shape
    dim = shifts.shape[1]
    width = min(_TILE_POINTS * dim, size)
    full = size - size % width
    tile = np.empty(width, np.float64)
    bad = 0
    for s in range(sets):
        for i in range(width // dim):
            for d in range(dim):
                tile[i * dim + d] = shifts[s, d]
        row = out[s]
        if single:
            for t in range(full // width):
                o = t * width
                crossed = 0
                for k in range(width):
                    v = _wrapped(base[o + k] + tile[k], tent)
                    r = np.float32(v)
                    crossed += _crossed(r, v, counts[o + k])
                    row[o + k] = _opened32(r)
                if crossed:  # the tile again, through _finished32
                    for k in range(width):
                        r = _finished32(_wrapped(base[o + k] + tile[k], tent), counts[o + k])
                        bad += r != r
                        row[o + k] = r
            for k in range(full, size):
                r = _finished32(_wrapped(base[k] + tile[k - full], tent), counts[k])
                bad += r != r
                row[k] = r
        else:
            for t in range(full // width):
                o = t * width
                for k in range(width):
                    row[o + k] = _opened64(_wrapped(base[o + k] + tile[k], tent))
            for k in range(full, size):
                row[k] = _opened64(_wrapped(base[k] + tile[k - full], tent))
    return bad




@_loop
def _cells_into(lower, scale, counts, single, fused, out):  # pragma: no cover - compiled
    """Uniforms in ``out`` (``(sets, count * dim)``) moved into their points' cells,
    ``u * scale + lower`` (rounded once where ``fused``, as torch.addcmul does; the tables
    flat, one entry per coordinate of a set), finished in place. float32 goes a tile at a
    time: its uniforms copied aside, the tile written branch-free (it vectorises) and,
    where a rounding crossed a cell edge, again through :func:`_finished32`."""
    sets, size = out.shape
    width = _ROUNDING_TILE
    full = size - size % width
    uniforms = np.empty_like(out[0, :width])  # a tile's, kept for the careful pass
    bad = 0
    for s in range(sets):
        row = out[s]
        if not single:
            for k in range(size):
                row[k] = _opened64(_jittered(row[k], scale[k], lower[k], fused))
            continue
        for t in range(full // width):
            o = t * width
            for k in range(width):
                uniforms[k] = row[o + k]
            crossed = 0
            for k in range(width):
                v = _jittered(uniforms[k], scale[o + k], lower[o + k], fused)
                r = np.float32(v)
                crossed += _crossed(r, v, counts[o + k])
                row[o + k] = _opened32(r)
            if crossed:  # the tile again, through _finished32
                for k in range(width):
                    j = o + k
                    r = _finished32(_jittered(uniforms[k], scale[j], lower[j], fused), counts[j])
                    bad += r != r
                    row[j] = r
        for k in range(full, size):
            r = _finished32(_jittered(row[k], scale[k], lower[k], fused), counts[k])
            bad += r != r
            row[k] = r
    return bad


@_loop
def _padded_into(out, start, n, keys, blocks, cells, per_cell, fused, counts, finish, flat):
    # pragma: no cover - compiled
    """Padded sets in place of their uniforms in ``out`` (``(sets, count, dim)``): block b
    (axes ``blocks[b, 0]`` and, where ``blocks[b, 1] >= 0``, ``blocks[b, 1]``; ``cells[b]``
    cells per axis) puts point i in cell ``pi_b(i) // per_cell`` of its jittered grid, pi_0
    the identity and pi_b the rotated permutation of key words 2b - 2 and 2b - 1; the
    coordinate is ``u * (1 / m) + corner`` (rounded once where ``fused``, as torch.addcmul
    does), each set finished into ``flat`` (its rows) by :func:`_finished_row` as ``finish``
    says (``counts``: each coordinate's cells, flat)."""
    sets, count, dim = out.shape
    length = np.uint64(n)
    work = _scratch(count, 2)
    where, todo, pattern = work[0], work[1], np.empty(1, np.uint32)
    values = np.empty(count * dim, np.float64)
    bad = 0
    for s in range(sets):
        target = out[s]
        for b in range(blocks.shape[0]):
            _fill_range(where, start)
            if b:
                pattern[0] = keys[s, 2 * b - 2] & _MASK32
                _permute_array(where, pattern, length, (keys[s, 2 * b - 1] & _MASK32) % length,
                               todo)
            m = cells[b]
            scale = 1.0 / m
            first, second = blocks[b, 0], blocks[b, 1]
            for i in range(count):
                cell = np.int64(where[i]) // per_cell
                if second >= 0:
                    digits = ((cell // m, first), (cell % m, second))
                else:
                    digits = ((cell, first), (cell, first))
                for t in range(2 if second >= 0 else 1):
                    digit, axis = digits[t]
                    values[i * dim + axis] = _jittered(target[i, axis], scale,
                                                       np.float64(digit) * scale, fused)
        bad += _finished_row(values, counts, finish, flat[s])
    return bad


def _finishing(strata: list[Stratification], out: torch.Tensor) -> tuple[int, np.ndarray] | None:
    """How the loops that form in float64 finish into ``out``: 1 (float64) or 2 (float32) and
    each coordinate's cell count for the float32 rounding, flat over a set's coordinates;
    None where the loops cannot serve ``out``, an axis has several counts, or a float32 set
    declares no strata (its layout forms it in float32: the base class's path does that in
    the buffer)."""
    sets, count, dim = out.shape
    counts = cell_counts(strata, dim, out.dtype)
    if not served(out) or counts is None or (out.dtype == torch.float32 and not strata):
        return None  # float32 without strata: the set is formed in float32 itself
    return (2 if out.dtype == torch.float32 else 1), np.tile(counts, count)


def padded_into(start: int, n: int, keys: torch.Tensor, blocks: list[tuple[int, ...]],
                cells: list[int], per_cell: int, strata: list[Stratification], generators: list,
                out: torch.Tensor, name: str) -> bool:
    """Points ``[start, start + count)`` of padded sets formed in ``out``: each set's jitter
    drawn into it (float32 natively), then :func:`_padded_into` in place, as
    :class:`~stratbench.samplers.padded.Padded` and the base class's finishing compute them
    from the same jitter.

    Parameters
    ----------
    start : int
        The first point's index.
    n : int
        Points per set (at most 2^32).
    keys : torch.Tensor
        int64 ``(sets, 2 * (blocks - 1))``: a pattern and a rotation word per block after
        the first.
    blocks : list of tuple of int
        Each block's axes (one or two).
    cells : list of int
        Each block's cells per axis.
    per_cell : int
        Points in each block cell.
    strata : list of Stratification
        The layout's declared partitions (the float32 rounding keeps each point in them).
    generators : list of torch.Generator
        One per set: its jitter.
    out : torch.Tensor
        ``(sets, count, dim)``, contiguous, float64 or float32.
    name : str
        The layout, for messages.

    Returns
    -------
    bool
        Whether ``out`` holds the points (False where the loops cannot serve it).

    Raises
    ------
    ValueError
        If a float32 coordinate's cell holds no float32 value.
    """
    finishing, fused = _finishing(strata, out), addcmul_is_fused()
    if finishing is None or fused is None:
        return False
    (finish, counts), (sets, count, dim) = finishing, out.shape
    table = np.array([(dims[0], dims[1] if len(dims) > 1 else -1) for dims in blocks],
                     dtype=np.int64)
    words, target = _uint64(keys.contiguous()), out.numpy()
    flat = out.view(sets, count * dim).numpy()
    sizes = np.array(cells, dtype=np.int64)

    def form(lo, hi):
        _raise_if_unrounded(_padded_into(target[lo:hi], start, n, words[lo:hi], table, sizes,
                                         per_cell, fused, counts, finish, flat[lo:hi]), name)

    drawn_and_formed(generators, out, form)
    return True


def latin_into(start: int, n: int, keys: torch.Tensor, generators: list,
               strata: list[Stratification], out: torch.Tensor, name: str) -> bool:
    """Points ``[start, start + count)`` of index-wise Latin sets formed in ``out``: each
    set's jitter drawn into it (float32 natively), then the Latin loop of
    :func:`compiled.latin_range <stratbench.samplers.compiled.latin_range>` in place, in
    float64, each coordinate finished as it is stored (what the base class's finishing does
    with the float64 points formed from the same jitter).

    Parameters
    ----------
    start : int
        The first point's index.
    n : int
        Points per set (at most 2^32; 2^24 in float32, where a row must hold a float32).
    keys : torch.Tensor
        int64 ``(sets, dim, 2)``: a pattern and a rotation word per axis.
    generators : list of torch.Generator
        One per set: its jitter.
    strata : list of Stratification
        The layout's declared partitions (the float32 rounding keeps each point in them).
    out : torch.Tensor
        ``(sets, count, dim)``, contiguous, float64 or float32.
    name : str
        The layout, for messages.

    Returns
    -------
    bool
        Whether ``out`` holds the points (False where the loops cannot serve it).

    Raises
    ------
    ValueError
        If a float32 coordinate's row holds no float32 value.
    """
    finishing = _finishing(strata, out)
    if finishing is None:
        return False
    (finish, counts), (sets, count, dim) = finishing, out.shape
    compiled.check_permuted_range("latin_into", n)
    words, target = _uint64(keys.contiguous()), out.view(sets, count * dim).numpy()

    def form(lo, hi):
        _raise_if_unrounded(compiled._latin(target[lo:hi], start, n, words[lo:hi], _FLOAT64,
                                            finish, counts), name)

    drawn_and_formed(generators, out, form)
    return True


def grid_into(loop: str, start: int, n: int, columns: int, rows: int, keys: torch.Tensor,
              generators: list, strata: list[Stratification], out: torch.Tensor,
              name: str) -> bool:
    """Points ``[start, start + count)`` of multi-jittered or correlated multi-jittered sets
    formed in ``out``: each set's jitter drawn into it (float32 natively), then the loop of
    :func:`compiled.grid_range <stratbench.samplers.compiled.grid_range>` in place, in
    float64, each coordinate finished as it is stored.

    Parameters
    ----------
    loop : str
        ``"mj"`` or ``"cmj"``.
    start : int
        The first point's index.
    n : int
        Points per set.
    columns, rows : int
        The grid of each pair of axes (``n <= columns * rows <= 2^32``).
    keys : torch.Tensor
        int64 ``(sets, words)``: the key words the loop reads.
    generators : list of torch.Generator
        One per set: its jitter.
    strata : list of Stratification
        The layout's declared partitions.
    out : torch.Tensor
        ``(sets, count, dim)``, contiguous, float64 or float32.
    name : str
        The layout, for messages.

    Returns
    -------
    bool
        Whether ``out`` holds the points (False where the loops cannot serve it).

    Raises
    ------
    ValueError
        If a float32 coordinate's cell holds no float32 value.
    """
    finishing = _finishing(strata, out)
    if finishing is None:
        return False
    (finish, counts), (sets, count, dim) = finishing, out.shape
    compiled.check_grid("grid_into", loop, out.shape, start, n, columns, rows, keys)
    words, target = _uint64(keys.contiguous()), out.numpy()
    flat = out.view(sets, count * dim).numpy()
    function = compiled._mj_range if loop == "mj" else compiled._cmj_range

    def form(lo, hi):
        _raise_if_unrounded(function(target[lo:hi], start, n, columns, rows, words[lo:hi],
                                     _FLOAT64, finish, counts, flat[lo:hi]), name)

    drawn_and_formed(generators, out, form)
    return True


@_loop
def _rounded_into(points, counts, out):  # pragma: no cover - compiled
    """float64 points (``(rows, width)``, ``dim`` innermost) as float32 in their cells, into
    ``out`` (:func:`_finished_row` of each row; ``counts`` one row's cell counts, flat)."""
    bad = 0
    for s in range(points.shape[0]):
        bad += _finished_row(points[s], counts, 2, out[s])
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
    if width == 1:
        rows = math.prod(points.shape[:-2]) if points.dim() > 2 else 1
        shape = (rows, points.numel() // max(rows, 1))
        source = points.contiguous().view(shape).numpy()
        row_counts = np.tile(counts[:, 0], shape[1] // max(dim, 1))
        target = out.view(shape).numpy()

        def run(lo, hi):
            _raise_if_unrounded(_rounded_into(source[lo:hi], row_counts, target[lo:hi]), name)

        over_sets(run, rows, points.numel())
    else:
        source = points.contiguous().view(-1).numpy()
        _raise_if_unrounded(_rounded_into_many(source, counts, out.view(-1).numpy()), name)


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
    sets, count, dim = out.shape
    target, single = out.view(sets, count * dim).numpy(), out.dtype == torch.float32
    counts = np.tile(counts, count)

    def run(lo, hi):
        _raise_if_unrounded(_gray_into(by_column if shared else by_column[lo:hi],
                                       first_words[lo:hi], start, count, 2.0**-digits, offset,
                                       counts, single, target[lo:hi]), name)

    over_sets(run, out.shape[0], out.numel())


def _cell_tables(counts: tuple[int, ...], per_cell: int, start: int, count: int,
                 rounding: tuple[float, ...]) -> tuple[np.ndarray, ...]:
    """:func:`jitter_into`'s tables for points ``[start, start + count)``, flat:
    each coordinate's cell corner, the cell width and its axis's count for the float32
    rounding."""
    index = point_index(start, start + count, "cpu")
    lower = points_cell_lower(counts, per_cell, index, torch.float64).numpy().reshape(-1)
    scale = np.tile(1.0 / np.array(counts, dtype=np.float64), count)
    return lower, scale, np.tile(np.array(rounding, dtype=np.float64), count)


def jitter_into(counts: tuple[int, ...], per_cell: int, start: int, generators: list,
                strata: list[Stratification], out: torch.Tensor, name: str) -> bool:
    """Points ``[start, start + count)`` of jittered grids, formed in ``out``: each set's
    uniforms drawn into it (float32 ones natively), then moved into their cells in one pass,
    as :func:`~stratbench.samplers.cell_points.jitter_range` and the base class's finishing
    compute them from the same uniforms (widened to float64 for a float32 set).

    Parameters
    ----------
    counts : tuple of int
        Cells per axis.
    per_cell : int
        Points in each cell: point i lies in cell ``i // per_cell``.
    start : int
        The first point's index.
    generators : list of torch.Generator
        One per set: its uniforms.
    strata : list of Stratification
        The layout's declared partitions (the float32 rounding keeps each point in them).
    out : torch.Tensor
        ``(sets, count, dim)``, contiguous, float64 or float32.
    name : str
        The layout, for messages.

    Returns
    -------
    bool
        Whether ``out`` holds the points: False where the loops cannot serve it (the caller
        forms the points with torch).

    Raises
    ------
    ValueError
        If a float32 coordinate's cell holds no float32 value.
    """
    rounding, fused = cell_counts(strata, len(counts), out.dtype), addcmul_is_fused()
    if not served(out) or rounding is None or fused is None:
        return False
    sets, count, dim = out.shape
    lower, scale, rounding = _cell_tables(tuple(counts), per_cell, start, count,
                                          tuple(rounding))
    target = out.view(sets, count * dim).numpy()
    single = out.dtype == torch.float32

    def form(lo, hi):
        _raise_if_unrounded(_cells_into(lower, scale, rounding, single, fused, target[lo:hi]),
                            name)

    drawn_and_formed(generators, out, form)
    return True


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
    sets, count, dim = out.shape
    points = base.contiguous().numpy().reshape(-1)
    offsets = shifts.contiguous().numpy()
    target, single = out.view(sets, count * dim).numpy(), out.dtype == torch.float32
    counts = np.tile(counts, count)

    def run(lo, hi):
        _raise_if_unrounded(_shifted_into(points, offsets[lo:hi], bool(tent), counts,
                                          single, target[lo:hi]), name)

    over_sets(run, out.shape[0], out.numel())


__all__ = ["SPLIT_COORDINATES", "GROUP_COORDINATES", "served", "over_sets", "drawn_and_formed", "cell_counts", "gray_into", "round_into",
           "picked_xor", "jitter_into", "latin_into", "grid_into", "padded_into", "shifted_into"]
