"""Integration to a tolerance: R replicates at n points, n doubled (or raised to the layout's
next admissible count) until the replicates' Student-t interval is narrow enough.

Each stage draws R fresh replicates with the stream ``derive_seed(seed, n)``, so a run's
stages do not depend on the tolerance asked for: a run to a tight tolerance passes through
exactly the stages a run to a looser one stops at (:func:`first_within` reads them off its
history). A stopping rule's own coverage is below the fixed-n interval's: it stops at the
first stage whose interval happens to be narrow, and a narrow interval is more often one
that misses.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import torch

from ..core.errors import StratbenchValueError
from ..core.params import count, real
from ..core.streams import derive_seed
from ..engine.trials import resolve_cell, run_trials
from .intervals import check_level, t_intervals

#: the first stage's requested points per replicate (rounded to the layout's admissible n)
DEFAULT_N_START = 64
#: the largest points per replicate by default: 2^20
DEFAULT_MAX_N = 2**20


@dataclass(frozen=True)
class IntegrationStep:
    """One stage of :func:`integrate`: R replicates of n points and their interval.

    Attributes
    ----------
    n : int
        Points per replicate.
    estimate : float
        Mean of the R replicates.
    half_width : float
        Half-width of their Student-t interval.
    evaluations : int
        Integrand evaluations of the run so far, this stage included.
    seconds : float
        Wall time of the run so far, this stage included (not compared: equal stages of two
        runs take different times).
    """

    n: int
    estimate: float
    half_width: float
    evaluations: int
    seconds: float = field(compare=False)


@dataclass(frozen=True)
class IntegrationResult:
    """An integral to a tolerance, with its interval and what it cost.

    Made by :func:`integrate`.

    Attributes
    ----------
    estimate : float
        Mean of the last stage's R replicates.
    ci_low, ci_high : float
        Its Student-t interval at ``level``.
    half_width : float
        ``(ci_high - ci_low) / 2``.
    n : int
        Points per replicate of the last stage.
    replicates : int
        R, replicates per stage.
    evaluations : int
        Integrand evaluations over every stage.
    seconds : float
        Wall time over every stage.
    converged : bool
        Whether the last interval met the tolerance; False: ``max_n`` (or the layout's
        largest n) was reached first, and the interval is only what that n gives.
    tolerance : float
        The half-width asked for at the estimate: ``max(abs_tol, rel_tol |estimate|)``.
    level : float
        The intervals' two-sided level.
    steps : tuple of IntegrationStep
        Every stage, in order.
    exact : float or None
        The integrand's exact value, when known.
    covered : bool or None
        Whether the interval holds ``exact`` (None without one; a property).
    """

    estimate: float
    ci_low: float
    ci_high: float
    half_width: float
    n: int
    replicates: int
    evaluations: int
    seconds: float
    converged: bool
    tolerance: float
    level: float
    steps: tuple[IntegrationStep, ...]
    exact: float | None = None

    @property
    def covered(self) -> bool | None:
        """Whether the interval holds the exact value (None when it is unknown)."""
        return None if self.exact is None else bool(self.ci_low <= self.exact <= self.ci_high)

    def __repr__(self) -> str:
        state = "converged" if self.converged else "NOT converged (max_n reached)"
        return (f"IntegrationResult({self.estimate:.10g} ± {self.half_width:.3g} "
                f"[{self.ci_low:.10g}, {self.ci_high:.10g}], n {self.n} × {self.replicates}"
                f" replicates, {self.evaluations} evaluations, {self.seconds:.3g} s, {state})")


def tolerance_at(estimate: float, abs_tol: float, rel_tol: float) -> float:
    """The half-width a stage must reach: ``max(abs_tol, rel_tol |estimate|)``.

    Parameters
    ----------
    estimate : float
        The stage's estimate.
    abs_tol, rel_tol : float
        Absolute and relative tolerances (>= 0).

    Returns
    -------
    float
        The tolerance.
    """
    return max(abs_tol, rel_tol * abs(estimate))


def first_within(steps, abs_tol: float = 0.0, rel_tol: float = 0.0) -> int | None:
    """The index of the first stage whose interval meets a tolerance.

    Parameters
    ----------
    steps : sequence of IntegrationStep
        A run's stages (:attr:`IntegrationResult.steps`).
    abs_tol, rel_tol : float
        Tolerances, as for :func:`integrate`.

    Returns
    -------
    int or None
        The stage's index, or None if no stage meets it.
    """
    for i, step in enumerate(steps):
        if step.half_width <= tolerance_at(step.estimate, abs_tol, rel_tol):
            return i
    return None


def next_n(layout, n: int, dim: int) -> int | None:
    """The layout's smallest admissible count at or above ``2 n`` (else its largest above n).

    Parameters
    ----------
    layout : Sampler
        The layout.
    n : int
        The current points per replicate.
    dim : int
        Dimension of the cube.

    Returns
    -------
    int or None
        The next stage's n; None when the layout admits nothing above ``n``.

    Examples
    --------
    >>> from stratbench import samplers
    >>> next_n(samplers.get("jittered"), 64, 2)
    144
    """
    target = 2 * n
    if layout.admits(target, dim):
        return target
    above = [m for m in layout.nearest(target, dim) if m > n]
    upper = [m for m in above if m >= target]
    if upper:
        return min(upper)
    return max(above) if above else None


def integrate(integrand, sampler, *, dim: int, abs_tol: float = 0.0, rel_tol: float = 0.0,
              replicates: int = 10, level: float = 0.95, seed: int = 0, warp=None,
              n_start: int = DEFAULT_N_START, max_n: int = DEFAULT_MAX_N,
              dtype: torch.dtype | str = torch.float64,
              device: str | torch.device = "cpu") -> IntegrationResult:
    """Integrate to a tolerance with R randomized replicates, raising n until it is met.

    Stage k draws R independent replicates of ``n_k`` points (:func:`stratbench.run_trials`
    with seed ``derive_seed(seed, n_k)``) and forms their Student-t interval at ``level``.
    It stops at the first stage whose half-width is at most ``max(abs_tol, rel_tol
    |estimate|)``; otherwise n is doubled (to the layout's next admissible count,
    :func:`next_n`), up to ``max_n``, after which the result says ``converged=False``.

    Parameters
    ----------
    integrand : str, Integrand or callable
        As for :func:`stratbench.run_trials`.
    sampler : str or Sampler
        The layout, by name or as an instance.
    dim : int
        Dimension of the unit cube.
    abs_tol, rel_tol : float
        Absolute and relative tolerances on the interval's half-width (>= 0, not both 0).
    replicates : int, default 10
        R >= 2, independent replicates per stage.
    level : float, default 0.95
        Two-sided level of the interval, in (0, 1).
    seed : int, default 0
        Seed of the stages' streams.
    warp : str, Warp or None
        Importance density; None takes the integrand domain's uniform warp.
    n_start : int, default 64
        The first stage's n (rounded to the layout's nearest admissible count).
    max_n : int, default 2^20
        The largest n per replicate a stage may use.
    dtype : torch.dtype or {"float64", "float32"}, default torch.float64
        Precision of points and integrand values.
    device : str or torch.device, default "cpu"
        Where the trials run.

    Returns
    -------
    IntegrationResult
        ``estimate``, ``ci_low``, ``ci_high``, ``n``, ``seconds``, ``converged`` and every
        stage.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        As :func:`stratbench.run_trials`, and if both tolerances are 0, one is negative, or
        the first stage's n exceeds ``max_n``.

    Examples
    --------
    >>> import stratbench as sb
    >>> r = sb.integrate("genz_gaussian", "sobol", dim=2, abs_tol=1e-4, seed=0)
    >>> r.converged, r.half_width <= 1e-4
    (True, True)
    """
    abs_tol = real(abs_tol, "abs_tol", "integrate", low=0.0)
    rel_tol = real(rel_tol, "rel_tol", "integrate", low=0.0)
    if abs_tol == 0.0 and rel_tol == 0.0:
        raise StratbenchValueError("integrate: give abs_tol > 0 or rel_tol > 0 (both are 0)")
    replicates = count(replicates, "replicates", minimum=2)
    level = check_level(level, owner="integrate")
    max_n = count(max_n, "max_n")
    f, layout, density = resolve_cell(integrand, sampler, warp, dim)
    n = layout.round_n(count(n_start, "n_start"), dim)
    if n > max_n:
        raise StratbenchValueError(f"integrate: the first stage's n = {n} ({layout.name}'s "
                                   f"admissible count nearest n_start) exceeds max_n = {max_n}")
    steps: list[IntegrationStep] = []
    evaluations, start = 0, time.perf_counter()
    while True:
        result = run_trials(f, layout, dim=dim, n=n, trials=replicates,
                            seed=derive_seed(seed, n), warp=density, dtype=dtype, device=device)
        center, half = t_intervals(result.estimates.reshape(1, -1), level)
        evaluations += n * replicates
        steps.append(IntegrationStep(n, float(center[0]), float(half[0]), evaluations,
                                     time.perf_counter() - start))
        done = first_within(steps[-1:], abs_tol, rel_tol) is not None
        following = None if done else next_n(layout, n, dim)
        if done or following is None or following > max_n:
            break
        n = following
    last = steps[-1]
    return IntegrationResult(
        estimate=last.estimate, ci_low=last.estimate - last.half_width,
        ci_high=last.estimate + last.half_width, half_width=last.half_width, n=last.n,
        replicates=replicates, evaluations=last.evaluations, seconds=last.seconds,
        converged=done, tolerance=tolerance_at(last.estimate, abs_tol, rel_tol), level=level,
        steps=tuple(steps), exact=f.exact)
