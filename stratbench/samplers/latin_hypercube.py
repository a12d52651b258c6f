"""Latin hypercube (N-rooks) sampling."""

from __future__ import annotations

import torch

from .base import Sampler, Stratification
from .permutations import random_permutations


class LatinHypercube(Sampler):
    """Latin hypercube (N-rooks): each axis cut into n rows holding one point each; any n.

    Parameters
    ----------
    centered : bool
        Put each point at its row's centre instead of jittering it inside the row.
    """

    def __init__(self, centered: bool = False):
        self.centered = bool(centered)

    def strata(self, n, dim):
        return [Stratification((d,), (n,), 1) for d in range(dim)]

    def _sample(self, n, dim, trials, generator):
        rows = random_permutations(trials * dim, n, generator).view(trials, dim, n)
        if self.centered:
            jitter = torch.full((trials, n, dim), 0.5, dtype=torch.float64)
        else:
            jitter = torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)
        return jitter.add_(rows.transpose(1, 2)).div_(n)
