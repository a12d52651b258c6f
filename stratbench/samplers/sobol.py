"""Sobol' points (Joe-Kuo directions), n = 2^m, with a choice of randomization per trial."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import torch
from torch.quasirandom import SobolEngine

from ..core.params import choice
from . import compiled, digital, in_place, rates
from .base import RandomizedSets, Sampler, Stratification

#: digits of the index and of each direction number in torch's table
INDEX_DIGITS = SobolEngine.MAXBIT  # 30


class PowerOfTwoCounts:
    """The admissible counts of the base-2 digital layouts: n = 2^0 .. 2^30, the sets the 30
    index digits can count (a mixin before :class:`Sampler`)."""

    def admits(self, n, dim):
        """Whether n is a power of two up to 2^30.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube (any).

        Returns
        -------
        bool
            ``n = 2^m`` with ``0 <= m <= 30``.
        """
        return n >= 1 and n & (n - 1) == 0 and n <= 2**INDEX_DIGITS

    def admissible_rule(self, dim):
        """The rule in words.

        Parameters
        ----------
        dim : int
            Dimension of the cube (any).

        Returns
        -------
        str
            ``"n = 2^m"``.
        """
        return "n = 2^m"

    def nearest(self, n, dim):
        """The powers of two around n.

        Parameters
        ----------
        n : int
            A requested number of points, >= 1.
        dim : int
            Dimension of the cube (any).

        Returns
        -------
        list of int
            The power of two at or below n, and the next one above it where n is not a
            power of two and that stays within 2^30.
        """
        low = min(1 << (n.bit_length() - 1), 2**INDEX_DIGITS)
        return [low] if low * 2 > 2**INDEX_DIGITS or low >= n else [low, low * 2]


#: dimensions of the direction table (Joe and Kuo 2008, new-joe-kuo-6.21201)
MAX_DIM = SobolEngine.MAXDIM  # 21201
#: the open-cube offset of unscrambled points: a quarter of their last (30th) digit
OFFSET = 2.0**-32
SCRAMBLES = ("none", "shift", "lms", "owen", "fast_owen")
#: random words drawn per set and dimension by each scramble
_WORDS = {"none": 0, "shift": 1, "lms": 1 + INDEX_DIGITS, "owen": 1, "fast_owen": 2}


@functools.lru_cache(maxsize=32)
def direction_numbers(dim: int) -> torch.Tensor:
    """Joe and Kuo's direction numbers [1]_ as torch ships them.

    Parameters
    ----------
    dim : int
        Dimensions, at most :data:`MAX_DIM`.

    Returns
    -------
    torch.Tensor
        int64 ``(dim, 30)``; entry ``[d, j]`` is column j of dimension d's generator matrix,
        digit k at bit 29 - k.

    References
    ----------
    .. [1] S. Joe and F. Y. Kuo, "Constructing Sobol sequences with better two-dimensional
       projections", SIAM Journal on Scientific Computing 30(5), 2008.
    """
    return SobolEngine(dim, scramble=False).sobolstate.clone()


def direction_words(dim: int, m: int) -> torch.Tensor:
    """The first ``m`` generator columns as 64-bit words.

    Parameters
    ----------
    dim : int
        Dimensions, at most :data:`MAX_DIM`.
    m : int
        Columns, at most 30 (n = 2^m points).

    Returns
    -------
    torch.Tensor
        int64 ``(dim, m)``, digit k at bit 63 - k.
    """
    return direction_numbers(dim)[:, :m] << (digital.WORD - INDEX_DIGITS)


def reversed_direction_words(dim: int, m: int) -> torch.Tensor:
    """The first ``m`` generator columns' top 32 digits, bit-reversed.

    Parameters
    ----------
    dim : int
        Dimensions, at most :data:`MAX_DIM`.
    m : int
        Columns, at most 30.

    Returns
    -------
    torch.Tensor
        int64 ``(dim, m)``, digit k at bit k.
    """
    return digital.reverse32(digital.logical_shift_right(direction_words(dim, m), 32))


@dataclass(frozen=True)
class SobolRandomization:
    """The random words of a batch of sets; the sets' points are a function of these and the
    point index alone.

    Attributes
    ----------
    words : torch.Tensor
        int64 ``(sets, dim, k)``: shift 1 (the shift), lms 31 (shift, matrix columns),
        owen 1 (hash key for levels past the table), fast_owen 2 (seed, key), none 0.
    table : torch.Tensor or None
        owen only: int64 ``(sets, 2^T, dim)`` flip words of the first T = min(m, 24) levels
        (:func:`~stratbench.samplers.digital.owen_table`).
    """

    words: torch.Tensor
    table: torch.Tensor | None = None

    @property
    def sets(self) -> int:
        return self.words.shape[0]


class Sobol(PowerOfTwoCounts, RandomizedSets, Sampler):
    """Sobol' points, n = 2^m <= 2^30, in up to 21201 dimensions; one randomization per trial.

    Directions are Joe and Kuo's ``new-joe-kuo-6.21201`` table [1]_ as torch's
    ``SobolEngine`` ships it (30 digits, checked against scipy's copy of the same table).
    Point i of a set is the XOR of the generator columns picked by the bits of i (blocks of
    consecutive indices by XOR doubling), so points ``[start, stop)`` are built without the
    others (:meth:`points`).

    Parameters
    ----------
    scramble : {"lms", "owen", "fast_owen", "shift", "none"}
        What each trial's set is, digit by digit (digits 1 ... 30 carry the index; the float64
        value has 53):

        - ``"none"``: the deterministic Sobol' points (the same in every trial) plus the
          documented open-cube offset 2^-32 (a quarter of the last of the 30 digits):
          subtracting it gives ``scipy.stats.qmc.Sobol(d, scramble=False)`` bit for bit.
        - ``"shift"``: a random digital shift (XOR of one uniform 53-digit word per
          dimension). Below digit 30 every point of a set carries the shift's digits.
        - ``"lms"`` (default): Matoušek's linear matrix scramble [2]_, a random unit
          lower-triangular 53 x 30 matrix over GF(2) per dimension, then a digital shift
          (torch's and scipy's ``scramble=True``). The matrix maps the 30 index digits onto
          all 53 output digits: below digit 30 each digit is a random linear combination of
          the point's index digits (no per-point random fill).
        - ``"owen"``: Owen's nested uniform scramble [3]_, exact: digit k of a point is
          flipped by an independent random bit of the node named by its k more significant
          digits, for every digit down to the 53rd (see
          :func:`~stratbench.samplers.digital.owen_scramble`). Below digit m (n = 2^m) each
          point occupies its own nodes, so those digits are independent uniform digits.
        - ``"fast_owen"``: the hash approximation of the nested scramble [4]_ with the
          permutation constants of [5]_, ``reverse(LK(reverse(x), seed))`` on the top 32
          digits; digits 33 ... 53 are a multiplicative hash of the point's scrambled 32
          digits and a key (standing in for the exact scramble's independent uniform digits
          per point).

    Raises
    ------
    StratbenchValueError
        For an unknown ``scramble`` (with a did-you-mean).

    Notes
    -----
    Every scramble but ``none`` makes each point uniform on the 2^53 grid of [0, 1) and keeps
    the net: every elementary interval of area 2^-m of the first two dimensions holds one
    point, and every 1D projection has one point in each of n equal strata.

    The nested uniform and linear matrix scrambles of (0, m, s)-nets have variance
    N^-3 (log N)^(s-1) for smooth f [6]_ (the two scrambles have equal variance [7]_; in 1D
    they are jittered sampling); every 1D projection is stratified, so additive f sees 1D
    rates. For indicators of sets with a smooth boundary the declared slope is -(1 + 1/d),
    jittered sampling's, which the measured slopes follow (-1.5 in 2D, as in the plots of
    [8]_); the proven bound for scrambled nets is weaker, O(N^-(1+1/(2d-1))) up to logs
    [9]_, and -(1 + 1/d) is proven for sampling along a space-filling curve [10]_.

    A digital shift alone keeps the net but randomizes no digit within an elementary
    interval: in 1D the set is a randomly shifted grid, variance N^-2 for smooth and for
    discontinuous f; in d >= 2 the mean square error of randomly digitally shifted classical
    nets (Sobol') is O(N^-2) up to log factors for smooth f [11]_ (written through f's Walsh
    coefficients in [12]_), and no rate is known for indicators. Unscrambled points are
    deterministic: no rate.

    References
    ----------
    .. [1] S. Joe and F. Y. Kuo, "Constructing Sobol sequences with better two-dimensional
       projections", SIAM Journal on Scientific Computing 30(5), 2008.
    .. [2] J. Matoušek, "On the L2-discrepancy for anchored boxes", Journal of Complexity
       14(4), 1998.
    .. [3] A. B. Owen, "Randomly permuted (t,m,s)-nets and (t,s)-sequences", Monte Carlo and
       Quasi-Monte Carlo Methods in Scientific Computing, Lecture Notes in Statistics 106,
       Springer, 1995.
    .. [4] S. Laine and T. Karras, "Stratified sampling for stochastic transparency",
       Computer Graphics Forum 30(4), 2011.
    .. [5] B. Burley, "Practical hash-based Owen scrambling", Journal of Computer Graphics
       Techniques 9(4), 2020.
    .. [6] A. B. Owen, "Scrambled net variance for integrals of smooth functions", Annals of
       Statistics 25(4), 1997.
    .. [7] A. B. Owen, "Variance with alternative scramblings of digital nets", ACM
       Transactions on Modeling and Computer Simulation 13(4), 2003.
    .. [8] P. Christensen, A. Kensler and C. Kilpatrick, "Progressive multi-jittered sample
       sequences", Computer Graphics Forum 37(4), 2018.
    .. [9] Z. He and X. Wang, "On the convergence rate of randomized quasi-Monte Carlo for
       discontinuous functions", SIAM Journal on Numerical Analysis 53(5), 2015.
    .. [10] Z. He and A. B. Owen, "Extensible grids: uniform sampling on a space filling
       curve", Journal of the Royal Statistical Society, Series B 78(4), 2016.
    .. [11] J. Dick and F. Pillichshammer, "Digital Nets and Sequences: Discrepancy Theory
       and Quasi-Monte Carlo Integration", Cambridge University Press, 2010.
    .. [12] T. Goda, R. Ohori, K. Suzuki and T. Yoshiki, "The mean square quasi-Monte Carlo
       error for digitally shifted digital nets", Monte Carlo and Quasi-Monte Carlo Methods
       (MCQMC 2014), Springer, 2016.
    """

    max_dim = MAX_DIM
    rate_source = ("Owen 1997, 2003: N^-3 (log N)^(d-1) for smooth f under the nested and "
                   "linear scrambles; -(1 + 1/d) declared for indicators, as measured (He and "
                   "Wang 2015 prove less); a digital shift alone: -2 for smooth f (Dick and "
                   "Pillichshammer 2010); none unscrambled")

    def __init__(self, scramble: str = "lms"):
        self.scramble = choice(scramble, "scramble", "sobol", SCRAMBLES)

    @property
    def block_scale(self):
        """Twice the engine's default block for the scrambles whose per-block cost is the
        Gray tables and the column scramble (Owen's nested scramble gathers from per-set
        tables, which larger blocks push out of cache)."""
        return 1 if self.scramble == "owen" else 2

    @property
    def exemptions(self):
        if self.scramble == "none":
            return {"determinism": "unscrambled Sobol' points are the same in every trial",
                    "marginal_uniformity": "unscrambled Sobol' points are deterministic"}
        return {}

    def expected_slope(self, smoothness, dim, additive=False):
        if self.scramble == "none" or smoothness == rates.SINGULAR:
            return None
        if self.scramble == "shift":
            if dim == 1 or additive:
                return -2.0
            return -2.0 if smoothness == rates.SMOOTH else None
        if smoothness == rates.SMOOTH:
            return -3.0
        return rates.latin(smoothness, dim, additive, rates.jittered)

    def log_power(self, smoothness, dim, additive=False):
        # (log N)^(d-1) for smooth f (for a digital shift alone a bound of the same kind);
        # none in 1D or for additive f, whose 1D projections are stratified
        if self.scramble == "none" or smoothness != rates.SMOOTH or additive:
            return 0.0
        return float(dim - 1)

    def strata(self, n, dim):
        m = n.bit_length() - 1
        if dim < 2:
            return [Stratification((0,), (n,), 1)]
        # the elementary intervals of dims 0 and 1 include their 1D strata (a = 0 and a = m)
        net = [Stratification((0, 1), (2**a, 2 ** (m - a)), 1) for a in range(m + 1)]
        return net + [Stratification((d,), (n,), 1) for d in range(2, dim)]

    # ------------------------------------------------------------------ index-wise entry
    def randomize(self, n: int, dim: int, generators: list[torch.Generator]) -> SobolRandomization:
        """Draw the randomization of one set per generator (one call each; owen two).

        Parameters
        ----------
        n : int
            Points per set; ``(n, dim)`` must have passed :meth:`check`.
        dim : int
            Dimension of the cube.
        generators : list of torch.Generator
            One CPU stream per set.

        Returns
        -------
        SobolRandomization
            The sets' random words (and Owen's flip tables for ``"owen"``).
        """
        count = _WORDS[self.scramble]
        sets = len(generators)
        words = digital.random_words(generators, dim, count) if count else \
            torch.empty(sets, dim, 0, dtype=torch.int64)
        table = None
        if self.scramble == "owen":
            depth = min(n.bit_length() - 1, digital.TABLE_DEPTH)
            table = digital.owen_table(digital.random_words(generators, 1 << depth, dim),
                                       overwrite=True)
        return SobolRandomization(words, table)

    def points(self, randomization: SobolRandomization, n: int, dim: int, start: int = 0,
               stop: int | None = None) -> torch.Tensor:
        """Points ``[start, stop)`` of each set of ``randomization``, from their indices alone.

        Parameters
        ----------
        randomization : SobolRandomization
            From :meth:`randomize` for the same ``(n, dim)``.
        n : int
            Points per set, 2^m.
        dim : int
            Dimension of the cube.
        start : int, default 0
            First point index.
        stop : int, optional
            One past the last index; default n.

        Returns
        -------
        torch.Tensor
            float64 ``(sets, stop - start, dim)`` in [0, 1).

        Raises
        ------
        StratbenchValueError
            For a range outside ``[0, n]``.

        Examples
        --------
        >>> import torch, stratbench as sb
        >>> sobol = sb.samplers.get("sobol", scramble="owen")
        >>> r = sobol.randomize(1024, 3, [torch.Generator().manual_seed(0)])
        >>> whole = sobol.points(r, 1024, 3)
        >>> torch.equal(whole[:, 100:300], sobol.points(r, 1024, 3, 100, 300))
        True
        """
        stop = digital.point_range(self.name, n, start, stop)
        m = n.bit_length() - 1
        columns = direction_words(dim, m)
        words = randomization.words
        sets = randomization.sets
        if stop == start:
            return torch.empty(sets, 0, dim, dtype=torch.float64)
        fused = compiled.enabled(words)  # one compiled loop from index to float64
        # none, shift and lms XOR columns and shift shifted down to their kept digits first
        # (a logical shift commutes with XOR): the net's words are then the integers to scale
        if self.scramble == "none":
            low = digital.logical_shift_right(columns, digital.WORD - INDEX_DIGITS)[None]
            if fused:
                first = digital.gray_word(low, start).expand(sets, -1)
                return compiled.gray_unit(low, first, start, stop - start, INDEX_DIGITS, OFFSET)
            raw = digital.index_words(low, start, stop).expand(sets, -1, -1)
            return digital.integers_to_unit(raw, INDEX_DIGITS).add_(OFFSET)
        if self.scramble in ("shift", "lms"):
            shift = words[:, :, 0] & digital.high_mask(digital.DIGITS)
            if self.scramble == "lms":
                columns = digital.linear_scramble_columns(columns, words[:, :, 1:], INDEX_DIGITS)
            else:
                columns = columns[None]
            drop = digital.WORD - digital.DIGITS
            low = digital.logical_shift_right(columns, drop)
            base = digital.logical_shift_right(shift, drop)
            if fused:
                first = digital.gray_word(low, start, base, sets)
                return compiled.gray_unit(low, first, start, stop - start, digital.DIGITS)
            return digital.integers_to_unit(digital.index_words(low, start, stop, base=base))
        if self.scramble == "owen":
            table = randomization.table
            if fused and 1 <= m <= table.shape[1].bit_length() - 1:
                first = digital.gray_word(columns[None], start, sets=1).expand(sets, -1)
                return compiled.gray_owen_unit(columns[None], first, start, stop - start, table)
            raw = digital.index_words(columns[None], start, stop)
            return digital.owen_unit(raw, table, m, words[:, :, 0])
        reversed_columns = reversed_direction_words(dim, m)[None]
        if fused:
            first = digital.gray_word(reversed_columns, start, sets=1).expand(sets, -1)
            return compiled.gray_fast_owen_unit(reversed_columns, first, start, stop - start,
                                               words[:, :, 0], words[:, :, 1], digital.DIGITS)
        raw = digital.index_words(reversed_columns, start, stop)
        return digital.integers_to_unit(digital.fast_owen_scramble(
            raw, words[:, :, 0], words[:, :, 1], digits=digital.DIGITS))

    def _form_into(self, n, dim, start, stop, keys, generators, out):
        """none, shift and lms straight into ``out`` (:func:`~stratbench.samplers.in_place.
        gray_into`); unscrambled sets are all alike, so the first is formed and copied."""
        if self.scramble not in ("none", "shift", "lms") or not in_place.served(out):
            return False
        m = n.bit_length() - 1
        counts = in_place.cell_counts(self.strata(n, dim), dim, out.dtype)
        if counts is None:
            return False
        columns = direction_words(dim, m)
        if self.scramble == "none":
            low = digital.logical_shift_right(columns, digital.WORD - INDEX_DIGITS)[None]
            in_place.gray_into(low, digital.gray_word(low, start), start, INDEX_DIGITS, OFFSET,
                               counts, out[:1], self.name)
            out[1:].copy_(out[:1].expand(out.shape[0] - 1, -1, -1))
            return True
        words, sets = keys.words, out.shape[0]
        shift = words[:, :, 0] & digital.high_mask(digital.DIGITS)
        columns = digital.linear_scramble_columns(columns, words[:, :, 1:], INDEX_DIGITS) \
            if self.scramble == "lms" else columns[None]
        drop = digital.WORD - digital.DIGITS
        low = digital.logical_shift_right(columns, drop)
        first = digital.gray_word(low, start, digital.logical_shift_right(shift, drop), sets)
        in_place.gray_into(low, first, start, digital.DIGITS, 0.0, counts, out, self.name)
        return True

    def key_bytes(self, n, dim):
        """The randomization's words, and Owen's flip table of 2^min(m, 24) words per
        dimension while it is built (:func:`~stratbench.samplers.digital.table_bytes`)."""
        if self.scramble != "owen":
            return 8 * dim * _WORDS[self.scramble]
        table = 1 << min(n.bit_length() - 1, digital.TABLE_DEPTH)
        return 8 * dim * _WORDS[self.scramble] + digital.table_bytes(dim * table)
