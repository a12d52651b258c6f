"""Sweeps over N: one row of moments, errors and costs per sample count."""

from __future__ import annotations

import math
import sys

import pandas as pd
import torch

from ..engine.budget import DEFAULT_MEMORY_BUDGET
from ..engine.trials import TrialResult, resolve_cell, run_trials
from ..core.streams import derive_seed
from .moments import sample_moments
from ..techniques import resolve as resolve_technique
from .tails import integrand_tail

COLUMNS = [
    "integrand", "sampler", "warp", "dim", "smoothness", "n_requested", "n", "rounded", "trials",
    "seed", "dtype", "mean", "variance", "variance_stderr", "stderr", "exact", "bias", "bias_z",
    "mse",
    "rmse", "abs_exact", "normalised_rmse", "seconds", "seconds_per_trial", "efficiency",
    "kurtosis", "max_share", "tail_index", "tail_ci_low", "tail_ci_high", "tail_variance",
]


def summarise(result: TrialResult, *, smoothness: str | None = None, n_requested: int | None = None) -> dict:
    """Summarise a :class:`~stratbench.engine.TrialResult` as one sweep row.

    ``mse`` and ``bias`` are against the integrand's exact value (NaN when unknown);
    ``bias_z`` is the bias in standard errors of the mean (NaN without an exact value or a
    spread: an unbiased layout's is about standard normal);
    ``normalised_rmse`` divides by the integral of |f| (meaningful for near-zero integrals);
    ``efficiency`` = 1 / (mse * seconds per trial), the work-normalised accuracy.

    Parameters
    ----------
    result : TrialResult
        The trials of one cell.
    smoothness : str, optional
        The integrand's smoothness class, stored in the row (None if not given).
    n_requested : int, optional
        The n asked for before rounding to an admissible count (default: ``result.n``); the
        row's ``rounded`` says whether they differ.

    Returns
    -------
    dict
        The row, keyed by the names of :data:`COLUMNS` except the tail columns
        (``tail_index``, ``tail_ci_low``, ``tail_ci_high``, ``tail_variance``), which
        :func:`sweep` adds.
    """
    moments = sample_moments(result.estimates)
    exact = result.exact
    if exact is not None:
        err = result.estimates - exact
        mse = float((err * err).mean())
        bias = moments.mean - exact
    else:
        mse = bias = math.nan
    per_trial = result.seconds / result.trials
    stderr = math.sqrt(moments.variance / result.trials) if result.trials > 1 else math.nan
    abs_exact = result.abs_exact
    rmse = math.sqrt(mse) if mse == mse else math.nan
    return {
        "integrand": result.integrand, "sampler": result.sampler, "warp": result.warp,
        "dim": result.dim, "smoothness": smoothness,
        "n_requested": result.n if n_requested is None else n_requested, "n": result.n,
        "rounded": n_requested is not None and n_requested != result.n,
        "trials": result.trials, "seed": result.seed, "dtype": result.dtype,
        "mean": moments.mean, "variance": moments.variance,
        "variance_stderr": moments.variance_stderr,
        "stderr": stderr,
        "exact": math.nan if exact is None else exact, "bias": bias,
        "bias_z": bias / stderr if stderr > 0 else math.nan, "mse": mse, "rmse": rmse,
        "abs_exact": math.nan if abs_exact is None else abs_exact,
        "normalised_rmse": rmse / abs_exact if abs_exact else math.nan,
        "seconds": result.seconds, "seconds_per_trial": per_trial,
        "efficiency": 1.0 / (mse * per_trial) if mse > 0 and per_trial > 0 else math.nan,
        "kurtosis": moments.kurtosis, "max_share": moments.max_share,
    }


def _within(progress, done: int, total: int):
    """The ``progress`` of one run inside a sweep: lines as they are, callbacks offset."""
    if not callable(progress):
        return progress  # None, a bool, or something run_trials refuses
    return lambda points, _: progress(done + points, total)


def sweep(
    integrand,
    sampler,
    *,
    dim: int,
    ns,
    trials: int,
    seed: int = 0,
    warp=None,
    technique=None,
    dtype: torch.dtype = torch.float64,
    device: str | torch.device = "cpu",
    memory_budget: int | str | None = DEFAULT_MEMORY_BUDGET,
    diagnose_tails: bool = True,
    progress=None,
) -> pd.DataFrame:
    """Run ``trials`` trials at each n in ``ns`` and tabulate variance, errors and cost.

    A requested n the layout does not admit is rounded to the nearest admissible one (the row
    says ``rounded``); each n gets its own stream (``derive_seed(seed, n)``), so the rows are
    independent. With ``diagnose_tails`` every row also carries the tail index of
    h = f(T(u)) / p(T(u)) (:func:`stratbench.analysis.tails.integrand_tail`): where
    ``tail_variance`` is "infinite", the variance column estimates nothing and no slope
    should be fitted.

    Parameters
    ----------
    integrand : str, Integrand or callable
        A registered name, an Integrand built for ``dim``, or a callable ``x[..., dim] ->
        [...]`` on the unit cube (as :func:`~stratbench.engine.run_trials` takes it).
    sampler : str or Sampler
        The strata layout, by name or as an instance.
    dim : int
        Dimension of the unit cube the layout stratifies.
    ns : iterable of int
        The requested sample counts; each is rounded to the nearest admissible one, and
        counts that round to the same n run once.
    trials : int
        Independent trials at each n.
    seed : int, default 0
        Seed of the sweep; the trials at n use ``derive_seed(seed, n)``.
    warp : str, Warp or None
        Importance density; None takes the integrand domain's uniform warp.
    technique : str, Technique or None
        How each trial spends its n evaluations (:mod:`stratbench.techniques`; None is
        ``plain``); the counts are rounded to those the technique admits on this layout.
    dtype : torch.dtype or {"float64", "float32"}, default torch.float64
        Precision of points and integrand values.
    device : str or torch.device, default "cpu"
        Where points are drawn, warped and evaluated.
    memory_budget : int, str or None
        Memory bound of each run (bytes, a size such as ``"256MiB"``, or ``"auto"``/None for
        a quarter of the available memory); see :func:`~stratbench.engine.run_trials`.
    diagnose_tails : bool, default True
        Add the tail diagnostic of h (:func:`~stratbench.analysis.tails.integrand_tail`,
        2^20 extra evaluations) to every row.
    progress : bool or callable, optional
        True writes a line to stderr after each n (and every few seconds within a long one);
        a callable gets ``(points done, total points)`` of the whole sweep.

    Returns
    -------
    pandas.DataFrame
        One row per n used, by increasing n, columns :data:`COLUMNS`.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        As :func:`~stratbench.engine.run_trials`, for an invalid argument.
    MemoryBudgetError, AllocationError, NonFiniteValueError
        As :func:`~stratbench.engine.run_trials`, from any run of the sweep.

    Examples
    --------
    >>> import stratbench as sb
    >>> df = sb.sweep("genz_gaussian", "jittered", dim=2, ns=[16, 64], trials=20, seed=0)
    >>> list(df["n"])
    [16, 64]
    """
    f, layout, density = resolve_cell(integrand, sampler, warp, dim)
    rows = []
    method = None if technique is None else resolve_technique(technique)
    pairs = layout.round_ns(ns, dim) if method is None else method.round_ns(ns, layout, dim)
    total = sum(n for _, n in pairs) * trials
    done = 0
    for requested, n in pairs:
        result = run_trials(
            f, layout, dim=dim, n=n, trials=trials, seed=derive_seed(seed, n), warp=density,
            technique=method, dtype=dtype, device=device, memory_budget=memory_budget,
            progress=_within(progress, done, total),
        )
        done += n * trials
        rows.append(summarise(result, smoothness=f.smoothness, n_requested=requested))
        if progress is True:
            print(f"[stratbench] sweep {layout.name} dim {dim}: n={n} done "
                  f"({len(rows)} of {len(pairs)}, {result.seconds:.2g} s)", file=sys.stderr,
                  flush=True)
        elif callable(progress):
            progress(done, total)
    frame = pd.DataFrame(rows, columns=COLUMNS)
    if diagnose_tails:
        tail = integrand_tail(f, dim=dim, warp=density, seed=seed)
        frame = frame.assign(tail_index=tail.index, tail_ci_low=tail.ci_low,
                             tail_ci_high=tail.ci_high, tail_variance=tail.variance)
    return frame
