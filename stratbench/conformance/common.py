"""What every conformance check shares: its error, the layout's name in messages, the cases
a check samples and the false-alarm budget of the statistical checks."""

from __future__ import annotations

import math

import torch

from ..core.errors import StratbenchError
from ..samplers import Sampler

#: the false-alarm rate of the whole statistical battery on one correct layout, split among
#: its statistical checks (:data:`ALPHA`); every other check is exact
BATTERY_FALSE_ALARM = 1e-4
#: each statistical check's share of :data:`BATTERY_FALSE_ALARM`
ALPHA = {"marginal_uniformity": 2e-5, "unbiased_boxes": 5e-5, "trial_independence": 3e-5}
assert sum(ALPHA.values()) <= BATTERY_FALSE_ALARM


def label(sampler) -> str:
    """The layout as messages name it: its YAML name and its class (a class alone if it is
    not registered)."""
    cls = type(sampler).__name__
    name = getattr(sampler, "name", None)
    return cls if name in (None, "sampler", cls) else f"{name} ({cls})"


class ConformanceError(AssertionError):
    """A layout broke a property of the conformance suite; ``layout`` (its name) and
    ``check`` name it, and the message names its class too."""

    def __init__(self, layout, check: str, detail: str):
        shown = layout if isinstance(layout, str) else label(layout)
        super().__init__(f"layout {shown} fails {check}: {detail}")
        self.layout = layout if isinstance(layout, str) else getattr(layout, "name", shown)
        self.check = check


def generator(seed: int) -> torch.Generator:
    """A fixed CPU generator (the checks are reproducible)."""
    return torch.Generator().manual_seed(seed)


def dims(sampler: Sampler, wanted) -> list[int]:
    """The dimensions of ``wanted`` that the layout supports."""
    return [d for d in wanted if sampler.max_dim is None or d <= sampler.max_dim]


def case(sampler: Sampler, dim: int, target: int) -> int:
    """The layout's admissible n nearest ``target`` in ``dim``."""
    return sampler.round_n(target, dim)


def sample(sampler: Sampler, check: str, n: int, dim: int, **kwargs) -> torch.Tensor:
    """``sampler.sample``, with any failure reported as a failure of ``check``."""
    try:
        return sampler.sample(n, dim, **kwargs)
    except StratbenchError as exc:
        raise ConformanceError(sampler, check, f"sample({n}, {dim}) raised {exc}") from exc


def engine_sets(sampler: Sampler, check: str, n: int, dim: int, seed: int, trials: int,
                first_trial: int = 0, dtype=torch.float64) -> torch.Tensor:
    """The sets the engine integrates for trials ``first_trial ...`` of ``seed``."""
    try:
        return sampler.sample_range(n, dim, 0, n, seed=seed, trials=trials,
                                    first_trial=first_trial, dtype=dtype)
    except StratbenchError as exc:
        raise ConformanceError(sampler, check, f"sample_range({n}, {dim}) raised {exc}") from exc


def empirical_bernstein(values: torch.Tensor, delta: float) -> torch.Tensor:
    """Half-width of a two-sided interval for the mean of i.i.d. values in [0, 1] along the
    first axis, holding with probability at least 1 - ``delta`` (Maurer and Pontil 2009,
    Theorem 4, at ``delta / 2`` per side): ``sqrt(2 V log(4/delta) / R) + 7 log(4/delta) /
    (3 (R - 1))`` with V the unbiased sample variance of the R values. The bound needs no
    normal approximation, so its false-alarm rate holds for the skewed, discrete box counts of
    small sets, and a deterministic count (V = 0) is allowed only a O(1/R) error."""
    r = values.shape[0]
    log_term = math.log(4 / delta)
    variance = values.var(dim=0, correction=1)
    return (2 * variance * log_term / r).sqrt() + 7 * log_term / (3 * (r - 1))
