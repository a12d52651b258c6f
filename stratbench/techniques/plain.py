"""The plain estimate: the mean of ``f(T(u)) / p(T(u))`` over the layout's n points."""

from __future__ import annotations

from .base import Part, Technique, weighted


class Plain(Technique):
    """The plain (crude) estimate: every one of the n evaluations at a point of the layout.

    It is what :func:`~stratbench.engine.trials.run_trials` computes without a technique,
    bit for bit.

    Examples
    --------
    >>> import stratbench as sb
    >>> a = sb.run_trials("sum_exp", "sobol", dim=2, n=64, trials=4, seed=0)
    >>> b = sb.run_trials("sum_exp", "sobol", dim=2, n=64, trials=4, seed=0,
    ...                   technique=sb.techniques.get("plain"))
    >>> bool((a.estimates == b.estimates).all())
    True
    """

    def _parts(self, n, layout, dim):
        return [Part(n, dim, layout)]

    def _statistics(self, index, f, warp, u):
        values, x, _ = weighted(f, warp, u)
        return values, x

    def _combine(self, means):
        return means[0][:, 0]
