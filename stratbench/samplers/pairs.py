"""Composing low-dimensional layouts into higher dimensions: blocks of consecutive axes."""

from __future__ import annotations


def dimension_blocks(dim: int, block: int = 2) -> list[tuple[int, ...]]:
    """Split ``range(dim)`` into consecutive blocks of ``block`` dims (the last may be shorter)."""
    return [tuple(range(s, min(s + block, dim))) for s in range(0, dim, block)]
