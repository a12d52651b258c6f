"""Per-trial random streams: trial t of seed s always draws from the same generator state.

A CPU ``torch.Generator`` is a Mersenne Twister whose ``manual_seed`` keeps only the low 32
bits of its seed, so 63-bit trial seeds seeded that way collide by the birthday bound (14
pairs of identical estimates in one run of 300 000 trials). Every stream here instead sets
the generator's whole 19 937-bit state from its 64-bit seed (624 words of a splitmix64
sequence), so two streams coincide only if their 64-bit seeds do. CUDA generators (Philox)
take the 64-bit seed whole.
"""

from __future__ import annotations

import hashlib

import numpy as np
import torch

_MASK64 = (1 << 64) - 1


#: splitmix64's increment (the golden ratio) and its two multipliers (Steele, Lea and Flood 2014)
GOLDEN64, MIX1, MIX2 = 0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB


def splitmix64(value: int) -> int:
    """One round of the splitmix64 finaliser (Steele, Lea and Flood 2014): a 64-bit mixer."""
    z = (value + GOLDEN64) & _MASK64
    z = ((z ^ (z >> 30)) * MIX1) & _MASK64
    z = ((z ^ (z >> 27)) * MIX2) & _MASK64
    return z ^ (z >> 31)


#: the splitmix64 sequence's offsets: (i + 1) * the golden-ratio increment, i < 312
_OFFSETS = np.arange(1, 313, dtype=np.uint64) * np.uint64(GOLDEN64)
_S30, _S27, _S31, _S32 = (np.uint64(k) for k in (30, 27, 31, 32))
_M1, _M2, _LOW = (np.uint64(k) for k in (MIX1, MIX2, 0xFFFFFFFF))
#: bytes of a CPU generator's state: 8 (initial seed), 4 + 4 (left, seeded), 8 (next),
#: 624 x 8 (the twister's words), then the cached normal samples (left empty)
_STATE_WORDS = 632


def mersenne_states(seeds) -> np.ndarray:
    """uint64 ``(len(seeds), 632)``: the full CPU generator state of each 64-bit seed (its
    bytes are what ``Generator.set_state`` reads).

    The 624 state words are the low and high halves of 312 splitmix64 outputs of the seed;
    the state records the seed itself as its initial seed (``Generator.initial_seed()``).
    """
    seeds = np.array(seeds, dtype=np.uint64).reshape(-1)
    words = np.zeros((len(seeds), _STATE_WORDS), dtype=np.uint64)
    words[:, 0] = seeds
    words[:, 1] = 1 | (1 << 32)  # one word left (the first draw twists), seeded
    z = seeds[:, None] + _OFFSETS  # array arithmetic wraps modulo 2^64 silently
    z ^= z >> _S30
    z *= _M1
    z ^= z >> _S27
    z *= _M2
    z ^= z >> _S31
    np.bitwise_and(z, _LOW, out=words[:, 3:627:2])
    np.right_shift(z, _S32, out=words[:, 4:628:2])
    return words


def seeded_generators(seeds, device: str | torch.device = "cpu",
                      kind: type = torch.Generator) -> list[torch.Generator]:
    """One generator per 64-bit seed, its whole state a function of that seed (see the module
    docstring); ``kind`` is ``torch.Generator`` or a subclass."""
    device = torch.device(device)
    generators = [kind(device=device) for _ in seeds]
    if device.type == "cpu":
        for generator, state in zip(generators, mersenne_states(seeds)):
            # a tensor of its own per row: set_state reads from the start of the storage
            generator.set_state(torch.from_numpy(state.view(np.uint8)))
    else:
        for generator, seed in zip(generators, seeds):
            generator.manual_seed(int(seed) & _MASK64)
    return generators


def seeded_generator(seed: int, device: str | torch.device = "cpu") -> torch.Generator:
    """A generator whose whole state is a function of the 64-bit ``seed``: use this, not
    ``manual_seed``, wherever seeds are hashed (``manual_seed`` keeps 32 bits on the CPU)."""
    return seeded_generators([seed], device)[0]


def trial_seed(seed: int, trial: int) -> int:
    """The 63-bit generator seed of ``trial`` under experiment ``seed``."""
    return splitmix64(splitmix64(seed & _MASK64) ^ (trial & _MASK64)) >> 1


class TrialGenerator(torch.Generator):
    """A ``torch.Generator`` that knows which trial's stream it is (``seed``, ``trial``).

    Layouts draw from it as from any generator; one whose sets are fixed per trial (point
    sets read from files, one per trial) reads ``trial`` to pick its set.
    """

    seed_value: int
    trial: int


def trial_generator(seed: int, trial: int) -> TrialGenerator:
    """A CPU ``torch.Generator`` whose state depends only on ``(seed, trial)``."""
    return chunk_generators(seed, [trial], 0)[0]


def derive_seed(seed: int, *keys) -> int:
    """A 63-bit seed for a sub-experiment named by ``keys`` (stable across runs and machines).

    Cells of a sweep or a config get distinct, independent streams, so the variances at
    different n are independent estimates (as the slope fit assumes).
    """
    digest = hashlib.blake2b(repr((int(seed), *keys)).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little") >> 1


#: salt of the stream a set's key words come from (distinct from every chunk's stream)
_KEY_SALT = 0x6B65795F776F7264


def chunk_seed(seed: int, trial: int, chunk: int) -> int:
    """The 63-bit seed of chunk ``chunk`` of ``trial``: chunk 0 is the trial's own stream
    (:func:`trial_seed`), so a set built in one chunk draws exactly what it drew before chunks
    existed; later chunks mix the chunk index in."""
    if chunk == 0:
        return trial_seed(seed, trial)
    return splitmix64(trial_seed(seed, trial) ^ splitmix64(chunk & _MASK64)) >> 1


def chunk_generators(seed: int, trials, chunk: int,
                     device: str | torch.device = "cpu") -> list[TrialGenerator]:
    """The generators of chunk ``chunk`` of each trial in ``trials``, on ``device``: each
    state depends only on ``(seed, trial, chunk)``, and each knows its trial (chunk 0 is the
    trial's own stream, :func:`trial_generator`)."""
    trials = [int(t) for t in trials]
    generators = seeded_generators([chunk_seed(seed, t, chunk) for t in trials], device,
                                   TrialGenerator)
    for generator, trial in zip(generators, trials):
        generator.seed_value, generator.trial = int(seed), trial
    return generators


def chunk_generator(seed: int, trial: int, chunk: int,
                    device: str | torch.device = "cpu") -> TrialGenerator:
    """A generator on ``device`` whose state depends only on ``(seed, trial, chunk)``; like
    :func:`trial_generator` it knows its trial (chunk 0 is exactly that one)."""
    return chunk_generators(seed, [trial], chunk, device)[0]


def key_seed(seed: int, trial: int) -> int:
    """The 63-bit seed of a trial's key stream (distinct from each of its chunks' streams)."""
    return splitmix64(trial_seed(seed, trial) ^ _KEY_SALT) >> 1


def key_generators(seed: int, trials, device: str | torch.device = "cpu") -> list[torch.Generator]:
    """The generators of the trials' key words (permutation patterns shared by all chunks)."""
    return seeded_generators([key_seed(seed, int(t)) for t in trials], device)


def key_generator(seed: int, trial: int, device: str | torch.device = "cpu") -> torch.Generator:
    """The generator of a trial's key words (permutation patterns shared by all its chunks)."""
    return key_generators(seed, [trial], device)[0]
