"""Fused CPU loops (numba) for the per-point work of the layouts, and the choice of whether
they run.

Optional: with numba installed (``pip install 'stratbench[fast]'``) the Gray-code nets,
scrambles and hashes of :mod:`stratbench.samplers.digital` (Sobol', pmj02), Halton's digit
tables, Kensler's permutation, the sorts of short rows of random keys and whole chunks of the
Latin, multi-jittered and correlated multi-jittered layouts each run as one compiled loop per
call instead of a dozen or more passes of torch operations over the points. Each loop
computes, bit for bit, what the torch operations it replaces compute (tested on both paths):
the points and estimates of a seed do not depend on whether numba is installed. The torch
operations stay the reference and the path on every other device. Both read their constants
from :mod:`stratbench.core.hash_constants`.

Which of the two serves CPU tensors is a :class:`KernelChoice`, made once:
:data:`DEFAULT_CHOICE` is read from the environment variable ``STRATBENCH_KERNELS`` when this
module is imported (``auto`` or unset: the compiled loops wherever numba imports; ``torch``:
the torch operations everywhere; any other value is refused). Changing the variable later has
no effect on a running process. To switch within one, run a block under another choice,
``with using(TORCH): ...`` (the tests compare the two paths so); :func:`active` is the choice
in force, and :func:`enabled` asks it whether the loops serve some tensors. A choice set by
:func:`using` holds for the whole process, the engine's worker threads included, so such
blocks are not to be opened from several threads at once.

Each public function checks what its loop relies on (dtypes, the CPU, shapes, index ranges:
the loops check no bounds, and a cycle walk or a Gray-code step started outside its range
would not end) and raises :class:`~stratbench.core.errors.StratbenchTypeError` or
:class:`~stratbench.core.errors.StratbenchValueError` naming the argument.

The loops release the GIL (the engine's worker threads run them side by side). Each is
compiled on its first call for each combination of argument types and array layouts (a
second or so each, within the first run that needs it) and kept in numba's cache.

References
----------
A. Kensler, "Correlated Multi-Jittered Sampling", Pixar Technical Memo 13-01, 2013.

B. Burley, "Practical Hash-based Owen Scrambling", Journal of Computer Graphics Techniques
9(4), 2020.
"""

from __future__ import annotations

import fractions
import functools
import importlib
import importlib.util
import math
import numbers
import os
import threading
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import torch

from ..core.errors import StratbenchTypeError, StratbenchValueError
from ..core.hash_constants import (BIT_REVERSAL_STAGES, FMIX32_MULTIPLIERS, FMIX32_SHIFTS,
                                   GOLDEN_RATIO_32, GOLDEN_RATIO_64, KENSLER_CMJ_MULTIPLIERS,
                                   KENSLER_PERMUTE_MAX_LENGTH, KENSLER_PERMUTE_MULTIPLIERS,
                                   KENSLER_PERMUTE_PATTERN_SHIFTS, KENSLER_PERMUTE_XORSHIFTS,
                                   LAINE_KARRAS_MULTIPLIERS, MASK32)

#: whether numba is installed; it is imported when a compiled loop first runs, not at start-up
#: (a second or more per process)
AVAILABLE = importlib.util.find_spec("numba") is not None
#: the loops and helpers still to compile, each with its ``numba.njit`` options
_PENDING: list[tuple[object, dict]] = []
#: id of each compiled function -> its ``numba.njit`` dispatcher
_COMPILED: dict[int, object] = {}
_COMPILING = threading.Lock()

#: the environment variable read once, at import, into :data:`DEFAULT_CHOICE`
ENVIRONMENT = "STRATBENCH_KERNELS"
#: its values: the compiled loops where numba imports, or the torch operations everywhere
ENVIRONMENT_VALUES = ("auto", "torch")


@dataclass(frozen=True)
class KernelChoice:
    """Which implementation computes the per-point work on CPU tensors.

    Parameters
    ----------
    compiled : bool
        True: the compiled loops serve every CPU tensor; False: the torch operations serve
        every tensor.

    Raises
    ------
    StratbenchValueError
        If ``compiled`` is True and numba is not installed.

    Examples
    --------
    >>> import torch
    >>> TORCH.serves(torch.empty(3))
    False
    >>> with using(TORCH):
    ...     enabled(torch.empty(3))
    False
    """

    compiled: bool

    def __post_init__(self):
        if not isinstance(self.compiled, bool):
            raise StratbenchTypeError(
                f"KernelChoice: compiled must be a bool, got {type(self.compiled).__name__}")
        if self.compiled and not AVAILABLE:
            raise StratbenchValueError("KernelChoice: compiled=True needs numba "
                                       "(pip install 'stratbench[fast]')")

    @classmethod
    def from_environment(cls, environ: Mapping[str, str] | None = None) -> KernelChoice:
        """The choice that ``STRATBENCH_KERNELS`` asks for.

        Parameters
        ----------
        environ : Mapping of str to str, optional
            The environment read (default: ``os.environ``).

        Returns
        -------
        KernelChoice
            ``auto`` (or unset, or empty): compiled where numba imports; ``torch``: not
            compiled.

        Raises
        ------
        StratbenchValueError
            If the variable holds another value.

        Examples
        --------
        >>> KernelChoice.from_environment({"STRATBENCH_KERNELS": "torch"}) == TORCH
        True
        """
        value = (os.environ if environ is None else environ).get(ENVIRONMENT, "") or "auto"
        if value not in ENVIRONMENT_VALUES:
            raise StratbenchValueError(f"{ENVIRONMENT} must be one of {ENVIRONMENT_VALUES}, "
                                       f"got {value!r}")
        return cls(compiled=value == "auto" and AVAILABLE)

    def serves(self, *tensors: torch.Tensor) -> bool:
        """Whether the compiled loops serve these tensors under this choice.

        Parameters
        ----------
        *tensors : torch.Tensor
            The tensors a call would hand to a loop.

        Returns
        -------
        bool
            True when the choice is compiled and every tensor is on the CPU.
        """
        return self.compiled and all(t.device.type == "cpu" for t in tensors)


#: the torch operations everywhere
TORCH = KernelChoice(compiled=False)
#: the choice the process starts with, read from ``STRATBENCH_KERNELS`` at import
DEFAULT_CHOICE = KernelChoice.from_environment()
#: the choices of the :func:`using` blocks now open, innermost last
_OPEN_BLOCKS: list[KernelChoice] = []


def active() -> KernelChoice:
    """The kernel choice in force.

    Returns
    -------
    KernelChoice
        The innermost open :func:`using` block's choice, else :data:`DEFAULT_CHOICE`.
    """
    return _OPEN_BLOCKS[-1] if _OPEN_BLOCKS else DEFAULT_CHOICE


@contextmanager
def using(choice: KernelChoice) -> Iterator[KernelChoice]:
    """Run a block under ``choice`` (the whole process), then restore the previous choice.

    Parameters
    ----------
    choice : KernelChoice
        The choice in force within the block.

    Yields
    ------
    KernelChoice
        ``choice``.

    Raises
    ------
    StratbenchTypeError
        If ``choice`` is not a :class:`KernelChoice`.

    Examples
    --------
    >>> with using(TORCH) as choice:
    ...     active() is choice
    True
    """
    if not isinstance(choice, KernelChoice):
        raise StratbenchTypeError(f"using: choice must be a KernelChoice, got "
                                  f"{type(choice).__name__}")
    _OPEN_BLOCKS.append(choice)
    try:
        yield choice
    finally:
        _OPEN_BLOCKS.pop()


def enabled(*tensors: torch.Tensor) -> bool:
    """Whether the compiled loops serve these tensors under the choice in force.

    Parameters
    ----------
    *tensors : torch.Tensor
        The tensors a call would hand to a loop.

    Returns
    -------
    bool
        ``active().serves(*tensors)``.
    """
    return active().serves(*tensors)


def __getattr__(name):
    if name == "numba":  # the module, or None where it is not installed
        return importlib.import_module("numba") if AVAILABLE else None
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _compile_pending() -> None:
    """Import numba and compile every pending loop and helper; each name that refers to one,
    in the module that defines it or in any module of a pending function that imported it, is
    rebound to its ``numba.njit`` dispatcher (a loop resolves what it calls by those names when
    it first compiles)."""
    with _COMPILING:
        if not _PENDING:
            return
        import numba

        for function, options in _PENDING:
            if "intrinsic" in options:
                _COMPILED[id(function)] = options["intrinsic"]()
                continue
            _COMPILED[id(function)] = numba.njit(nogil=True, cache=True, error_model="numpy",
                                                 **options)(function)
        namespaces = {id(function.__globals__): function.__globals__ for function, _ in _PENDING}
        for namespace in namespaces.values():
            for name, value in list(namespace.items()):
                target = value.function if isinstance(value, _Deferred) else value
                if callable(target) and id(target) in _COMPILED:
                    namespace[name] = _COMPILED[id(target)]
        _PENDING.clear()


class _Deferred:
    """A loop whose compilation waits for its first call (numba loads then)."""

    def __init__(self, function):
        self.function = function
        functools.update_wrapper(self, function)

    def __call__(self, *args):
        _compile_pending()
        return _COMPILED[id(self.function)](*args)


def _loop(function):
    """A compiled loop (the GIL released, kept in numba's cache), compiled at its first call;
    without numba the function itself, never called (:func:`enabled` is False)."""
    if not AVAILABLE:
        return function
    _PENDING.append((function, {}))
    return _Deferred(function)


def _inlined(function):
    """A helper compiled into the loops that call it."""
    if AVAILABLE:
        _PENDING.append((function, {"inline": "always"}))
    return function


def _intrinsic(factory):
    """A helper that the loops call as the numba intrinsic ``factory()`` builds (the Python
    function itself stands in where numba is absent, never called by a loop)."""
    def register(function):
        if AVAILABLE:
            _PENDING.append((function, {"intrinsic": factory}))
        return function
    return register


def _fma_intrinsic():
    """``llvm.fma.f64``: a * b + c rounded once."""
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def fma(typingctx, a, b, c):
        def codegen(context, builder, signature, args):
            return builder.fma(*args)
        return types.float64(types.float64, types.float64, types.float64), codegen
    return fma


@_intrinsic(_fma_intrinsic)
def _fused_multiply_add(a, b, c):
    """a * b + c with one rounding (what ``torch.addcmul`` computes on CPUs with FMA); in
    Python through exact fractions, in the loops ``llvm.fma``."""
    return float(fractions.Fraction(a) * fractions.Fraction(b) + fractions.Fraction(c))


@functools.cache
def addcmul_is_fused() -> bool | None:
    """Whether ``torch.addcmul`` on this CPU rounds ``c + a * b`` once (a fused multiply-add),
    at every position of a tensor: the loops that reproduce it bit for bit need to know.

    Returns
    -------
    bool or None
        True where every element of a probe that tells the two apart comes out fused, False
        where none does, None where some do (a fused vector body beside an unfused tail: no
        loop reproduces that, so the callers form those sets with torch).
    """
    tiny = 2.0**-30
    size = 1031  # vectorised body and scalar tail
    a = torch.full((size,), 1.0 + tiny, dtype=torch.float64)
    c = torch.full((size,), -1.0, dtype=torch.float64)
    fused = torch.addcmul(c, a, a) == 2 * tiny + tiny * tiny
    return True if bool(fused.all()) else (False if not bool(fused.any()) else None)


# ----------------------------------------------------------------------------- preconditions
_INT64, _FLOAT64 = (torch.int64,), (torch.float64,)
_FLOATS = (torch.float64, torch.float32)


def _tensor(function: str, name: str, value, dtypes: tuple, axes: int | None = None) -> None:
    """Refuse ``value`` unless it is a CPU tensor of one of ``dtypes`` with ``axes`` axes."""
    if not isinstance(value, torch.Tensor):
        raise StratbenchTypeError(f"{function}: {name} must be a torch.Tensor, got "
                                  f"{type(value).__name__}")
    if value.dtype not in dtypes:
        raise StratbenchTypeError(f"{function}: {name} must be "
                                  f"{' or '.join(str(d) for d in dtypes)}, got {value.dtype}")
    if value.device.type != "cpu":
        raise StratbenchValueError(f"{function}: {name} must be on the CPU, got {value.device}")
    if axes is not None and value.dim() != axes:
        raise StratbenchValueError(f"{function}: {name} must have {axes} axes, got shape "
                                   f"{tuple(value.shape)}")


def _integer(function: str, name: str, value, low: int, high: int | None = None) -> None:
    """Refuse ``value`` unless it is an int in [low, high] (no upper bound when None)."""
    if not isinstance(value, numbers.Integral) or isinstance(value, bool):
        raise StratbenchTypeError(f"{function}: {name} must be an int, got "
                                  f"{type(value).__name__}")
    if value < low or (high is not None and value > high):
        bound = f"in [{low}, {high}]" if high is not None else f">= {low}"
        raise StratbenchValueError(f"{function}: {name} must be {bound}, got {value}")


def _agrees(function: str, name: str, value: int, what: str, expected) -> None:
    """Refuse a size ``value`` of ``name`` that is not ``expected`` (an int or a set)."""
    allowed = expected if isinstance(expected, (set, frozenset)) else {expected}
    if value not in allowed:
        wanted = " or ".join(str(v) for v in sorted(allowed))
        raise StratbenchValueError(f"{function}: {name} must have {wanted} {what}, got {value}")


def _within(function: str, start: int, count: int, n: int, what: str = "n") -> None:
    """Refuse points ``[start, start + count)`` unless ``0 <= start`` and ``start + count <=
    n``: a loop would walk or step from outside its range."""
    _integer(function, "start", start, 0)
    if start + count > n:
        raise StratbenchValueError(f"{function}: points [start, start + count) = [{start}, "
                                   f"{start + count}) must lie within {what} = {n}")


def check_permuted_range(function: str, length: int, i: torch.Tensor | None = None) -> None:
    """Refuse a range Kensler's permutation cannot permute, or indices outside it: cycle
    walking from outside ``range(length)`` need not end (a cycle of the hash may lie wholly
    above ``length``), and the hash holds indices in 32-bit words.

    Parameters
    ----------
    function : str
        The caller's name, for the message.
    length : int
        The length of the permuted range.
    i : torch.Tensor, optional
        Indices to be permuted.

    Raises
    ------
    StratbenchTypeError
        If ``length`` is no int.
    StratbenchValueError
        If ``length`` is not in [1, 2^32] or an entry of ``i`` lies outside ``range(length)``.

    Examples
    --------
    >>> import torch
    >>> check_permuted_range("f", 4, torch.tensor([0, 3]))
    >>> check_permuted_range("f", 4, torch.tensor([4]))
    Traceback (most recent call last):
        ...
    stratbench.core.errors.StratbenchValueError: f: indices must lie in [0, 4), got 4 ... 4
    """
    _integer(function, "length", length, 1, KENSLER_PERMUTE_MAX_LENGTH)
    if i is not None and i.numel():
        low, high = (int(v) for v in torch.aminmax(i))
        if low < 0 or high >= length:
            raise StratbenchValueError(
                f"{function}: indices must lie in [0, {length}), got {low} ... {high}")


def _table_shift(function: str, table: torch.Tensor, name: str = "table") -> np.uint64:
    """Refuse a flip table but of 2^T entries along its axis 1, T >= 1; else the right shift
    that leaves a word's first T digits, the index into the table (callers keep the
    one-entry table of n = 1 on the torch path)."""
    _tensor(function, name, table, _INT64, 3)
    size = table.shape[1]
    if size < 2 or size & (size - 1):
        raise StratbenchValueError(f"{function}: {name} must have 2^T entries along axis 1 for "
                                   f"some T >= 1, got {size}")
    return np.uint64(64 - _depth(size))


def _depth(size: int) -> int:
    """T of a table of 2^T entries."""
    return size.bit_length() - 1


def _uint64(tensor: torch.Tensor) -> np.ndarray:
    """An int64 tensor's memory as a uint64 array (no copy; strides kept)."""
    return tensor.numpy().view(np.uint64)


# --------------------------------------------------------------------------- loop constants
# the constants of stratbench.core.hash_constants in the types the loops compute in: uint32
# lanes for Kensler's hash (so that it vectorizes), uint64 words elsewhere
_MASK32 = np.uint64(MASK32)
_GOLDEN_RATIO_32, _GOLDEN_RATIO_64 = np.uint64(GOLDEN_RATIO_32), np.uint64(GOLDEN_RATIO_64)
_LAINE_KARRAS = tuple(np.uint64(c) for c in LAINE_KARRAS_MULTIPLIERS)
_REVERSAL_SHIFTS = tuple(np.uint64(shift) for shift, _ in BIT_REVERSAL_STAGES)
_REVERSAL_MASKS = tuple(np.uint64(mask) for _, mask in BIT_REVERSAL_STAGES)
_KENSLER_MULTIPLIERS = tuple(np.uint32(c) for c in KENSLER_PERMUTE_MULTIPLIERS)
_KENSLER_PATTERN_SHIFTS = tuple(np.uint32(s) for s in KENSLER_PERMUTE_PATTERN_SHIFTS)
_KENSLER_XORSHIFTS = tuple(np.uint32(s) for s in KENSLER_PERMUTE_XORSHIFTS)
_CMJ_MULTIPLIERS = tuple(np.uint64(c) for c in KENSLER_CMJ_MULTIPLIERS)
_FMIX32_MULTIPLIERS = tuple(np.uint64(c) for c in FMIX32_MULTIPLIERS)
_FMIX32_SHIFTS = tuple(np.uint64(s) for s in FMIX32_SHIFTS)
#: the bits of a word, half of them, one and none, as uint64
_WORD, _HALF_WORD, _ONE, _ZERO = (np.uint64(k) for k in (64, 32, 1, 0))
#: one as uint32, which makes Kensler's pattern multiplier odd
_ODD = np.uint32(1)


# ------------------------------------------------------------------- Owen's flip table, sorts
def owen_table(leaves: torch.Tensor, overwrite: bool = False) -> torch.Tensor:
    """:func:`~stratbench.samplers.digital.owen_table` in one pass over the table.

    Parameters
    ----------
    leaves : torch.Tensor
        int64 ``(sets, 2^T, dim)`` uniform random words, T >= 1.
    overwrite : bool
        Build the table in place of ``leaves`` (which then holds it).

    Returns
    -------
    torch.Tensor
        int64 ``(sets, 2^T, dim)``: ``leaves`` itself when ``overwrite``.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If ``leaves`` is not an int64 CPU tensor of 3 axes with 2^T entries along axis 1,
        T >= 1.
    """
    _table_shift("owen_table", leaves, "leaves")
    table = leaves if overwrite else leaves.clone()
    _owen_table(_uint64(table))
    return table


@_loop
def _owen_table(words):  # pragma: no cover - compiled
    # in place, in index order: entry q > 0 is the odd child at level k = T - 1 - tz(q) (tz
    # its trailing zeros) of the node whose entry is q - 2^tz(q), already final; it keeps
    # that entry's digits 0 ... k and its own leaf's digits below (digital.owen_table)
    sets, size, dim = words.shape
    depth = 0
    while (1 << (depth + 1)) <= size:
        depth += 1
    for s in range(sets):
        for q in range(1, size):
            zeros = _lowest_set_bit(q)
            high = ~((_ONE << (_WORD - np.uint64(depth - zeros))) - _ONE)
            parent = q - (1 << zeros)
            for d in range(dim):
                words[s, q, d] = (words[s, parent, d] & high) | (words[s, q, d] & ~high)


def owen_words(words: torch.Tensor, table: torch.Tensor) -> torch.Tensor:
    """``owen_scramble(words, table, m)`` for m <= the table's depth.

    Parameters
    ----------
    words : torch.Tensor
        int64 ``(1 or sets, count, dim)`` unscrambled points.
    table : torch.Tensor
        int64 ``(sets, 2^T, dim)`` from :func:`owen_table`, T >= 1 (any strides).

    Returns
    -------
    torch.Tensor
        int64 ``(sets, count, dim)``.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If an argument is not an int64 CPU tensor of 3 axes, the table has not 2^T entries
        (T >= 1), or the sets or dims of the two disagree.
    """
    down = _table_shift("owen_words", table)
    _tensor("owen_words", "words", words, _INT64, 3)
    sets, _, dim = table.shape
    _agrees("owen_words", "words", words.shape[0], "sets", {1, sets})
    _agrees("owen_words", "words", words.shape[2], "dims", dim)
    out = torch.empty(sets, words.shape[1], dim, dtype=torch.int64)
    _owen_words(_uint64(words), _uint64(table), down, _uint64(out))
    return out


@_loop
def _owen_words(words, table, down, out):  # pragma: no cover - compiled
    sets, count, dim = out.shape
    shared = words.shape[0] == 1
    for s in range(sets):
        r = 0 if shared else s
        for i in range(count):
            for d in range(dim):
                w = words[r, i, d]
                out[s, i, d] = w ^ table[s, w >> down, d]


def argsort_rows(keys: torch.Tensor) -> torch.Tensor:
    """``keys.argsort(dim=-1, stable=True)`` by ranks: the rank of a key is the count of
    smaller keys in its row, a branch-free loop that vectorizes (five times torch's sort for
    rows of 64); a row with equal keys is sorted stably instead.

    Parameters
    ----------
    keys : torch.Tensor
        float64 on the CPU, one or more axes; the last holds the rows.

    Returns
    -------
    torch.Tensor
        int64 of the shape of ``keys``.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If ``keys`` is not a float64 CPU tensor of at least one axis.

    Examples
    --------
    >>> import torch
    >>> argsort_rows(torch.tensor([[0.3, 0.1, 0.2]], dtype=torch.float64)).tolist()
    [[1, 2, 0]]
    """
    _tensor("argsort_rows", "keys", keys, _FLOAT64)
    if keys.dim() < 1:
        raise StratbenchValueError("argsort_rows: keys must have at least one axis, got a scalar")
    rows = keys.reshape(-1, keys.shape[-1])
    out = torch.empty(rows.shape, dtype=torch.int64)
    _argsort(rows.numpy(), out.numpy())
    return out.view(keys.shape)


@_loop
def _argsort(keys, out):  # pragma: no cover - compiled
    rows, length = keys.shape
    rank = np.empty(length, np.int64)
    for r in range(rows):
        row = keys[r]
        total = 0
        for i in range(length):
            key = row[i]
            below = 0
            for j in range(length):
                below += row[j] < key
            rank[i] = below
            total += below
        if total == length * (length - 1) // 2:  # distinct keys: the ranks are a permutation
            for i in range(length):
                out[r, rank[i]] = i
        else:
            out[r] = np.argsort(row, kind="mergesort")


# ------------------------------------------------------------------ finishing coordinates
#: the open cube's bounds in float64 and float32 (open_unit_interval's)
_TINY64, _HIGH64 = torch.finfo(torch.float64).tiny, 1.0 - torch.finfo(torch.float64).eps / 2
_TINY32 = np.float32(torch.finfo(torch.float32).tiny)
_HIGH32 = np.float32(1.0 - torch.finfo(torch.float32).eps / 2)
_ZERO32, _ONE32 = np.float32(0.0), np.float32(1.0)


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


#: coordinates per tile of the loops that round float32 a tile at a time
_ROUNDING_TILE = 256
_TINY32_64, _HIGH32_64 = float(_TINY32), float(_HIGH32)


@_inlined
def _opened64(v):  # pragma: no cover - compiled
    """A float64 coordinate in [0, 1] nudged into the open cube (exact 0 to the smallest
    normal, exact 1 to the float64 below it), branch-free."""
    v = _TINY64 if v == 0.0 else v
    return _HIGH64 if v == 1.0 else v


@_inlined
def _opened32(r):  # pragma: no cover - compiled
    """A float32 coordinate in [0, 1] nudged into the open cube, branch-free (the selects in
    float64, where they vectorise)."""
    x = np.float64(r)
    x = _TINY32_64 if x == 0.0 else x
    return np.float32(_HIGH32_64 if x == 1.0 else x)


@_inlined
def _crossed(r, v, c):  # pragma: no cover - compiled
    """:func:`_off_cell`, branch-free (c = 0: ``floor(0)`` is 0, never crossed)."""
    k = np.floor(v * c)
    x = np.float64(r) * c
    return (x < k) | (x >= k + 1.0)


@_inlined
def _finished_row(values, counts, finish, target):  # pragma: no cover - compiled
    """float64 ``values`` (a set's coordinates, flat) finished into ``target``: ``finish`` 1
    in float64 (:func:`_opened64`), 2 as float32 in their cells of ``counts`` (flat, one per
    coordinate), a tile written branch-free and, where a rounding crossed a cell edge, again
    through :func:`_finished32` (both vectorise where nothing crossed); returns how many
    coordinates have no float32 value in their cell."""
    size = values.shape[0]
    if finish == 1:
        for k in range(size):
            target[k] = _opened64(values[k])
        return 0
    width = _ROUNDING_TILE
    full = size - size % width
    bad = 0
    for t in range(full // width):
        o = t * width
        crossed = 0
        for k in range(width):
            v = values[o + k]
            r = np.float32(v)
            crossed += _crossed(r, v, counts[o + k])
            target[o + k] = _opened32(r)
        if crossed:
            for k in range(width):
                r = _finished32(values[o + k], counts[o + k])
                bad += r != r
                target[o + k] = r
    for k in range(full, size):
        r = _finished32(values[k], counts[k])
        bad += r != r
        target[k] = r
    return bad


# ----------------------------------------------------- Latin and (correlated) multi-jittered
def latin_range(jitter: torch.Tensor, start: int, n: int, keys: torch.Tensor) -> torch.Tensor:
    """Points ``[start, start + count)`` of index-wise Latin sets in one loop, in place of
    their jitter: coordinate d of point i is ``(jitter + rotated_permute(i, n, keys[:, d]))
    / n``, as :class:`~stratbench.samplers.latin_hypercube.LatinHypercube` computes it with
    torch.

    Parameters
    ----------
    jitter : torch.Tensor
        float64 or float32 ``(sets, count, dim)``, contiguous: uniform jitter, overwritten.
    start : int
        The first point's index, ``0 <= start`` and ``start + count <= n``.
    n : int
        Points per set, 1 <= n <= 2^32.
    keys : torch.Tensor
        int64 ``(sets, dim, 2)``: a pattern and a rotation word per axis.

    Returns
    -------
    torch.Tensor
        ``jitter``, holding the points.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If an argument has the wrong dtype, device, shape or layout, ``n`` is outside
        [1, 2^32], or the points lie outside ``range(n)``.
    """
    _tensor("latin_range", "jitter", jitter, _FLOATS, 3)
    _tensor("latin_range", "keys", keys, _INT64, 3)
    if not jitter.is_contiguous():
        raise StratbenchValueError("latin_range: jitter must be contiguous")
    sets, count, dim = jitter.shape
    if tuple(keys.shape) != (sets, dim, 2):
        raise StratbenchValueError(f"latin_range: keys must have shape {(sets, dim, 2)} "
                                   f"(sets, dim, 2), got {tuple(keys.shape)}")
    check_permuted_range("latin_range", n)
    _within("latin_range", start, count, n)
    points = jitter.view(sets, count * dim).numpy()
    _latin(points, start, n, _uint64(keys), points, 0, np.zeros(count * dim))
    return jitter


@_loop
def _latin(jitter, start, n, keys, like, finish, counts):  # pragma: no cover - compiled
    """The Latin loop: ``finish`` 0 computes in ``like``'s dtype, 1 and 2 in float64 and
    finish each set (:func:`_finished_row`, ``counts`` each coordinate's cells, flat);
    returns how many coordinates have no float32 value in their row."""
    sets, size = jitter.shape
    dim = keys.shape[1]
    count = size // dim
    length = np.uint64(n)
    work = _scratch(count, dim + 1)
    todo, pattern = work[dim], np.empty(1, np.uint32)
    rows, scale = _in_points_dtype(like, dim, count), _in_points_dtype(like, 1, 1)
    scale[0, 0] = n
    flat_rows = np.empty(size, np.float64)  # finishing: the rows, then the values, flat
    bad = 0
    for s in range(sets):
        for d in range(dim):
            _fill_range(work[d], start)
            pattern[0] = keys[s, d, 0] & _MASK32
            _permute_array(work[d], pattern, length, (keys[s, d, 1] & _MASK32) % length, todo)
            if finish:
                for i in range(count):
                    flat_rows[i * dim + d] = work[d, i]
            else:
                rows[d] = work[d]
        if finish:  # in float64, finished as a row (it vectorises)
            for k in range(size):
                flat_rows[k] = (jitter[s, k] + flat_rows[k]) / np.float64(n)
            bad += _finished_row(flat_rows, counts, finish, jitter[s])
            continue
        for i in range(count):  # coordinate d of point i at i * dim + d
            for d in range(dim):
                k = i * dim + d
                jitter[s, k] = (jitter[s, k] + rows[d, i]) / scale[0, 0]
    return bad


@_inlined
def _in_points_dtype(like, rows, count):  # pragma: no cover - compiled
    """A work array in the dtype the points are computed in (``like``'s): integers stored
    into it are converted as torch's ``.to(dtype)`` converts them, and arithmetic on its
    entries stays in that dtype (the float32 path computes in float32 as torch does; the
    loops that form float32 sets in a buffer compute in float64)."""
    return np.empty((rows, count), like.dtype)


#: key words the multi-jittered loop reads per pair of axes (a lone last axis reads 2) ...
_MJ_PAIR_WORDS = 6
#: ... and the correlated loop per block of one or two axes
_CMJ_BLOCK_WORDS = 3
#: the grid loops by name, and the key words each reads for ``dim`` axes
_GRID_KEY_WORDS = {"mj": lambda dim: _MJ_PAIR_WORDS * (dim // 2) + 2 * (dim % 2),
                   "cmj": lambda dim: _CMJ_BLOCK_WORDS * ((dim + 1) // 2)}


def grid_range(loop: str, jitter: torch.Tensor, start: int, n: int, columns: int, rows: int,
               keys: torch.Tensor) -> torch.Tensor:
    """Points ``[start, start + count)`` of multi-jittered or correlated multi-jittered sets
    in one loop, in place of their jitter, as
    :class:`~stratbench.samplers.multi_jittered.MultiJittered` and
    :class:`~stratbench.samplers.correlated_multi_jittered.CorrelatedMultiJittered` compute
    them with torch.

    Parameters
    ----------
    loop : str
        ``"mj"`` (multi-jittered) or ``"cmj"`` (correlated multi-jittered).
    jitter : torch.Tensor
        float64 or float32 ``(sets, count, dim)`` (any strides): uniform jitter, overwritten.
    start : int
        The first point's index, ``0 <= start`` and ``start + count <= n``.
    n : int
        Points per set, 1 <= n <= 2^32.
    columns, rows : int
        The grid of each pair of axes, ``n <= columns * rows <= 2^32`` cells.
    keys : torch.Tensor
        int64 ``(sets, words)``, at least the words the loop reads for ``dim`` axes.

    Returns
    -------
    torch.Tensor
        ``jitter``, holding the points.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If ``loop`` is unknown, an argument has the wrong dtype, device or shape, the grid
        holds fewer than n or more than 2^32 cells, or the points lie outside ``range(n)``.
    """
    function = f"grid_range({loop!r})"
    _tensor(function, "jitter", jitter, _FLOATS, 3)
    check_grid(function, loop, jitter.shape, start, n, columns, rows, keys)
    points = jitter.numpy()
    (_mj_range if loop == "mj" else _cmj_range)(points, start, n, columns, rows, _uint64(keys),
                                                points, 0, np.zeros(0), np.zeros((0, 0)))
    return jitter


def check_grid(function: str, loop: str, shape: tuple[int, int, int], start: int, n: int,
               columns: int, rows: int, keys: torch.Tensor) -> None:
    """Refuse what the multi-jittered loops cannot run: an unknown loop, keys that are not
    int64 ``(sets, words)`` with the words the loop reads, a grid outside [n, 2^32] cells,
    or points outside ``range(n)``.

    Parameters
    ----------
    function : str
        The caller, for messages.
    loop : str
        ``"mj"`` or ``"cmj"``.
    shape : tuple of int
        ``(sets, count, dim)`` of the points.
    start, n, columns, rows : int
        The first point's index, the points per set and the grid of each pair of axes.
    keys : torch.Tensor
        The sets' key words.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        As described.
    """
    if loop not in _GRID_KEY_WORDS:
        caller = function.partition("(")[0]  # the loop's name is what is wrong
        raise StratbenchValueError(f"{caller}: loop must be one of {sorted(_GRID_KEY_WORDS)}, "
                                   f"got {loop!r}")
    _tensor(function, "keys", keys, _INT64, 2)
    sets, count, dim = shape
    _agrees(function, "keys", keys.shape[0], "sets", sets)
    words = _GRID_KEY_WORDS[loop](dim)
    if keys.shape[1] < words:
        raise StratbenchValueError(f"{function}: keys must hold at least {words} words per set "
                                   f"for {dim} axes, got {keys.shape[1]}")
    check_permuted_range(function, n)
    _integer(function, "columns", columns, 1)
    _integer(function, "rows", rows, 1)
    if not n <= columns * rows <= KENSLER_PERMUTE_MAX_LENGTH:
        raise StratbenchValueError(f"{function}: the grid's columns * rows = {columns * rows} "
                                   f"cells must lie in [n, 2^32] = [{n}, 2^32]")
    _within(function, start, count, n)


@_loop
def _mj_range(jitter, start, n, m, q, keys, like, finish, counts, flat):  # pragma: no cover
    """The multi-jittered loop, computing in ``like``'s dtype and storing as ``finish``
    says: 0 as computed, 1 and 2 in float64, each set finished into ``flat`` (its rows,
    ``(sets, count * dim)``) by :func:`_finished_row` (``counts`` each coordinate's cells,
    flat); returns how many coordinates have no float32 value in their cell."""
    sets, count, dim = jitter.shape
    cells = m * q
    length = np.uint64(n if cells == n else cells)  # what the choice of cells permutes
    um, uq, un = np.uint64(m), np.uint64(q), np.uint64(n)
    work = _scratch(count, 7)
    cell, row, column, x_sub, y_sub, patterns, todo = (
        work[0], work[1], work[2], work[3], work[4], work[5], work[6])
    pattern = np.empty(1, np.uint32)
    typed = _in_points_dtype(like, 4, count)  # column, row and the two sub-strata
    sizes = _in_points_dtype(like, 1, 3)
    sizes[0, 0], sizes[0, 1], sizes[0, 2] = m, q, n
    mf, qf, nf = sizes[0, 0], sizes[0, 1], sizes[0, 2]
    values = np.empty(count * dim, np.float64)  # a set's coordinates, when finishing
    bad = 0
    for s in range(sets):
        word = 0
        for lo in range(0, dim, 2):
            _fill_range(cell, start)
            if lo + 1 == dim:  # a 1D Latin set
                pattern[0] = keys[s, word] & _MASK32
                _permute_array(cell, pattern, un, (keys[s, word + 1] & _MASK32) % un, todo)
                typed[0] = cell
                for i in range(count):
                    v = (jitter[s, i, lo] + typed[0, i]) / nf
                    if finish:
                        values[i * dim + lo] = v
                    else:
                        jitter[s, i, lo] = v
                break
            if lo or cells != n:
                pattern[0] = keys[s, word + 4] & _MASK32
                _permute_array(cell, pattern, length, (keys[s, word + 5] & _MASK32) % length,
                               todo)
            px, py = keys[s, word] & _MASK32, keys[s, word + 1] & _MASK32
            for i in range(count):
                # floor(cell / m) by one float division: exact for cells below 2^53, where
                # cell / m lies 1/m or more below the next integer, beyond its rounding error
                j = np.uint64(np.float64(cell[i]) / m)
                row[i], column[i] = j, cell[i] - j * um
                x_sub[i], y_sub[i] = j, column[i]
                patterns[i] = _mix32(px + column[i] * _GOLDEN_RATIO_32)
            _permute_array(x_sub, patterns, uq, (keys[s, word + 2] & _MASK32) % uq, todo)
            for i in range(count):
                patterns[i] = _mix32(py + row[i] * _GOLDEN_RATIO_32)
            _permute_array(y_sub, patterns, um, (keys[s, word + 3] & _MASK32) % um, todo)
            typed[0], typed[1], typed[2], typed[3] = column, row, x_sub, y_sub
            for i in range(count):
                x = (typed[0, i] + (typed[2, i] + jitter[s, i, lo]) / qf) / mf
                y = (typed[1, i] + (typed[3, i] + jitter[s, i, lo + 1]) / mf) / qf
                if finish:
                    values[i * dim + lo], values[i * dim + lo + 1] = x, y
                else:
                    jitter[s, i, lo], jitter[s, i, lo + 1] = x, y
            word += _MJ_PAIR_WORDS
        if finish:
            bad += _finished_row(values, counts, finish, flat[s])
    return bad


@_loop
def _cmj_range(jitter, start, n, m, q, keys, like, finish, counts, flat):  # pragma: no cover
    """The correlated multi-jittered loop, computing in ``like``'s dtype and storing as
    ``finish`` says: 0 as computed, 1 and 2 in float64, each set finished into ``flat``
    (its rows, ``(sets, count * dim)``) by :func:`_finished_row` (``counts`` each
    coordinate's cells, flat); returns how many coordinates have no float32 value in their
    cell."""
    sets, count, dim = jitter.shape
    cells = m * q
    length = np.uint64(n if cells == n else cells)  # what the pairs' cell order permutes
    um, uq, un = np.uint64(m), np.uint64(q), np.uint64(n)
    work = _scratch(count, 2)
    cell, todo = work[0], work[1]
    tables = _scratch(max(m, q), 3)
    sx, sy, table_todo = tables[0, :m], tables[1, :q], tables[2]
    pattern = np.empty(1, np.uint32)
    typed = _in_points_dtype(like, 3, max(count, m, q))  # cells, then the tables
    factors = _in_points_dtype(like, 1, 4)
    factors[0, 0], factors[0, 1], factors[0, 2], factors[0, 3] = 1.0 / (m * q), 1.0 / m, 1.0 / q, n
    scale, across, down, nf = factors[0, 0], factors[0, 1], factors[0, 2], factors[0, 3]
    values = np.empty(count * dim, np.float64)  # a set's coordinates, when finishing
    bad = 0
    for s in range(sets):
        for lo in range(0, dim, 2):
            word = _CMJ_BLOCK_WORDS * (lo // 2)  # the pattern, the cell shuffle and its rotation
            p = keys[s, word] & _MASK32
            shuffle, turn = keys[s, word + 1] & _MASK32, keys[s, word + 2] & _MASK32
            _fill_range(cell, start)
            if lo + 1 == dim:  # a 1D Latin set: (pi(i) + u) / n, rotated independently
                pattern[0] = p
                _permute_array(cell, pattern, un, shuffle % un, todo)
                typed[0, :count] = cell
                for i in range(count):
                    v = (jitter[s, i, lo] + typed[0, i]) / nf
                    if finish:
                        values[i * dim + lo] = v
                    else:
                        jitter[s, i, lo] = v
                break
            if lo or cells != n:
                pattern[0] = shuffle
                _permute_array(cell, pattern, length, turn % length, todo)
            for table, size, multiplier in ((sx, um, _CMJ_MULTIPLIERS[0]),
                                            (sy, uq, _CMJ_MULTIPLIERS[1])):
                pattern[0] = (p * multiplier) & _MASK32
                _fill_range(table, 0)
                _permute_array(table, pattern, size, np.uint64(pattern[0]) % size, table_todo)
            typed[1, :m], typed[2, :q] = sx, sy
            for i in range(count):
                # floor(cell / m) by one float division: exact for cells below 2^53, where
                # cell / m lies 1/m or more below the next integer, beyond its rounding error
                row = np.uint64(np.float64(cell[i]) / m)
                column = np.uint64(cell[i]) - row * um
                typed[0, 0], typed[0, 1] = column, row  # the indices in the points' dtype
                x = (jitter[s, i, lo] + typed[2, row]) * scale + typed[0, 0] * across
                y = (jitter[s, i, lo + 1] + typed[1, column]) * scale + typed[0, 1] * down
                if finish:
                    values[i * dim + lo], values[i * dim + lo + 1] = x, y
                else:
                    jitter[s, i, lo], jitter[s, i, lo + 1] = x, y
        if finish:
            bad += _finished_row(values, counts, finish, flat[s])
    return bad


@_inlined
def _scratch(count, arrays):  # pragma: no cover - compiled
    """``arrays`` uint32 work arrays of ``count`` entries, as the rows of one allocation."""
    return np.empty((arrays, count), np.uint32)


@_inlined
def _fill_range(values, start):  # pragma: no cover - compiled
    for i in range(values.shape[0]):
        values[i] = start + i


@_inlined
def _mix32(x):  # pragma: no cover - compiled
    """MurmurHash3's ``fmix32`` of the low 32 bits of ``x``."""
    x &= _MASK32
    x ^= x >> _FMIX32_SHIFTS[0]
    x = (x * _FMIX32_MULTIPLIERS[0]) & _MASK32
    x ^= x >> _FMIX32_SHIFTS[1]
    x = (x * _FMIX32_MULTIPLIERS[1]) & _MASK32
    return x ^ (x >> _FMIX32_SHIFTS[2])


# ------------------------------------------------------------------------ Kensler's permute
def kensler_permute(i: torch.Tensor, length: int, pattern: torch.Tensor,
                    offset: torch.Tensor) -> torch.Tensor:
    """:func:`~stratbench.samplers.permutations.kensler_permute` in one loop.

    Parameters
    ----------
    i : torch.Tensor
        int64 indices in ``range(length)``.
    length : int
        The length of the permuted range, 1 <= length <= 2^32.
    pattern : torch.Tensor
        int64 32-bit words, the permutation of each entry.
    offset : torch.Tensor
        int64 32-bit words whose residue rotates the result (the pattern itself, or the
        rotation).

    Returns
    -------
    torch.Tensor
        int64 of the broadcast shape of ``i``, ``pattern`` and ``offset`` (which broadcast
        against each other, at most 3 axes).

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If an argument is not an int64 CPU tensor of at most 3 axes, ``length`` lies outside
        [1, 2^32], or an entry of ``i`` outside ``range(length)``.
    """
    for name, value in (("i", i), ("pattern", pattern), ("offset", offset)):
        _tensor("kensler_permute", name, value, _INT64)
        if value.dim() > 3:
            raise StratbenchValueError(f"kensler_permute: {name} must have at most 3 axes, got "
                                       f"shape {tuple(value.shape)}")
    check_permuted_range("kensler_permute", length, i)
    i, pattern, offset = torch.broadcast_tensors(i, pattern, offset)
    shape = i.shape
    while i.dim() < 3:
        i, pattern, offset = i.unsqueeze(0), pattern.unsqueeze(0), offset.unsqueeze(0)
    out = torch.empty(i.shape, dtype=torch.int64)
    _kensler(_uint64(i), np.uint64(length), _uint64(pattern), _uint64(offset), _uint64(out))
    return out.view(shape)


@_loop
def _kensler(i, length, pattern, offset, out):  # pragma: no cover - compiled
    a, b, c = out.shape
    work = _scratch(c, 3)
    values, patterns, todo = work[0], work[1], work[2]
    for x in range(a):
        for y in range(b):
            for z in range(c):
                values[z], patterns[z] = i[x, y, z] & _MASK32, pattern[x, y, z] & _MASK32
            # (v + o) % length = (v + o % length) % length: o % length once per run of
            # equal offsets
            first = 0
            for z in range(1, c + 1):
                if z == c or offset[x, y, z] != offset[x, y, first]:
                    shift = (offset[x, y, first] & _MASK32) % length
                    _permute_array(values[first:z], patterns[first:z], length, shift, todo)
                    first = z
            for z in range(c):
                out[x, y, z] = values[z]


@_loop
def _permute_array(values, patterns, length, shift, todo):  # pragma: no cover - compiled
    """In place: ``values[k]`` becomes ``(hash_p(values[k]) + shift) mod length`` with
    ``p = patterns[k]`` (or ``patterns[0]`` for every entry when it has one), each hash
    walked until it lies in range(length) (Kensler's cycle walking; never for power-of-two
    lengths), ``shift < length``; uint32 arrays. The first hash of every entry is one
    branch-free pass that vectorizes; the entries still outside the range are listed in
    ``todo`` and rehashed, list by shorter list, rather than each in a loop of its own whose
    exit the CPU cannot predict."""
    count = values.shape[0]
    w = _mask(length)
    w32 = np.uint32(w)
    step = 1 if patterns.shape[0] > 1 else 0  # entry k's pattern is patterns[k * step]
    if step:
        for k in range(count):
            values[k] = _kensler_hash(values[k], patterns[k], w32)
    else:
        p = patterns[0]
        for k in range(count):
            values[k] = _kensler_hash(values[k], p, w32)
    if w + _ONE != length:
        pending = 0
        for k in range(count):
            todo[pending] = k
            pending += values[k] >= length
        while pending:
            kept = 0
            for t in range(pending):
                k = todo[t]
                v = _kensler_hash(values[k], patterns[k * step], w32)
                values[k] = v
                todo[kept] = k
                kept += v >= length
            pending = kept
    for k in range(count):
        v = np.uint64(values[k]) + shift
        values[k] = v - length if v >= length else v


@_inlined
def _mask(length):  # pragma: no cover - compiled
    """The lowest all-ones word at least ``length - 1``: the power-of-two range the hash of
    Kensler's permute works in (each shift ORs the highest set bit further down)."""
    w = length - _ONE
    for shift in (1, 2, 4, 8, 16):
        w |= w >> np.uint64(shift)
    return w


@_inlined
def _kensler_hash(v, p, w):  # pragma: no cover - compiled
    """One round of the hash of Kensler's permute, in uint32 throughout (so that it
    vectorizes on 32-bit lanes): ``v``, ``p`` and ``w`` are uint32."""
    multiply, pattern_shift = _KENSLER_MULTIPLIERS, _KENSLER_PATTERN_SHIFTS
    xorshift = _KENSLER_XORSHIFTS
    v = np.uint32(v ^ p)
    v = np.uint32(v * multiply[0])
    v = np.uint32(v ^ (p >> pattern_shift[0]))
    v = np.uint32(v ^ ((v & w) >> xorshift[0]))
    v = np.uint32(v ^ (p >> pattern_shift[1]))
    v = np.uint32(v * multiply[1])
    v = np.uint32(v ^ (p >> pattern_shift[2]))
    v = np.uint32(v ^ ((v & w) >> xorshift[1]))
    v = np.uint32(v * np.uint32((p >> pattern_shift[3]) | _ODD))
    v = np.uint32(v * multiply[2])
    v = np.uint32(v ^ ((v & w) >> xorshift[2]))
    v = np.uint32(v * multiply[3])
    v = np.uint32(v ^ ((v & w) >> xorshift[3]))
    v = np.uint32(v * multiply[4])
    v = np.uint32(v ^ ((v & w) >> xorshift[4]))
    v = np.uint32(v * multiply[5])
    v = np.uint32(v & w)
    return np.uint32(v ^ (v >> xorshift[5]))


# ----------------------------------------------------------------------- Gray-code nets
def gray_unit(columns: torch.Tensor, first: torch.Tensor, start: int, count: int,
              digits: int, offset: float = 0.0) -> torch.Tensor:
    """Points ``[start, start + count)`` of a digital net as float64 ``word * 2^-digits (+
    offset)``, the words those of :func:`~stratbench.samplers.digital.index_words`, each
    already the integer of its kept digits.

    Point i + 1 is point i XOR the column of the lowest set bit of i + 1 (Gray code), so the
    loop keeps one word per dimension and writes each point once, starting from ``first``.

    Parameters
    ----------
    columns : torch.Tensor
        int64 ``(1 or sets, dim, m)``: the generator columns, in [0, 2^digits).
    first : torch.Tensor
        int64 ``(sets, dim)``: point ``start``, in [0, 2^digits).
    start : int
        The first point's index, ``0 <= start`` and ``start + count <= 2^m``.
    count : int
        Points per set, ``count >= 0``.
    digits : int
        Digits of each word, 1 <= digits <= 63.
    offset : float
        Added to every coordinate.

    Returns
    -------
    torch.Tensor
        float64 ``(sets, count, dim)``.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If an argument has the wrong dtype, device or shape, a word has more than ``digits``
        digits, or the points lie outside the net's 2^m.
    """
    _gray_arguments("gray_unit", columns, first, start, count)
    _integer("gray_unit", "digits", digits, 1, 63)
    for name, words in (("columns", columns), ("first", first)):
        if words.numel() and not (0 <= int(words.min()) and int(words.max()) < 1 << digits):
            raise StratbenchValueError(f"gray_unit: {name} must hold words in [0, 2^{digits})")
    return _gray(columns, first, start, count, _PLAIN, digits=digits, offset=offset)


def gray_owen_unit(columns: torch.Tensor, first: torch.Tensor, start: int, count: int,
                   table: torch.Tensor) -> torch.Tensor:
    """:func:`gray_unit`'s points under Owen's scramble by ``table`` (as :func:`owen_words`),
    53 digits.

    Parameters
    ----------
    columns : torch.Tensor
        int64 ``(1 or sets, dim, m)``: the generator columns.
    first : torch.Tensor
        int64 ``(sets, dim)``: point ``start``, unscrambled.
    start : int
        The first point's index, ``0 <= start`` and ``start + count <= 2^m``.
    count : int
        Points per set, ``count >= 0``.
    table : torch.Tensor
        int64 ``(sets, 2^T, dim)`` from :func:`owen_table`, m <= T (any strides).

    Returns
    -------
    torch.Tensor
        float64 ``(sets, count, dim)``.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If an argument has the wrong dtype, device or shape, the table is shallower than m,
        or the points lie outside the net's 2^m.
    """
    sets, dim, m = _gray_arguments("gray_owen_unit", columns, first, start, count)
    _table_shift("gray_owen_unit", table)
    _agrees("gray_owen_unit", "table", table.shape[0], "sets", sets)
    _agrees("gray_owen_unit", "table", table.shape[2], "dims", dim)
    if m > _depth(table.shape[1]):
        raise StratbenchValueError(f"gray_owen_unit: table must hold 2^T entries, T >= m = "
                                   f"{m}, got T = {_depth(table.shape[1])}")
    return _gray(columns, first, start, count, _OWEN, table=table)


def gray_fast_owen_unit(columns: torch.Tensor, first: torch.Tensor, start: int, count: int,
                        seeds: torch.Tensor, keys: torch.Tensor, digits: int) -> torch.Tensor:
    """:func:`gray_unit`'s points of bit-reversed 32-digit columns under
    :func:`~stratbench.samplers.digital.fast_owen_scramble`'s hash and fill.

    Parameters
    ----------
    columns : torch.Tensor
        int64 ``(1 or sets, dim, m)``: the bit-reversed generator columns.
    first : torch.Tensor
        int64 ``(sets, dim)``: point ``start``, bit-reversed and unscrambled.
    start : int
        The first point's index, ``0 <= start`` and ``start + count <= 2^m``.
    count : int
        Points per set, ``count >= 0``.
    seeds, keys : torch.Tensor
        int64 ``(sets, dim)``: the Laine-Karras seeds (low 32 bits used) and the fill's keys.
    digits : int
        The scrambled words' top digits kept, 32 <= digits <= 63.

    Returns
    -------
    torch.Tensor
        float64 ``(sets, count, dim)``.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If an argument has the wrong dtype, device or shape, ``digits`` lies outside
        [32, 63], or the points lie outside the net's 2^m.

    References
    ----------
    B. Burley, "Practical Hash-based Owen Scrambling", Journal of Computer Graphics
    Techniques 9(4), 2020.
    """
    sets, dim, _ = _gray_arguments("gray_fast_owen_unit", columns, first, start, count)
    for name, words in (("seeds", seeds), ("keys", keys)):
        _tensor("gray_fast_owen_unit", name, words, _INT64, 2)
        if tuple(words.shape) != (sets, dim):
            raise StratbenchValueError(f"gray_fast_owen_unit: {name} must have shape "
                                       f"{(sets, dim)} (sets, dim), got {tuple(words.shape)}")
    _integer("gray_fast_owen_unit", "digits", digits, 32, 63)
    return _gray(columns, first, start, count, _HASHED, seeds=seeds, keys=keys, digits=digits)


def _gray_arguments(function: str, columns, first, start, count) -> tuple[int, int, int]:
    """Refuse what the Gray-code loop cannot take; else ``(sets, dim, m)``. Every index it
    steps to, start + 1 ... start + count - 1, must be positive (the lowest set bit of 0 is
    never found) and below 2^m (its column must exist)."""
    _tensor(function, "columns", columns, _INT64, 3)
    _tensor(function, "first", first, _INT64, 2)
    sets, dim = first.shape
    _agrees(function, "columns", columns.shape[0], "sets", {1, sets})
    _agrees(function, "columns", columns.shape[1], "dims", dim)
    m = columns.shape[2]
    _integer(function, "count", count, 0)
    _within(function, start, count, 1 << m, f"the net's 2^m, m = {m}")
    return sets, dim, m


_NO_WORDS = torch.zeros(1, 1, 1, dtype=torch.int64)


def _gray(columns, first, start, count, kind, table=None, seeds=None, keys=None,
          digits=53, offset=0.0) -> torch.Tensor:
    """Run the Gray-code loop of ``kind``; the arguments another kind needs are stand-ins."""
    sets, dim = first.shape
    out = torch.empty(sets, count, dim, dtype=torch.float64)
    down = np.uint64(64 - _depth(table.shape[1])) if kind == _OWEN else np.uint64(0)
    table = _NO_WORDS if table is None else table
    seeds = _NO_WORDS[0] if seeds is None else seeds
    keys = _NO_WORDS[0] if keys is None else keys
    _gray_points(_by_column(columns), _uint64(first), start, kind, _uint64(table), down,
                 _uint64(seeds), _uint64(keys), np.uint64(digits), 2.0**-digits, offset,
                 out.numpy())
    return out


def _by_column(columns: torch.Tensor) -> np.ndarray:
    """Generator columns ``(sets, dim, m)`` as uint64 ``(sets, m, dim)``, contiguous: the
    Gray-code loops XOR one column's dims at a time."""
    return _uint64(columns.transpose(1, 2).contiguous())


@_inlined
def _unit(word, scale):  # pragma: no cover - compiled
    """A word below 2^63 as float64 times ``scale`` (the signed conversion is one
    instruction, the unsigned one several)."""
    return float(np.int64(word)) * scale


@_inlined
def _lowest_set_bit(i):  # pragma: no cover - compiled
    """The index of the lowest set bit of ``i``, which must not be 0 (the loop would not end):
    every caller's wrapper keeps its indices positive."""
    bit = 0
    while not (i >> bit) & 1:
        bit += 1
    return bit


@_inlined
def _gray_step(words, columns, c, index):  # pragma: no cover - compiled
    """Advance ``words`` (one per dimension) from point index - 1 to point index; ``columns``
    ``(1 or sets, m, dim)``, the dims of a column contiguous."""
    column = columns[c, _lowest_set_bit(index)]
    for d in range(words.shape[0]):
        words[d] ^= column[d]


#: what the Gray-code loop makes of each word: its integer, Owen's flip by the table, or the
#: Laine-Karras hash of a bit-reversed word
_PLAIN, _OWEN, _HASHED = 0, 1, 2


@_loop
def _gray_points(columns, first, start, kind, table, down, seeds, keys, digits, scale, offset,
                 out):  # pragma: no cover - compiled
    sets, count, dim = out.shape
    shared = columns.shape[0] == 1
    drop = _WORD - digits
    words = np.empty(dim, np.uint64)
    for s in range(sets):
        c = 0 if shared else s
        words[:] = first[s]
        for i in range(count):
            if i:
                _gray_step(words, columns, c, start + i)
            for d in range(dim):
                w = words[d]
                if kind == _OWEN:
                    w = (w ^ table[s, w >> down, d]) >> drop
                elif kind == _HASHED:
                    w = _fast_owen_word(w, seeds[s, d], keys[s, d], digits)
                out[s, i, d] = _unit(w, scale)
            if offset != 0.0:
                for d in range(dim):
                    out[s, i, d] += offset


@_inlined
def _fast_owen_word(word, seed, key, digits):  # pragma: no cover - compiled
    """The Laine-Karras hash of one bit-reversed 32-digit word, reversed back, with its
    multiplicative fill: the integer of its top ``digits`` digits."""
    x = (word + seed) & _MASK32
    x ^= (x * _LAINE_KARRAS[0]) & _MASK32
    x ^= (x * _LAINE_KARRAS[1]) & _MASK32
    x ^= (x * _LAINE_KARRAS[2]) & _MASK32
    x ^= (x * _LAINE_KARRAS[3]) & _MASK32
    shifts, masks = _REVERSAL_SHIFTS, _REVERSAL_MASKS
    x = ((x >> shifts[0]) & masks[0]) | ((x & masks[0]) << shifts[0])
    x = ((x >> shifts[1]) & masks[1]) | ((x & masks[1]) << shifts[1])
    x = ((x >> shifts[2]) & masks[2]) | ((x & masks[2]) << shifts[2])
    x = ((x >> shifts[3]) & masks[3]) | ((x & masks[3]) << shifts[3])
    x = ((x >> shifts[4]) & masks[4]) | ((x & masks[4]) << shifts[4])
    low = _ZERO
    if digits > _HALF_WORD:  # digits = 32 keeps no fill
        low = ((key ^ x) * _GOLDEN_RATIO_64) >> (_WORD + _HALF_WORD - digits)
    return (x << (digits - _HALF_WORD)) | low


# -------------------------------------------------------------------- Halton's digit tables
def digit_table_sums(tables: list, wheres: list, tail: torch.Tensor,
                     out: torch.Tensor) -> torch.Tensor:
    """One dimension of Halton's digit-permutation sums in one loop: point i's value is
    ``tables[0][s, wheres[0][i]] + tables[1][s, wheres[1][i]] + ... + tail[s, 0]``, added in
    that order as the torch look-ups add them. The tables, at most a few thousand entries
    each, are laid end to end.

    Parameters
    ----------
    tables : list of torch.Tensor
        float64 ``(sets, size_c)``, one or more.
    wheres : list of torch.Tensor
        int64 ``(count,)``, one per table, each entry in ``range(size_c)``.
    tail : torch.Tensor
        float64 ``(sets, 1)``, added last.
    out : torch.Tensor
        float64 ``(sets, count)`` (any strides), overwritten.

    Returns
    -------
    torch.Tensor
        ``out``.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If an argument has the wrong dtype, device or shape, the lists differ in length or
        are empty, or a position lies outside its table.
    """
    function = "digit_table_sums"
    if not tables or len(tables) != len(wheres):
        raise StratbenchValueError(f"{function}: tables and wheres must be equally long and "
                                   f"not empty, got {len(tables)} and {len(wheres)}")
    _tensor(function, "out", out, _FLOAT64, 2)
    _tensor(function, "tail", tail, _FLOAT64, 2)
    sets, count = out.shape
    if tuple(tail.shape) != (sets, 1):
        raise StratbenchValueError(f"{function}: tail must have shape {(sets, 1)}, got "
                                   f"{tuple(tail.shape)}")
    for c, (table, where) in enumerate(zip(tables, wheres)):
        _tensor(function, f"tables[{c}]", table, _FLOAT64, 2)
        _tensor(function, f"wheres[{c}]", where, _INT64, 1)
        _agrees(function, f"tables[{c}]", table.shape[0], "sets", sets)
        _agrees(function, f"wheres[{c}]", where.shape[0], "entries", count)
    sizes = torch.tensor([t.shape[1] for t in tables], dtype=torch.int64)
    where = torch.stack(wheres)
    if count:
        low, high = where.aminmax(dim=1)
        if bool((low < 0).any() | (high >= sizes).any()):
            raise StratbenchValueError(f"{function}: each wheres[c] must lie in "
                                       f"range(tables[c].shape[1]) = {sizes.tolist()}")
    flat = torch.cat(tables, dim=1)
    where += (sizes.cumsum(0) - sizes)[:, None]  # each table's offset in the flat one
    _digit_table_sums(flat.numpy(), where.numpy(), tail.numpy(), out.numpy())
    return out


@_loop
def _digit_table_sums(flat, where, tail, out):  # pragma: no cover - compiled
    sets, count = out.shape
    for s in range(sets):
        for i in range(count):
            value = flat[s, where[0, i]]
            for c in range(1, where.shape[0]):
                value += flat[s, where[c, i]]
            out[s, i] = value + tail[s, 0]
