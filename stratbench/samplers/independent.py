"""Plain Monte Carlo: independent uniform points."""

from __future__ import annotations

import torch

from .base import Sampler


class Independent(Sampler):
    """Independent uniform points (plain Monte Carlo); any n."""

    def _sample(self, n, dim, trials, generator):
        return torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)
