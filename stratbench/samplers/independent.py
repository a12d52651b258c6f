"""Plain Monte Carlo: independent uniform points."""

from __future__ import annotations

from .base import Sampler
from .cells import uniform_streams


class Independent(Sampler):
    """Independent uniform points (plain Monte Carlo); any n."""

    def _sample_streams(self, n, dim, generators):
        return uniform_streams(generators, n, dim)
