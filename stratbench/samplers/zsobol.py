"""ZSobol (Ahmed and Wonka 2020; pbrt-v4's ``ZSobolSampler``): the pixels of an image share one
scrambled Sobol' sequence, pixel p taking the indices of its Morton code with randomly
permuted base-4 digits, so neighbouring pixels hold complementary parts of one net and the
error across the image is blue noise.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import torch

from ..core.errors import StratbenchTypeError, StratbenchValueError
from ..core.params import count
from . import digital, rates
from .base import Sampler, Stratification
from .sobol import INDEX_DIGITS, MAX_DIM, PowerOfTwoCounts, reversed_direction_words

#: the 24 permutations of a base-4 digit, in lexicographic order (pbrt-v4 lists the same 24)
DIGIT_PERMUTATIONS = torch.tensor(list(itertools.permutations(range(4))), dtype=torch.int64)
#: base-4 digits of a sample index (30 index digits: 15 base-4 digits)
BASE4_DIGITS = INDEX_DIGITS // 2


def morton2(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """The Morton (Z-order) code of pixel (x, y): x's bits at the even positions, y's at the odd.

    Parameters
    ----------
    x, y : torch.Tensor
        int64 pixel coordinates below 2^16.

    Returns
    -------
    torch.Tensor
        int64 codes of the same shape.
    """
    code = torch.zeros_like(x)
    for bit in range(16):
        code |= ((x >> bit) & 1) << (2 * bit)
        code |= ((y >> bit) & 1) << (2 * bit + 1)
    return code


def permuted_index(morton: torch.Tensor, key: torch.Tensor, index_bits: int) -> torch.Tensor:
    """pbrt-v4's ``GetSampleIndex``: each base-4 digit of a Morton-ordered (pixel, sample)
    index replaced by its image under one of the 24 permutations, chosen by a keyed hash of
    the digits above it.

    Parameters
    ----------
    morton : torch.Tensor
        int64 ``(sets, n)``: ``(Morton code << log2 n) | sample``.
    key : torch.Tensor
        int64 ``(sets,)``: the hash key (pbrt keys by the dimension; here a random word).
    index_bits : int
        Bits of the result: 30 for even ``log2 n``, 29 for odd (a last binary digit is
        flipped by a keyed bit instead, as pbrt does).

    Returns
    -------
    torch.Tensor
        int64 ``(sets, n)``: Sobol' indices below ``2^index_bits``. Every aligned block of 4^k
        Morton indices maps onto an aligned block of 4^k sample indices.
    """
    odd = index_bits % 2
    out = torch.zeros_like(morton)
    key = key.unsqueeze(-1)
    table = DIGIT_PERMUTATIONS.to(morton.device)
    for i in range(BASE4_DIGITS - 1, odd - 1, -1):
        shift = 2 * i - odd
        digit = (morton >> shift) & 3
        higher = digital.mix64(digital.logical_shift_right(morton, shift + 2) ^ key)
        choice = digital.logical_shift_right(higher, 40) % 24
        out |= table[choice, digit] << shift
    if odd:
        flip = digital.mix64(digital.logical_shift_right(morton, 1) ^ key) & 1
        out |= (morton & 1) ^ flip
    return out


@dataclass(frozen=True)
class ZSobolKeys:
    """What a batch of ZSobol sets is made of.

    Attributes
    ----------
    pixels : torch.Tensor
        int64 ``(sets,)``: each set's Morton code.
    permutation : torch.Tensor
        int64 ``(sets,)``: the digit permutations' hash key.
    seeds, keys : torch.Tensor
        int64 ``(sets, dim)``: the fast Owen scramble's seeds and hash keys.
    """

    pixels: torch.Tensor
    permutation: torch.Tensor
    seeds: torch.Tensor
    keys: torch.Tensor


class ZSobol(PowerOfTwoCounts, Sampler):
    """ZSobol sets [1]_ [2]_: n = 2^m samples per pixel, pixel p holding the Sobol' points whose
    indices are ``(Morton(p) << m) | i``, i < n, after a keyed random permutation of every
    base-4 digit (pbrt-v4's ``GetSampleIndex``), then Burley's hash-based Owen scramble [3]_.

    Parameters
    ----------
    image : (int, int) or None, default None
        ``(width, height)``: trial t of the engine is pixel ``(t mod width, t div width)``, and
        all pixels of a run share one randomization (digit permutations and scramble) drawn
        from the run's seed, so the error across the image is blue noise. None (the default):
        every set is pixel 0 with its own randomization, an independent fast-Owen-scrambled
        Sobol' set per trial. ``run_trials(..., image=(w, h))`` binds the layout to the image
        (:meth:`for_image`). Through :meth:`~stratbench.samplers.Sampler.sample` an
        image-bound layout draws the randomization from the generator once and gives
        pixels 0, 1, ... in row order.

    Raises
    ------
    StratbenchValueError
        For an image side below 1, or an image whose Morton codes times n exceed the 2^30
        indices of the Sobol' table (checked when sampling).

    Notes
    -----
    Every point is uniform (the Owen scramble), so each pixel's estimate is unbiased; every
    pixel's set is an aligned block of 2^m indices of a scrambled Sobol' sequence, a
    (0, m, 2)-net in dims 0 and 1, so the per-pixel theory is the scrambled Sobol' layout's.
    Sobol' indices follow the Gray-code order of the package's Sobol' layout, which maps
    aligned blocks of 2^k indices onto aligned blocks, so the nets are those of the natural
    order. With an image, the sets of neighbouring pixels are complementary blocks of a
    larger net: deliberately not independent.

    References
    ----------
    .. [1] A. G. M. Ahmed and P. Wonka, "Screen-space blue-noise diffusion of Monte Carlo
       sampling error via hierarchical ordering of pixels", ACM Transactions on Graphics
       39(6), 2020.
    .. [2] M. Pharr, W. Jakob and G. Humphreys, "Physically Based Rendering: From Theory to
       Implementation", 4th edition, MIT Press, 2023 (``ZSobolSampler``).
    .. [3] B. Burley, "Practical hash-based Owen scrambling", Journal of Computer Graphics
       Techniques 9(4), 2020.
    """

    index_wise = True
    max_dim = MAX_DIM
    rate_source = ("as scrambled Sobol' per pixel (Owen 1997): each pixel's set is an aligned "
                   "block of a scrambled Sobol' sequence, a (0, m, 2)-net in dims 0 and 1")

    def __init__(self, image=None):
        if image is not None:
            if (not isinstance(image, (tuple, list)) or len(image) != 2
                    or any(isinstance(v, bool) for v in image)):
                raise StratbenchTypeError(
                    f"zsobol: image must be (width, height) of two ints, got {image!r}")
            image = tuple(count(v, f"image[{k}]", "zsobol") for k, v in enumerate(image))
        self.image = image

    def for_image(self, image) -> "ZSobol":
        """This layout bound to an image: trial t is pixel ``(t mod w, t div w)``.

        Parameters
        ----------
        image : (int, int)
            ``(width, height)``.

        Returns
        -------
        ZSobol
            A new layout with ``image`` set.
        """
        return ZSobol(image=image)

    @property
    def exemptions(self):
        if self.image is None:
            return {}
        reason = ("the pixels of an image share one randomization by design: neighbouring "
                  "pixels hold complementary blocks of one net")
        return {"trial_independence": reason, "own_generator": reason}

    def expected_slope(self, smoothness, dim, additive=False):
        if smoothness == rates.SINGULAR:
            return None
        if smoothness == rates.SMOOTH:
            return -3.0
        return rates.latin(smoothness, dim, additive, rates.jittered)

    def log_power(self, smoothness, dim, additive=False):
        return float(dim - 1) if smoothness == rates.SMOOTH and not additive else 0.0

    def strata(self, n, dim):
        m = n.bit_length() - 1
        if dim < 2:
            return [Stratification((0,), (n,), 1)]
        return [Stratification((0, 1), (2**a, 2 ** (m - a)), 1) for a in range(m + 1)]

    def _index_bits(self, n: int) -> int:
        return 2 * BASE4_DIGITS - ((n.bit_length() - 1) % 2)

    def _check_pixels(self, n: int, pixels: torch.Tensor) -> None:
        bits = self._index_bits(n) - (n.bit_length() - 1)
        if pixels.numel() and int(pixels.max()) >= 1 << bits:
            raise StratbenchValueError(
                f"zsobol: pixel Morton code {int(pixels.max())} times n = {n} exceeds the 2^30 "
                f"indices of the Sobol' table (image {self.image}); use a smaller image or n")

    def _pixels_of(self, trials) -> torch.Tensor:
        t = torch.as_tensor(list(trials), dtype=torch.int64)
        if self.image is None:
            return torch.zeros_like(t)
        width, height = self.image
        if t.numel() and int(t.max()) >= width * height:
            raise StratbenchValueError(
                f"zsobol: trial {int(t.max())} is outside the image {width} x {height} "
                f"(trials must be at most width * height = {width * height})")
        return morton2(t % width, t // width)

    def _draw(self, dim, generators, pixels):
        words = digital.random_words(generators, 1 + 2 * dim)
        return ZSobolKeys(pixels, words[:, 0], words[:, 1:1 + dim], words[:, 1 + dim:])

    def draw_keys(self, n, dim, generators):
        """Each set's keys: its own randomization (pixel 0) without an image; with one, a
        randomization drawn once from ``generators[0]`` and pixels 0, 1, ... in row order.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.
        generators : list of torch.Generator
            One CPU stream per set.

        Returns
        -------
        ZSobolKeys
            The sets' pixels and randomization.
        """
        sets = len(generators)
        if self.image is None:
            return self._draw(dim, generators, torch.zeros(sets, dtype=torch.int64))
        shared = self._draw(dim, generators[:1], None)
        return self._shared(shared, self._pixels_of(range(sets)), n)

    def _shared(self, shared, pixels, n):
        self._check_pixels(n, pixels)
        sets = pixels.shape[0]
        return ZSobolKeys(pixels, shared.permutation.expand(sets),
                          shared.seeds.expand(sets, -1), shared.keys.expand(sets, -1))

    def keys_of(self, n, dim, seed, trials, device="cpu", streams=None):
        """The keys of some trials of ``seed``: from each trial's chunk-0 stream without an
        image; with one, a randomization from a stream of the seed alone and the trials'
        pixels.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.
        seed : int
            The run's seed.
        trials : range
            The trial numbers.
        device : str or torch.device, default "cpu"
            Unused: keys are drawn on the CPU.
        streams : list of torch.Generator, optional
            The trials' fresh chunk-0 CPU generators.

        Returns
        -------
        ZSobolKeys
            The sets' pixels and randomization.
        """
        from ..core.streams import chunk_generators, derive_seed, seeded_generator

        if self.image is None:
            if streams is None or any(g.device.type != "cpu" for g in streams):
                streams = chunk_generators(seed, trials, 0)
            return self._draw(dim, streams, torch.zeros(len(trials), dtype=torch.int64))
        shared = self._draw(dim, [seeded_generator(derive_seed(seed, "zsobol image"))], None)
        return self._shared(shared, self._pixels_of(trials), n)

    def key_bytes(self, n, dim):
        """Eight bytes per word: the pixel, the permutation key and two words per dimension."""
        return 8 * (2 + 2 * dim)

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        m = n.bit_length() - 1
        local = torch.arange(start, stop, dtype=torch.int64)
        morton = (keys.pixels.unsqueeze(-1) << m) | local
        index = permuted_index(morton, keys.permutation, self._index_bits(n))
        columns = reversed_direction_words(dim, INDEX_DIGITS)[None]
        raw = digital.words_at(columns, index)
        words = digital.fast_owen_scramble(raw, keys.seeds, keys.keys, digits=digital.DIGITS)
        return digital.integers_to_unit(words)
