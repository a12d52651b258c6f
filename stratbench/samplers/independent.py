"""Plain Monte Carlo: independent uniform points."""

from __future__ import annotations

import torch

from .base import Sampler


class Independent(Sampler):
    """Independent uniform points (plain Monte Carlo); any n."""

    def _sample(self, n, dim, trials, generator):
        return torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)

    def _sample_streams(self, n, dim, generators):
        out = torch.empty(len(generators), n, dim, dtype=torch.float64)
        for k, generator in enumerate(generators):
            torch.rand(n, dim, generator=generator, dtype=torch.float64, out=out[k])
        return out
