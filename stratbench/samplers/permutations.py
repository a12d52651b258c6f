"""Batched random permutations and Kensler's hash-based permutation (vectorised)."""

from __future__ import annotations

import torch

MASK32 = 0xFFFFFFFF


def random_permutations(rows: int, length: int, generator: torch.Generator) -> torch.Tensor:
    """``rows`` independent uniform permutations of ``range(length)``: int64 ``(rows, length)``.

    One ``torch.randperm`` per row costs about one random number per element (an argsort of
    random keys costs several).
    """
    out = torch.empty(rows, length, dtype=torch.int64)
    for row in range(rows):
        torch.randperm(length, generator=generator, out=out[row])
    return out


def random_words(shape: tuple[int, ...], generator: torch.Generator) -> torch.Tensor:
    """Uniform random 32-bit words as int64 of ``shape``."""
    return torch.randint(0, 2**32, shape, generator=generator, dtype=torch.int64)


def _mul32(x: torch.Tensor, c) -> torch.Tensor:
    return (x * c) & MASK32


def kensler_permute(i: torch.Tensor, length: int, pattern: torch.Tensor) -> torch.Tensor:
    """Kensler's ``permute(i, l, p)``: element ``i`` of the permutation of ``range(length)``
    selected by ``pattern`` (Kensler 2013, "Correlated Multi-Jittered Sampling", listing 3).

    Cycle-walking over the next power of two, vectorised: entries that land outside
    ``range(length)`` take another round until all are inside. ``i`` and ``pattern``
    broadcast; both are int64 holding 32-bit words.
    """
    w = length - 1
    for shift in (1, 2, 4, 8, 16):
        w |= w >> shift
    i, pattern = torch.broadcast_tensors(i & MASK32, pattern & MASK32)
    i = i.clone()
    todo = torch.ones_like(i, dtype=torch.bool)
    p = pattern
    while True:
        x = i[todo] if not todo.all() else i
        q = p[todo] if not todo.all() else p
        x = x ^ q
        x = _mul32(x, 0xE170893D)
        x = x ^ (q >> 16)
        x = x ^ ((x & w) >> 4)
        x = x ^ (q >> 8)
        x = _mul32(x, 0x0929EB3F)
        x = x ^ (q >> 23)
        x = x ^ ((x & w) >> 1)
        x = _mul32(x, 1 | (q >> 27))
        x = _mul32(x, 0x6935FA69)
        x = x ^ ((x & w) >> 11)
        x = _mul32(x, 0x74DCB303)
        x = x ^ ((x & w) >> 2)
        x = _mul32(x, 0x9E501CC3)
        x = x ^ ((x & w) >> 2)
        x = _mul32(x, 0xC860A3DF)
        x = x & w
        x = x ^ (x >> 5)
        if todo.all():
            i = x
        else:
            i[todo] = x
        todo = i >= length
        if not todo.any():
            break
    return (i + pattern) % length


def kensler_randfloat(i: torch.Tensor, pattern: torch.Tensor) -> torch.Tensor:
    """Kensler's ``randfloat(i, p)``: a hashed uniform in [0, 1) per ``(i, p)``, float64."""
    i, pattern = torch.broadcast_tensors(i & MASK32, pattern & MASK32)
    x = i ^ pattern
    x = x ^ (x >> 17)
    x = x ^ (x >> 10)
    x = _mul32(x, 0xB36534E5)
    x = x ^ (x >> 12)
    x = x ^ (x >> 21)
    x = _mul32(x, 0x93FC4795)
    x = x ^ 0xDF6E307F
    x = x ^ (x >> 17)
    x = _mul32(x, 1 | (pattern >> 18))
    return x.to(torch.float64) * (1.0 / 4294967808.0)
