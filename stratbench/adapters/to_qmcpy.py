"""A stratbench layout as a QMCPy discrete distribution (the ``qmcpy`` extra).

Semantics: replication r (or, without ``replications``, the only one) is trial r of the
distribution's seed, as a stratbench run of that seed draws it; ``dist(n)`` is that trial's
set of n points, ``dist(n_min=a, n_max=b)`` points a..b-1 of the trial's b-point set (a layout
builds sets of a fixed n: a 64-point jittered set does not extend a 16-point one). Each call
returns the same sets for the same arguments; a new randomization is a new seed (QMCPy's
``spawn`` gives one).
"""

from __future__ import annotations

import numpy as np
from qmcpy.discrete_distribution.abstract_discrete_distribution import \
    AbstractLDDiscreteDistribution

from ..core.errors import StratbenchTypeError
from ..core.params import count
from ..samplers import resolve

#: exclusive bound of a seed drawn from a numpy SeedSequence
SEED_BOUND = 2**63


class LayoutDistribution(AbstractLDDiscreteDistribution):
    """A stratbench layout behind QMCPy's discrete-distribution interface.

    Parameters
    ----------
    dimension : int
        Dimension of the cube.
    layout : str or Sampler, default "jittered"
        A registered layout name (built with ``params``) or a Sampler instance.
    replications : int, optional
        Independent randomizations returned side by side (trials 0..r-1); None: one set,
        returned as ``(n, dimension)``.
    seed : int, numpy.random.SeedSequence or None, optional
        The run's seed (a SeedSequence or None gives one drawn from it).
    **params
        The layout's parameters, when ``layout`` is a name.

    Raises
    ------
    UnknownNameError
        For a layout name that is not registered.
    StratbenchTypeError
        For a parameter given with an instance, or a layout that is neither.
    """

    def __init__(self, dimension=1, layout="jittered", replications=None, seed=None, **params):
        self.layout = resolve(layout, **params)
        self.mimics = "StdUniform"
        self.low_discrepancy = True
        self.randomize = "STRATBENCH"  # QMCPy's stopping criteria refuse "FALSE" only
        super().__init__(count(dimension, "dimension"), replications, seed,
                         d_limit=self.layout.max_dim or np.inf, n_limit=np.inf)
        self.run_seed = (int(seed) if isinstance(seed, (int, np.integer))
                         else int(self._base_seed.generate_state(2, np.uint64)[0] >> 1))

    def _gen_samples(self, n_min, n_max, return_binary, warn):
        if return_binary:
            raise StratbenchTypeError("a stratbench layout has no binary representation")
        n_min, n_max = int(n_min), int(n_max)
        if n_max == n_min:
            return np.empty((self.replications, 0, self.d))
        return self.layout.sample_range(n_max, self.d, n_min, n_max, seed=self.run_seed,
                                        trials=self.replications).numpy()

    def _spawn(self, child_seed, dimension):
        return LayoutDistribution(dimension, layout=self.layout, seed=child_seed,
                                  replications=None if self.no_replications
                                  else self.replications)


def qmcpy_distribution(layout, d, seed=None, replications=None, **params) -> LayoutDistribution:
    """A layout as a QMCPy discrete distribution (a :class:`LayoutDistribution`).

    Parameters
    ----------
    layout : str or Sampler
        A registered layout name or a Sampler instance.
    d : int
        Dimension of the cube.
    seed : int, numpy.random.SeedSequence or None, optional
        The seed of the sets (trial t is the set a run of that int seed uses in trial t).
    replications : int, optional
        Randomizations returned side by side (trials 0..r-1).
    **params
        The layout's parameters, when ``layout`` is a name.

    Returns
    -------
    LayoutDistribution
        The distribution; ``dist(n)`` is a set of n points per replication.

    Raises
    ------
    UnknownNameError
        For a layout name that is not registered.
    """
    return LayoutDistribution(d, layout=layout, replications=replications, seed=seed, **params)
