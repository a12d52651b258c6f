"""The base of the layouts that run another library's point generator (``scipy``, ``qmcpy``):
one fresh generator per trial, seeded from the trial's own stream, with the strata, counts and
theory of the built-in layout whose construction it shares (its *twin*)."""

from __future__ import annotations

from abc import abstractmethod

import numpy as np
import torch

from ..core.errors import StratbenchValueError
from .base import Sampler

#: 32-bit words of a trial's generator that seed its foreign generator (a numpy SeedSequence)
SEED_WORDS = 4


class ForeignPoints(Sampler):
    """A layout whose sets another library draws; a subclass sets :attr:`library`,
    :attr:`engine` (the generator's name), :attr:`options` and :attr:`twin`, and writes
    :meth:`_draw`.

    Set k is ``_draw(n, dim, SeedSequence(words))``, ``words`` four 32-bit words drawn from
    trial k's generator alone, so the suite's (seed, trial) stream contract holds. Without a
    twin (options that take the points off every built-in construction) the layout declares
    no strata and plain Monte Carlo's rates.

    Attributes
    ----------
    library : str
        The library's name, for messages.
    engine : str
        The generator's name in that library.
    options : dict
        The generator's own keywords.
    twin : Sampler or None
        The built-in layout of the same construction.
    """

    library: str = "foreign"
    #: a fresh foreign generator per set costs 0.1-50 ms: the battery draws a fifth of its sets
    battery_scale = 0.2

    @abstractmethod
    def _draw(self, n: int, dim: int, seed: np.random.SeedSequence) -> np.ndarray:
        """One set: ``(m, dim)`` floats in [0, 1], m <= n (fewer is refused)."""

    @property
    def exemptions(self):
        if self.twin is None:
            return {"declared_stratification": f"{self.library} {self.engine} with options "
                                               f"{self.options} matches no built-in "
                                               f"construction: no partition declared"}
        return self.twin.exemptions

    @property
    def rate_source(self):
        if self.twin is None:
            return "none for these options: plain Monte Carlo's -1 (the default)"
        return f"those of the built-in {self.twin.name!r} it matches: {self.twin.rate_source}"

    def admits(self, n, dim):
        return self.twin.admits(n, dim) if self.twin is not None else n >= 1

    def nearest(self, n, dim):
        return self.twin.nearest(n, dim) if self.twin is not None else [max(1, n)]

    def admissible_rule(self, dim):
        return self.twin.admissible_rule(dim) if self.twin is not None else "any n >= 1"

    def strata(self, n, dim):
        return self.twin.strata(n, dim) if self.twin is not None else []

    def expected_slope(self, smoothness, dim, additive=False):
        if self.twin is None:
            return super().expected_slope(smoothness, dim, additive)
        return self.twin.expected_slope(smoothness, dim, additive)

    def log_power(self, smoothness, dim, additive=False):
        return self.twin.log_power(smoothness, dim, additive) if self.twin is not None else 0.0

    def _sample_streams(self, n, dim, generators):
        sets = []
        for generator in generators:
            words = torch.randint(0, 2**32, (SEED_WORDS,), generator=generator,
                                  dtype=torch.int64).tolist()
            points = np.asarray(self._draw(n, dim, np.random.SeedSequence(words)),
                                dtype=np.float64)
            if len(points) < n:
                raise StratbenchValueError(
                    f"{self.library} {self.engine} placed {len(points)} of {n} points in dim "
                    f"{dim}{self._shortfall_hint()}")
            sets.append(torch.from_numpy(np.ascontiguousarray(points)))
        return torch.stack(sets)

    def _shortfall_hint(self) -> str:
        return ""

    def __repr__(self) -> str:
        shown = "".join(f", {k}={v!r}" for k, v in self.options.items())
        return f"{type(self).__name__}({self.engine!r}{shown})"
