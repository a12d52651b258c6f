"""Digital nets in base 2 on 64-bit words: index-wise construction, scrambles, keyed hashes.

A coordinate is an int64 *word* read as an unsigned binary fraction: digit k (k = 0 the most
significant, worth 2^-(k+1)) is bit 63 - k. :func:`to_unit` keeps the top :data:`DIGITS` = 53
digits, the resolution of float64 on [1/2, 1). Arithmetic wraps modulo 2^64 (torch's int64),
and every right shift is made logical by masking, so the words behave as uint64.

Randomness enters in two ways only: a few words per set from that set's ``torch.Generator``
(scramble matrices, shifts, keys), and keyed hashes of those keys (:func:`mix64`), so that
every point of a set is a function of its index and the set's words alone: points
``[start, stop)`` are built without the others (:func:`index_words`).
"""

from __future__ import annotations

import torch

from ..core.errors import StratbenchValueError
from ..core.hash_constants import (BIT_REVERSAL_STAGES, GOLDEN_RATIO_64, LAINE_KARRAS_MULTIPLIERS,
                                   SPLITMIX64_MULTIPLIERS, SPLITMIX64_SHIFTS)
from . import compiled, in_place
from .words32 import from_int32, int32_word, to_int32

#: digits of a float64 coordinate in [0, 1)
DIGITS = 53
#: bits of a word
WORD = 64


def int64_word(word: int) -> int:
    """The int64 with the bits of a 64-bit word (how torch's int64 holds a uint64).

    Parameters
    ----------
    word : int
        A word in [0, 2^64).

    Returns
    -------
    int
        ``word`` read as a signed 64-bit int, in [-2^63, 2^63).

    Examples
    --------
    >>> int64_word(2**64 - 1), int64_word(7)
    (-1, 7)
    """
    return word - (1 << WORD) if word >> (WORD - 1) else word


_SPLITMIX64_MULTIPLIERS = tuple(int64_word(c) for c in SPLITMIX64_MULTIPLIERS)
_GOLDEN_RATIO_64 = int64_word(GOLDEN_RATIO_64)


def point_range(name: str, n: int, start: int, stop: int | None) -> int:
    """The end of a range of points, once ``0 <= start <= stop <= n`` holds; the compiled
    loops do no bounds checks of their own, so a range past the set is refused here.

    Parameters
    ----------
    name : str
        The layout's name, for the message.
    n : int
        Points per set.
    start : int
        The range's first point.
    stop : int or None
        One past its last point (None: n).

    Returns
    -------
    int
        ``stop``, n when None.

    Raises
    ------
    StratbenchValueError
        If ``start`` or ``stop`` is no int or ``0 <= start <= stop <= n`` fails.
    """
    stop = n if stop is None else stop
    if not (isinstance(start, int) and isinstance(stop, int) and 0 <= start <= stop <= n):
        raise StratbenchValueError(
            f"{name}: points need 0 <= start <= stop <= n={n}, got start={start!r}, stop={stop!r}")
    return stop


def logical_shift_right(words: torch.Tensor, shift: int) -> torch.Tensor:
    """``words >> shift`` with zeros shifted in (uint64 semantics).

    Parameters
    ----------
    words : torch.Tensor
        int64 words.
    shift : int
        0 <= shift < 64.

    Returns
    -------
    torch.Tensor
        int64 of the same shape (``words`` itself when ``shift`` is 0).
    """
    if shift == 0:
        return words
    return (words >> shift) & ((1 << (WORD - shift)) - 1)


def digit_bit(k: int) -> int:
    """The int64 word with only digit k (bit 63 - k) set.

    Parameters
    ----------
    k : int
        A digit, 0 <= k < 64 (0 the most significant).

    Returns
    -------
    int
        The int64 value of that word.

    Examples
    --------
    >>> digit_bit(0) == -(2**63), digit_bit(63)
    (True, 1)
    """
    return -(1 << 63) if k == 0 else 1 << (WORD - 1 - k)


def high_mask(digits: int) -> int:
    """The int64 word whose top ``digits`` digits are 1 and the rest 0.

    Parameters
    ----------
    digits : int
        How many leading digits are set (0 or fewer: none; 64 or more: all).

    Returns
    -------
    int
        The int64 value of that word.
    """
    if digits <= 0:
        return 0
    return -(1 << (WORD - digits)) if digits < WORD else -1


def mix64(z: torch.Tensor) -> torch.Tensor:
    """The splitmix64 finaliser (Steele, Lea and Flood 2014) on int64 words, elementwise.

    A bijection of 64-bit words whose output bits each depend on every input bit; used as a
    keyed pseudo-random function ``mix64(key ^ mix64(counter))``.

    Parameters
    ----------
    z : torch.Tensor
        int64 words (read as uint64).

    Returns
    -------
    torch.Tensor
        int64 of the same shape: :func:`~stratbench.core.streams.splitmix64` of ``z`` minus
        its golden-ratio increment, wrapped to int64.

    References
    ----------
    G. L. Steele, D. Lea and C. H. Flood, "Fast splittable pseudorandom number generators",
    OOPSLA 2014.
    """
    (first, second), (s0, s1, s2) = _SPLITMIX64_MULTIPLIERS, SPLITMIX64_SHIFTS
    z = z ^ logical_shift_right(z, s0)
    z = z * first
    z ^= logical_shift_right(z, s1)
    z *= second
    z ^= logical_shift_right(z, s2)
    return z


def random_words(generators: list[torch.Generator], *shape: int) -> torch.Tensor:
    """Uniform 64-bit words, one ``random_`` call per generator: every digit 0 ... 63 uniform
    and independent (the full int64 range: a seed or key read from any bits of a word is
    uniform).

    Parameters
    ----------
    generators : list of torch.Generator
        One per set.
    *shape : int
        The shape of each set's words.

    Returns
    -------
    torch.Tensor
        int64 ``(len(generators), *shape)``, block k from ``generators[k]``.
    """
    out = torch.empty(len(generators), *shape, dtype=torch.int64)
    for row, generator in zip(out, generators):
        row.random_(-(2**63), None, generator=generator)
    return out


def to_unit(words: torch.Tensor, digits: int = DIGITS) -> torch.Tensor:
    """The top ``digits`` digits of each word as float64 in [0, 1) (exact).

    Parameters
    ----------
    words : torch.Tensor
        int64 words.
    digits : int
        Digits kept, at most 53 for an exact float64.

    Returns
    -------
    torch.Tensor
        float64 of the same shape.

    Examples
    --------
    >>> import torch
    >>> to_unit(torch.tensor([digit_bit(0), digit_bit(1) | digit_bit(2)])).tolist()
    [0.5, 0.375]
    """
    return integers_to_unit(logical_shift_right(words, WORD - digits), digits)


def integers_to_unit(values: torch.Tensor, digits: int = DIGITS) -> torch.Tensor:
    """Words already shifted down to their top ``digits`` digits (integers in
    [0, 2^digits)) as float64 in [0, 1) (exact). A logical shift commutes with XOR, so a
    net built from shifted columns and shift gives these integers directly, two passes over
    the points fewer than :func:`to_unit`.

    Parameters
    ----------
    values : torch.Tensor
        int64 integers in [0, 2^digits).
    digits : int
        Their digits, at most 53 for an exact float64.

    Returns
    -------
    torch.Tensor
        float64 ``values * 2^-digits``.
    """
    return values.to(torch.float64).mul_(2.0**-digits)


def index_words(columns: torch.Tensor, start: int, stop: int,
                base: torch.Tensor | None = None) -> torch.Tensor:
    """Points ``[start, stop)`` of a digital net in Gray-code order (as scipy and torch order
    Sobol' points): word(i) = base XOR (XOR of columns[j] over the set bits j of
    g(i) = i XOR (i >> 1)). Every aligned block of 2^k indices holds the same points as in
    natural order, so each power-of-two prefix is the same set.

    An aligned block of 2^k points is its first point, formed directly from its index
    (g(a + r) = g(a) XOR g(r) for r < 2^k when 2^k divides a), XOR the words of r < 2^k,
    which split the same way (:func:`_gray_block`), so no point outside ``[start, stop)`` is
    computed and the block is written in one pass.

    Parameters
    ----------
    columns : torch.Tensor
        int64 ``(sets, dim, m)``: the generator matrices' columns as words (``sets`` may be 1
        and broadcast against ``base``).
    start, stop : int
        Index range, ``0 <= start < stop <= 2^m``.
    base : torch.Tensor, optional
        int64 ``(sets, dim)`` XORed into every point (a digital shift).

    Returns
    -------
    torch.Tensor
        int64 ``(sets, stop - start, dim)``.
    """
    sets, dim, m = columns.shape
    if base is not None:
        sets = max(sets, base.shape[0])
    out = torch.empty(sets, stop - start, dim, dtype=torch.int64)
    position = start
    while position < stop:
        low = (position & -position).bit_length() - 1 if position else m
        k = min(low, (stop - position).bit_length() - 1)
        first = gray_word(columns, position, base, sets)
        _gray_block(columns, k, first, out[:, position - start : position - start + (1 << k)])
        position += 1 << k
    return out


def gray_word(columns: torch.Tensor, index: int, base: torch.Tensor | None = None,
              sets: int | None = None) -> torch.Tensor:
    """Point ``index`` of the net of :func:`index_words`, formed from its index alone.

    Parameters
    ----------
    columns : torch.Tensor
        int64 ``(1 or sets, dim, m)`` generator columns.
    index : int
        The point's index, below 2^m.
    base : torch.Tensor, optional
        int64 ``(1 or sets, dim)`` XORed into the point (a digital shift).
    sets : int, optional
        Sets in the result (default: the columns').

    Returns
    -------
    torch.Tensor
        int64 ``(sets, dim)``.
    """
    sets = columns.shape[0] if sets is None else sets
    word = torch.zeros(sets, columns.shape[1], dtype=torch.int64) if base is None else \
        base.expand(sets, -1).clone()
    gray = index ^ (index >> 1)
    for j in range(gray.bit_length()):
        if gray >> j & 1:
            word ^= columns[:, :, j]
    return word


def words_at(columns: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """Points ``index`` of the net of :func:`index_words`, each formed from its own index,
    one pass per index digit.

    Parameters
    ----------
    columns : torch.Tensor
        int64 ``(1, dim, m)`` generator columns.
    index : torch.Tensor
        int64 ``(sets, count)``, any indices below 2^m.

    Returns
    -------
    torch.Tensor
        int64 ``(sets, count, dim)``.
    """
    gray = (index ^ (index >> 1)).unsqueeze(-1)
    out = torch.zeros(*index.shape, columns.shape[1], dtype=torch.int64, device=index.device)
    for j in range(columns.shape[2]):
        out ^= columns[:, None, :, j] * ((gray >> j) & 1)
    return out


def _gray_block(columns: torch.Tensor, k: int, first: torch.Tensor, out: torch.Tensor) -> None:
    """``out[:, r] = first ^ word(g(r))`` for r < 2^k, word(g) the XOR of the columns at the
    set bits of g.

    With r = hi * 2^h + lo = (hi * 2^h) XOR lo (lo < 2^h), and g and the word both linear
    over XOR, word(g(r)) = word(g(hi * 2^h)) XOR word(g(lo)): the block is the outer XOR of
    a table over lo (Gray order, by doubling: the second half is the first reversed, XOR
    column j) and one over hi (natural order, by doubling with the words of g(2^(h+b)) =
    columns h+b and h+b-1), the first point folded into the hi table.
    """
    sets, dim = first.shape
    h = k // 2
    low = torch.empty(columns.shape[0], 1 << h, dim, dtype=torch.int64)
    low[:, 0] = 0
    for j in range(h):
        half = 1 << j
        torch.bitwise_xor(low[:, :half].flip(1), columns[:, None, :, j], out=low[:, half:2 * half])
    high = torch.empty(sets, 1 << (k - h), dim, dtype=torch.int64)
    high[:, 0] = first
    for b in range(k - h):
        step = columns[:, :, h + b] ^ columns[:, :, h + b - 1] if h + b else columns[:, :, 0]
        half = 1 << b
        torch.bitwise_xor(high[:, :half], step[:, None, :], out=high[:, half:2 * half])
    torch.bitwise_xor(high[:, :, None], low[:, None], out=out.view(sets, 1 << (k - h), 1 << h, dim))


_DIGIT_SHIFTS = torch.arange(WORD - 1, -1, -1, dtype=torch.int64)  # digit k sits at bit 63 - k


def linear_scramble_columns(columns: torch.Tensor, words: torch.Tensor, index_digits: int) -> torch.Tensor:
    """Matoušek's linear matrix scramble of generator columns, one matrix per set and dim.

    The matrix is unit lower-triangular over GF(2) with DIGITS rows and ``index_digits``
    columns: column q has its diagonal digit q set and uniform random digits q+1 ... 52 (rows
    past ``index_digits`` are all random), so the scrambled column is the XOR of the matrix
    columns picked by the digits of the original column. It keeps every (t, m, s)-net
    property and maps ``index_digits`` digits onto all 53 output digits.

    Parameters
    ----------
    columns : torch.Tensor
        int64 ``(dim, m)`` words with digits only in the top ``index_digits``.
    words : torch.Tensor
        int64 ``(sets, dim, index_digits)`` uniform random words (the matrix columns).
    index_digits : int
        Digits of an index the columns hold (the matrices' columns).

    Returns
    -------
    torch.Tensor
        int64 ``(sets, dim, m)``.

    References
    ----------
    J. Matoušek, "On the L2-discrepancy for anchored boxes", Journal of Complexity 14(4),
    1998.
    """
    below = torch.tensor([(1 << (WORD - 1 - q)) - 1 for q in range(index_digits)], dtype=torch.int64)
    diagonal = torch.tensor([digit_bit(q) for q in range(index_digits)], dtype=torch.int64)
    matrix = (words & below & high_mask(DIGITS)) | diagonal  # (sets, dim, q): column q's word
    if compiled.enabled(columns, matrix):  # one compiled loop, the same words
        return in_place.picked_xor(columns, matrix, _DIGIT_SHIFTS[:index_digits])
    # over GF(2) the scrambled column j is the XOR of the matrix columns q whose digit q is set
    # in column j: masked matrix columns XOR-reduced, _FOLD index digits at a time (the
    # temporaries stay _FOLD times the result)
    picked = -((columns[..., None] >> _DIGIT_SHIFTS[:index_digits]) & 1)  # (dim, j, q): 0 or ~0
    scrambled = None
    for first in range(0, index_digits, _FOLD):
        digits = slice(first, first + _FOLD)
        part = xor_reduce(matrix[:, :, None, digits] & picked[..., digits], dim=-1)
        scrambled = part if scrambled is None else scrambled.bitwise_xor_(part)
    return scrambled


#: index digits of the linear scramble XOR-reduced in one step
_FOLD = 8


def xor_reduce(words: torch.Tensor, dim: int = -1) -> torch.Tensor:
    """The XOR of ``words`` along ``dim`` (torch has no XOR reduction): halves XORed
    together, log2(size) whole-tensor operations instead of one per entry.

    Parameters
    ----------
    words : torch.Tensor
        Integer words.
    dim : int
        The axis reduced.

    Returns
    -------
    torch.Tensor
        ``words`` without axis ``dim``.

    Examples
    --------
    >>> import torch
    >>> int(xor_reduce(torch.tensor([1, 2, 4, 1])))
    6
    """
    words = words.movedim(dim, -1)
    while words.shape[-1] > 1:
        half = words.shape[-1] // 2
        folded = words[..., :half] ^ words[..., half:2 * half]
        words = torch.cat([folded, words[..., 2 * half:]], dim=-1) if words.shape[-1] % 2 else folded
    return words[..., 0]


#: levels of the nested scramble held in a flip table per set and dimension: up to 2^24
#: points the table has one word per point (the size of the set itself); larger sets hash
#: the deeper levels, so that the table stays at 128 MiB
TABLE_DEPTH = 24


def table_bytes(words: int) -> int:
    """Peak bytes of building a flip table of ``words`` words (:func:`owen_table`): the
    table itself where the compiled loop builds it in place of its leaves, three times that
    on the torch path (leaves, flips and the levels stacked).

    Parameters
    ----------
    words : int
        Words in the table.

    Returns
    -------
    int
        Bytes, under the kernel choice in force (:func:`~stratbench.samplers.compiled.active`).
    """
    return 8 * words * (1 if compiled.enabled(torch.empty(0)) else 3)


def owen_table(leaves: torch.Tensor, overwrite: bool = False) -> torch.Tensor:
    """The flip words of Owen's nested scramble for every prefix of ``T`` digits.

    Entry p holds, at digit k < T, the random bit of the tree node named by the first k
    digits of p, and at digits T ... 63 the random digits of p's own node. Node (k, j) takes
    digit k of the leaf word that starts its subtree (j * 2^(T-k)): every node bit is a
    distinct digit of a distinct word, so all are independent and uniform, and the table
    costs one random word per entry.

    Parameters
    ----------
    leaves : torch.Tensor
        int64 ``(sets, 2^T, dim)`` uniform random words.
    overwrite : bool
        The compiled loop may build the table in place of ``leaves`` (which then holds it).

    Returns
    -------
    torch.Tensor
        int64 ``(sets, 2^T, dim)``.
    """
    sets, size, dim = leaves.shape
    depth = size.bit_length() - 1
    if depth and compiled.enabled(leaves):
        return compiled.owen_table(leaves, overwrite)
    flips = leaves[:, :1]
    for k in range(depth):
        # children of the level-k nodes: the even child keeps its parent's word; the odd one
        # keeps the parent's digits 0 ... k and takes the rest from its own first leaf
        step = 1 << (depth - k)
        odd = (flips & high_mask(k + 1)) | (leaves[:, step // 2 :: step] & ~high_mask(k + 1))
        flips = torch.stack([flips, odd], dim=2).reshape(sets, 2 << k, dim)
    return flips


def owen_scramble(words: torch.Tensor, table: torch.Tensor, m: int,
                  keys: torch.Tensor | None = None) -> torch.Tensor:
    """Owen's (1995) nested uniform scramble of the points of a 2^m-point net in base 2.

    Digit k of a point is flipped by a random bit attached to the node of the binary tree
    named by the point's k more significant (unscrambled) digits, independently for every
    node, set and dimension. The first T = log2(table size) levels come from
    :func:`owen_table` by one look-up; for m > T, levels T ... m-1 are the top bit of
    ``mix64(key ^ mix64(code))`` with code = 2^k + prefix. In a 2^m-point net each point's
    first m digits are distinct in every coordinate, so every digit below digit m lies in a
    node no other point visits: those digits are independent and uniform (the table entry's
    own digits, or one more hash of the depth-m node when m > T).

    Parameters
    ----------
    words : torch.Tensor
        int64 ``(1 or sets, count, dim)`` unscrambled points.
    table : torch.Tensor
        int64 ``(sets, 2^T, dim)`` from :func:`owen_table`, T = min(m, TABLE_DEPTH).
    m : int
        log2 of the net's size.
    keys : torch.Tensor, optional
        int64 ``(sets, dim)`` hash keys, needed when m > T.

    Returns
    -------
    torch.Tensor
        int64 ``(sets, count, dim)`` scrambled words.

    References
    ----------
    A. B. Owen, "Randomly permuted (t, m, s)-nets and (t, s)-sequences", in *Monte Carlo and
    Quasi-Monte Carlo Methods in Scientific Computing*, Lecture Notes in Statistics 106, 1995.
    """
    sets, size, dim = table.shape
    depth = size.bit_length() - 1
    if 1 <= m <= depth and compiled.enabled(words, table):
        return compiled.owen_words(words, table)
    prefix = logical_shift_right(words, WORD - depth) if depth else torch.zeros_like(words)
    scrambled = words ^ torch.gather(table, 1, prefix.expand(sets, -1, -1))
    if m <= depth:
        return scrambled
    key = keys[:, None, :]
    for k in range(depth, m):
        node = (1 << k) + logical_shift_right(words, WORD - k)
        scrambled ^= torch.where(mix64(key ^ mix64(node * _GOLDEN_RATIO_64)) < 0, digit_bit(k), 0)
    node = (1 << m) + logical_shift_right(words, WORD - m)
    fill = mix64(key ^ mix64(node * _GOLDEN_RATIO_64))
    return (scrambled & high_mask(m)) | (fill & ~high_mask(m))


def owen_unit(words: torch.Tensor, table: torch.Tensor, m: int,
              keys: torch.Tensor | None = None) -> torch.Tensor:
    """Owen's scramble of net points as float64: ``to_unit(owen_scramble(words, table, m,
    keys))``.

    Parameters
    ----------
    words : torch.Tensor
        int64 ``(1 or sets, count, dim)`` unscrambled points.
    table : torch.Tensor
        int64 ``(sets, 2^T, dim)`` from :func:`owen_table`.
    m : int
        log2 of the net's size.
    keys : torch.Tensor, optional
        int64 ``(sets, dim)`` hash keys, needed when m > T.

    Returns
    -------
    torch.Tensor
        float64 ``(sets, count, dim)``.
    """
    return to_unit(owen_scramble(words, table, m, keys))


def reverse32_(words: torch.Tensor) -> torch.Tensor:
    """Bit reversal of int32 ``words`` in place: five stages that swap runs of 1, 2, 4, 8 and
    16 bits (each right shift masked, so it is a logical one).

    Parameters
    ----------
    words : torch.Tensor
        int32 words, overwritten.

    Returns
    -------
    torch.Tensor
        ``words``, reversed.
    """
    scratch = torch.empty_like(words)
    for shift, mask in BIT_REVERSAL_STAGES:
        torch.bitwise_right_shift(words, shift, out=scratch).bitwise_and_(mask)
        words.bitwise_and_(mask).bitwise_left_shift_(shift).bitwise_or_(scratch)
    return words


def reverse32(x: torch.Tensor) -> torch.Tensor:
    """Bit reversal of 32-bit values held in int64.

    Parameters
    ----------
    x : torch.Tensor
        int64 holding 32-bit values.

    Returns
    -------
    torch.Tensor
        int64 of the same shape, bit k of each value moved to bit 31 - k.

    Examples
    --------
    >>> import torch
    >>> reverse32(torch.tensor([1, 2**31])).tolist()
    [2147483648, 1]
    """
    return from_int32(reverse32_(to_int32(x)))


#: the Laine-Karras multipliers as int32 words
_LAINE_KARRAS_MULTIPLIERS = tuple(int32_word(c) for c in LAINE_KARRAS_MULTIPLIERS)


def laine_karras32(words: torch.Tensor, seed: torch.Tensor) -> torch.Tensor:
    """:func:`laine_karras` on int32 words and seeds, in one new tensor updated in place:
    int32 arithmetic wraps modulo 2^32, the reduction the 32-bit permutation asks for.

    Parameters
    ----------
    words : torch.Tensor
        int32 words.
    seed : torch.Tensor
        int32 seeds, broadcasting with ``words``.

    Returns
    -------
    torch.Tensor
        int32 of the broadcast shape.
    """
    words = words + seed
    scratch = torch.empty_like(words)
    for c in _LAINE_KARRAS_MULTIPLIERS:
        words ^= torch.mul(words, c, out=scratch)
    return words


def laine_karras(x: torch.Tensor, seed: torch.Tensor) -> torch.Tensor:
    """Laine and Karras's (2011) hash permutation of 32-bit values (in int64), with the
    constants of Burley's (2020) ``laine_karras_permutation``: ``x += seed`` then
    ``x ^= x * c`` for each multiplier c, modulo 2^32. Every output bit depends only on the
    input bits at or below it, so applied to bit-reversed digits it permutes each digit by
    the more significant ones: an approximate nested uniform scramble.

    Parameters
    ----------
    x : torch.Tensor
        int64 holding 32-bit values.
    seed : torch.Tensor
        int64 32-bit seeds, broadcasting with ``x``.

    Returns
    -------
    torch.Tensor
        int64 of the broadcast shape, in [0, 2^32).

    References
    ----------
    S. Laine and T. Karras, "Stratified Sampling for Stochastic Transparency", Computer
    Graphics Forum 30(4), 2011.

    B. Burley, "Practical Hash-based Owen Scrambling", Journal of Computer Graphics
    Techniques 9(4), 2020.
    """
    return from_int32(laine_karras32(to_int32(x), to_int32(seed)))


def fast_owen_scramble(reversed_words: torch.Tensor, seeds: torch.Tensor,
                       keys: torch.Tensor, digits: int = WORD) -> torch.Tensor:
    """Burley's hash-based Owen scramble of the top 32 digits,
    ``reverse(laine_karras(reverse(x), seed))``, with a seed per set and dimension. Digits
    32 ... 63, below the hash's reach, are the top half of ``(key ^ scrambled 32 digits) *
    GOLDEN_RATIO_64`` (a multiplicative hash, Knuth's golden ratio): every point of a net
    of at most 2^32 points has its own 32-digit prefix, so they stand in for a nested
    scramble's independent uniform digits, as cheaply as the 32-digit hash itself.

    Parameters
    ----------
    reversed_words : torch.Tensor
        int64 ``(1 or sets, count, dim)``: the unscrambled points' top 32 digits, bit-reversed
        (digit k at bit k; reversal commutes with XOR, so these come from reversed columns).
    seeds, keys : torch.Tensor
        int64 ``(sets, dim)``: seeds (low 32 bits used) and hash keys.
    digits : int
        The words' top ``digits`` digits (32 <= digits <= 64) are returned, shifted down: the
        integers :func:`integers_to_unit` scales (``to_unit(words, d)`` of the full words).

    Returns
    -------
    torch.Tensor
        int64 ``(sets, count, dim)``.

    References
    ----------
    B. Burley, "Practical Hash-based Owen Scrambling", Journal of Computer Graphics
    Techniques 9(4), 2020.
    """
    top = reverse32_(laine_karras32(to_int32(reversed_words), to_int32(seeds)[:, None, :]))
    top = from_int32(top)
    fill = (keys[:, None, :] ^ top).mul_(_GOLDEN_RATIO_64)  # multiplicative: its top bits mix all
    return top.bitwise_left_shift_(digits - 32).bitwise_or_(logical_shift_right(fill, WORD + 32 - digits))
