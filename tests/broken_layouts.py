"""Deliberately broken layouts and engine changes: the conformance suite must reject each.

Each entry names the defect, builds the broken layout (or patches the engine for the duration
of the check) and names the check expected to catch it first. The first entries re-create
defects that were once in the code; the rest are common ways a layout goes wrong.
"""

from __future__ import annotations

from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from typing import Callable

import torch

import stratbench as sb
from stratbench.core import streams
from stratbench.samplers import Sampler, Stratification
from stratbench.samplers.jittered import Jittered
from stratbench.samplers.latin_hypercube import LatinHypercube
from stratbench.samplers.sobol import Sobol, SobolRandomization


class _Rows(Sampler):
    """n 1D strata along every axis of a toy layout; subclasses break one thing."""

    def strata(self, n, dim):
        return [Stratification((0,), (n,), 1)]

    def expected_slope(self, smoothness, dim, additive=False):
        return None if smoothness == "singular" else -1.0

    def rows(self, n, trials, generator):
        return torch.stack([torch.randperm(n, generator=generator) for _ in range(trials)])

    def _sample(self, n, dim, trials, generator):
        u = torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)
        u[..., 0] = (self.rows(n, trials, generator) + u[..., 0]) / n
        return u


class FastOwenTopDigit(Sobol):
    """Burley's hash seeded from words whose bit 0 is 0: the top digit is never scrambled."""

    def __init__(self):
        super().__init__(scramble="fast_owen")

    def randomize(self, n, dim, generators):
        randomization = super().randomize(n, dim, generators)
        words = randomization.words.clone()
        words[:, :, 0] &= ~1
        return SobolRandomization(words, randomization.table)


class Float32Nearest(LatinHypercube):
    """float32 sets drawn in float32 and rounded to nearest: rows round up into the next."""

    def _drawing(self, n, dim, dtype):
        return [], dtype


class OffByOneStratum(Jittered):
    """Jittered cells shifted by one: the first cell empty, the last one doubled."""

    index_wise = False

    def _sample(self, n, dim, trials, generator):
        m = self.cells(n, dim)[0]
        u = torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)
        index = torch.arange(n)
        for axis in range(dim):
            cell = (index // m**axis) % m
            u[..., axis] = ((cell + 1).clamp(max=m - 1) + u[..., axis]) / m
        return u


class HalfJitter(Jittered):
    """Every point in the lower half of its cell: the strata hold, the sets are biased."""

    index_wise = False

    def _sample(self, n, dim, trials, generator):
        m = self.cells(n, dim)[0]
        u = torch.rand(trials, n, dim, generator=generator, dtype=torch.float64) / 2
        index = torch.arange(n)
        for axis in range(dim):
            u[..., axis] = ((index // m**axis) % m + u[..., axis]) / m
        return u


class SmallSetsInACorner(_Rows):
    """Correct from n = 4 on; smaller sets lie in the lower half of every axis."""

    def _sample(self, n, dim, trials, generator):
        u = super()._sample(n, dim, trials, generator)
        return u / 2 if n < 4 else u


class SharedRows(_Rows):
    """Latin rows with the same permutation on every axis: all points near the diagonal."""

    def strata(self, n, dim):
        return [Stratification((d,), (n,), 1) for d in range(dim)]

    def _sample(self, n, dim, trials, generator):
        rows = self.rows(n, trials, generator).unsqueeze(-1).double()
        return (rows + torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)) / n


class ReusedGenerator(_Rows):
    """Every set from the first stream: all trials draw the same set."""

    def _sample_streams(self, n, dim, generators):
        first = generators[0].get_state()
        sets = []
        for _ in generators:
            generators[0].set_state(first)
            sets.append(_Rows._sample(self, n, dim, 1, generators[0])[0])
        return torch.stack(sets)


class ShortSeeds(_Rows):
    """Each set reseeded from 16 bits of its stream: trials collide by the birthday bound."""

    def _sample_streams(self, n, dim, generators):
        sets = []
        for g in generators:
            own = torch.Generator().manual_seed(int(torch.randint(0, 2**16, (), generator=g)))
            sets.append(_Rows._sample(self, n, dim, 1, own)[0])
        return torch.stack(sets)


class GlobalGenerator(_Rows):
    """Draws from torch's global generator, not the one it is given."""

    def _sample(self, n, dim, trials, generator):
        return super()._sample(n, dim, trials, None)


class DependsOnBatch(_Rows):
    """Set k drawn k-th from the first stream: a set depends on how many are drawn at once."""

    def _sample_streams(self, n, dim, generators):
        return _Rows._sample(self, n, dim, len(generators), generators[0])


class MirroredPairs(_Rows):
    """Trial 2k + 1 is trial 2k reflected: each set is unbiased, consecutive ones are not
    independent."""

    def _sample_streams(self, n, dim, generators):
        sets = []
        for g in generators:
            trial = getattr(g, "trial", None)
            if trial is None:
                sets.append(_Rows._sample(self, n, dim, 1, g)[0])
                continue
            twin = streams.chunk_generator(g.seed_value, trial - trial % 2, 0)
            points = _Rows._sample(self, n, dim, 1, twin)[0]
            sets.append(1 - points if trial % 2 else points)
        return torch.stack(sets)


class IgnoresRangeStart(Sampler):
    """An index-wise 1D-stratified layout that forms points from index 0 whatever the range."""

    index_wise = True

    def strata(self, n, dim):
        return [Stratification((0,), (n,), 1)]

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        u = torch.stack([torch.rand(stop - start, dim, generator=g, dtype=dtype)
                         for g in generators])
        u[..., 0] = (torch.arange(stop - start, dtype=dtype) + u[..., 0]) / n
        return u


class Float32Points(_Rows):
    """``_sample`` returns float32 where float64 is the contract."""

    def _sample(self, n, dim, trials, generator):
        return super()._sample(n, dim, trials, generator).float()


@contextmanager
def _patched(owner, attribute: str, value):
    saved = getattr(owner, attribute)
    setattr(owner, attribute, value)
    try:
        yield
    finally:
        setattr(owner, attribute, saved)


def _first_chunk_streams(seed, trials, chunk, device="cpu"):
    return streams.chunk_generators(seed, trials, 0, device)


def _short_seeds(seeds, device="cpu", kind=torch.Generator):
    generators = [kind(device=device) for _ in seeds]
    for generator, seed in zip(generators, seeds):
        generator.manual_seed(int(seed) & 0xFFFF)  # as manual_seed kept 32 bits, only shorter
    return generators


def _keys_of_trial_zero(self, n, dim, seed, trials, device="cpu", streams_=None):
    keys = Sampler.keys_of(self, n, dim, seed, range(1), device)
    return keys.expand(len(trials), -1).clone()


@dataclass(frozen=True)
class Broken:
    """One deliberate defect: its layout, an optional patch of the engine, the check that must
    catch it first."""

    name: str
    layout: Callable[[], Sampler]
    catches: str
    patch: Callable[[], object] = nullcontext


BROKEN = [
    Broken("fast_owen seed bit 0 never set (top digit unscrambled)", FastOwenTopDigit,
           "unbiased_boxes"),
    Broken("float32 rounded to nearest (rows break)", Float32Nearest, "declared_stratification"),
    Broken("engine integrates chunk 0's stream in every chunk (other sets than sample_range)",
           lambda: sb.samplers.get("independent"), "stream_consistency",
           lambda: _patched(sb.engine.trials, "chunk_generators", _first_chunk_streams)),
    Broken("16-bit stream seeds (trials share streams)", lambda: sb.samplers.get("independent"),
           "trial_independence", lambda: _patched(streams, "seeded_generators", _short_seeds)),
    Broken("every trial shares trial 0's permutation keys", lambda: sb.samplers.get("latin_hypercube"),
           "unbiased_boxes",
           lambda: _patched(LatinHypercube, "keys_of", _keys_of_trial_zero)),
    Broken("off-by-one stratum", OffByOneStratum, "marginal_uniformity"),
    Broken("points in the lower half of their cells", HalfJitter, "marginal_uniformity"),
    Broken("sets below 4 points in a corner", SmallSetsInACorner, "unbiased_boxes"),
    Broken("one permutation shared by every axis", SharedRows, "unbiased_boxes"),
    Broken("reused generator", ReusedGenerator, "determinism"),
    Broken("16-bit reseeding per set", ShortSeeds, "trial_independence"),
    Broken("draws from torch's global generator", GlobalGenerator, "determinism"),
    Broken("a set depends on how many are drawn at once", DependsOnBatch, "own_generator"),
    Broken("consecutive trials mirrored", MirroredPairs, "trial_independence"),
    Broken("ranges ignore their start", IgnoresRangeStart, "stream_consistency"),
    Broken("_sample returns float32", Float32Points, "shape_dtype_open_cube"),
]
