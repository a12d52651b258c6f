"""32-bit words held in int32 tensors: the bits of Kensler's and Laine-Karras's unsigned
32-bit hashes at half the memory of int64.

torch's int32 multiplication and addition wrap modulo 2^32, so they give the unsigned results'
bits; right shifts are arithmetic and are masked here to logical ones.
"""

from __future__ import annotations

import torch

MASK32 = 0xFFFFFFFF
#: murmur3's 32-bit finaliser fmix32 (Appleby), and the golden-ratio step that spreads its
#: inputs (:func:`~stratbench.samplers.permutations.indexed_pattern`)
FMIX32_MULTIPLIERS = (0x85EBCA6B, 0xC2B2AE35)
GOLDEN32 = 0x9E3779B9
#: Kensler's (2013) cmj multipliers that select a pattern's column and row permutations
CMJ_MULTIPLIERS = (0xA511E9B3, 0x63D83595)


def int32_word(word: int) -> int:
    """The int32 with the bits of the 32-bit word ``word``."""
    return word - (1 << 32) if word >= 1 << 31 else word


def to_int32(values: torch.Tensor) -> torch.Tensor:
    """The low 32 bits of int64 ``values`` as int32 (the same bits, read as signed)."""
    return (values & MASK32).to(torch.int32)


def from_int32(words: torch.Tensor) -> torch.Tensor:
    """int32 ``words`` as the 32-bit values they hold, in int64 (0 ... 2^32 - 1)."""
    return words.to(torch.int64).bitwise_and_(MASK32)


def shift_right(words: torch.Tensor, shift: int, out: torch.Tensor | None = None) -> torch.Tensor:
    """The logical right shift of int32 ``words`` by 0 < ``shift`` < 32 (into ``out`` if given)."""
    shifted = torch.bitwise_right_shift(words, shift, out=out)
    return shifted.bitwise_and_((1 << (32 - shift)) - 1)
