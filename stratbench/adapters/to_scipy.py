"""A stratbench layout as a ``scipy.stats.qmc.QMCEngine``.

Semantics across calls: a layout builds *sets* of a fixed n (a jittered set of 64 points is
not the first 64 points of a longer sequence), so each ``random(n)`` call returns one fresh
randomized set of n points, trial t of the engine's seed, and advances t by one.
``fast_forward(n)`` is ``random(n)`` with the points thrown away (scipy's own definition): it
advances t by one. ``reset()`` returns to trial 0, so the same calls give the same sets again.
Trial t's set is the one a stratbench run of the same seed uses in trial t.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import qmc

from ..core.errors import StratbenchTypeError
from ..core.params import count
from ..samplers import resolve

#: exclusive upper bound of a seed drawn from a numpy Generator (``qmc_quad``'s re-seeding)
SEED_BOUND = 2**63


def _seed(seed) -> int:
    if seed is None:
        return int(np.random.default_rng().integers(SEED_BOUND))
    if isinstance(seed, np.random.Generator):
        return int(seed.integers(SEED_BOUND))
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0:
        return int(seed)
    raise StratbenchTypeError(f"seed must be an int >= 0, a numpy Generator or None, got "
                              f"{seed!r}")


class LayoutEngine(qmc.QMCEngine):
    """A stratbench layout behind scipy's ``QMCEngine`` interface.

    Each ``random(n)`` is one trial's set of n points (the trial index then advances; see the
    module docstring), so ``qmc.discrepancy``, ``qmc.scale`` and ``scipy.integrate.qmc_quad``
    take it as they take ``qmc.Sobol``. ``qmc_quad`` rebuilds the engine per estimate from
    ``_init_quad`` with a spawned generator as ``seed``: every estimate is then an
    independent set.

    Parameters
    ----------
    d : int
        Dimension of the cube.
    layout : str or Sampler, default "jittered"
        A registered layout name (built with ``params``) or a Sampler instance.
    seed : int, numpy.random.Generator or None, optional
        The run's seed (an int >= 0: the suite's seeds); a Generator gives one drawn from it,
        None one drawn from the OS.
    rng : int, numpy.random.Generator or None, optional
        scipy's newer name for ``seed`` (used where ``seed`` is None).
    **params
        The layout's parameters, when ``layout`` is a name.

    Attributes
    ----------
    layout : Sampler
        The layout built.
    seed : int
        The seed its sets are drawn with.
    trial : int
        The trial the next ``random`` call returns.

    Raises
    ------
    UnknownNameError
        For a layout name that is not registered.
    StratbenchTypeError
        For a bad seed, a parameter given with an instance, or a layout that is neither.
    """

    def __init__(self, d, *, layout="jittered", seed=None, rng=None, **params):
        self.layout = resolve(layout, **params)
        self.seed = _seed(rng if seed is None else seed)
        self.trial = 0
        super().__init__(d=count(d, "d"), rng=self.seed)
        self._init_quad = {"d": self.d, "layout": self.layout}

    def _points(self, n: int, trial: int) -> np.ndarray:
        return self.layout.sample_range(n, self.d, 0, n, seed=self.seed,
                                        first_trial=trial)[0].numpy()

    def _random(self, n=1, *, workers=1):
        n = count(n, "n", minimum=0)
        if n == 0:
            return np.empty((0, self.d))
        points = self._points(n, self.trial)
        self.trial += 1
        return points

    def random(self, n=1, *, workers=1):
        """One fresh randomized set of ``n`` points: the next trial's.

        Parameters
        ----------
        n : int, default 1
            Points in the set; must be admissible for the layout (``n = 2^m`` for sobol).
        workers : int, default 1
            Ignored (scipy's signature).

        Returns
        -------
        numpy.ndarray
            ``(n, d)`` float64 points in the open cube.

        Raises
        ------
        InadmissibleSampleCount
            For an ``n`` the layout does not admit (a ``ValueError``; it names the nearest).
        """
        return super().random(n, workers=workers)

    def reset(self):
        """Back to trial 0: the same calls give the same sets again.

        Returns
        -------
        LayoutEngine
            The engine itself.
        """
        super().reset()
        self.trial = 0
        return self

    def fast_forward(self, n):
        """Skip what ``random(n)`` would return: advance one trial (sets are of fixed n).

        Parameters
        ----------
        n : int
            Points of the skipped set (checked as ``random`` checks them).

        Returns
        -------
        LayoutEngine
            The engine itself.
        """
        n = count(n, "n", minimum=0)
        if n:
            self.layout.check(n, self.d)
            self.trial += 1
            self.num_generated += n
        return self


def scipy_engine(layout, d, seed=None, **params) -> LayoutEngine:
    """A layout as a ``scipy.stats.qmc.QMCEngine`` (a :class:`LayoutEngine`).

    Parameters
    ----------
    layout : str or Sampler
        A registered layout name or a Sampler instance.
    d : int
        Dimension of the cube.
    seed : int, numpy.random.Generator or None, optional
        The seed of the sets (trial t of this seed is the set a run of it uses in trial t).
    **params
        The layout's parameters, when ``layout`` is a name.

    Returns
    -------
    LayoutEngine
        The engine; each ``random(n)`` is a fresh randomized set of n points.

    Raises
    ------
    UnknownNameError
        For a layout name that is not registered.
    StratbenchTypeError
        For a bad seed or parameter.

    Examples
    --------
    >>> from scipy.stats import qmc
    >>> from stratbench.adapters import scipy_engine
    >>> engine = scipy_engine("jittered", 2, seed=0)
    >>> qmc.discrepancy(engine.random(64)) < qmc.discrepancy(
    ...     scipy_engine("independent", 2, seed=0).random(64))
    True
    """
    return LayoutEngine(d, layout=layout, seed=seed, **params)
