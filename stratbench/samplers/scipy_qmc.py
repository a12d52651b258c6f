"""Any ``scipy.stats.qmc`` engine as a layout: ``scipy`` with ``engine: Sobol | Halton | ...``."""

from __future__ import annotations

import difflib
import inspect

import numpy as np

from ..core.errors import StratbenchTypeError, StratbenchValueError
from ..core.params import choice
from .base import Sampler
from .foreign_points import ForeignPoints
from .halton import Halton
from .latin_hypercube import LatinHypercube
from .poisson_disk import PoissonDisk, min_distance
from .sobol import Sobol

#: the engine keywords the layout sets itself: the dimension and each trial's generator
OWN_KEYWORDS = ("d", "rng", "seed")
#: engine keywords that would leave the unit cube
REFUSED_KEYWORDS = ("l_bounds", "u_bounds")
#: PoissonDisk without a ``radius``: this share of the densest packing's distance for n
#: points (:func:`~stratbench.samplers.poisson_disk.min_distance`), which dart throwing fills
POISSON_RELATIVE_RADIUS = 0.25


def engine_names() -> tuple[str, ...]:
    """The ``scipy.stats.qmc`` engines the layout runs.

    Returns
    -------
    tuple of str
        The names of the ``QMCEngine`` subclasses ``scipy.stats.qmc`` exports (``Sobol``,
        ``Halton``, ``LatinHypercube``, ``PoissonDisk`` in scipy 1.17), sorted.
    """
    from scipy.stats import qmc

    return tuple(sorted(name for name in dir(qmc)
                        if isinstance(getattr(qmc, name), type)
                        and issubclass(getattr(qmc, name), qmc.QMCEngine)
                        and getattr(qmc, name) is not qmc.QMCEngine))


def _twin(engine: str, options: dict) -> Sampler | None:
    """The built-in layout whose construction the engine shares (its strata, counts and
    theory), or None where the options take the points off it (an ``optimization``)."""
    if options.get("optimization") is not None:
        return None
    scramble = options.get("scramble", True)
    if engine == "Sobol":
        return Sobol("lms" if scramble else "none")  # scipy: LMS + digital shift
    if engine == "Halton":
        return Halton("permute_digits" if scramble else "none")  # Owen 2017's permutations
    if engine == "LatinHypercube":
        return LatinHypercube(centered=not scramble)
    if engine == "PoissonDisk":
        return PoissonDisk()
    return None


def _is_prime(p: int) -> bool:
    return p >= 2 and all(p % k for k in range(2, int(p**0.5) + 1))


class ScipyQMC(ForeignPoints):
    """A ``scipy.stats.qmc`` engine, run with a fresh engine per trial seeded from the trial.

    Set k is ``engine(d=dim, rng=numpy.random.default_rng(SeedSequence(words)), **options)
    .random(n)``, ``words`` four 32-bit words drawn from trial k's generator alone, so the
    suite's (seed, trial) stream contract holds: trial t of seed s is the same set on any
    worker, in any batch.

    Strata, admissible counts and theory are those of the built-in layout the engine's
    construction matches: ``Sobol`` is ``sobol`` (``scramble: true`` is scipy's linear matrix
    scramble with a digital shift, the built-in ``lms``; n = 2^m), ``Halton`` is ``halton``
    (random digit permutations, Owen 2017), ``LatinHypercube`` is ``latin_hypercube`` (with
    ``strength: 2``: n = p^2, p prime, dim <= p + 1), ``PoissonDisk`` is ``poisson_disk``'s
    theory. An ``optimization`` moves points off those structures: the layout then declares
    no strata and plain Monte Carlo's rates.

    Parameters
    ----------
    engine : str, default "Sobol"
        A ``QMCEngine`` subclass of ``scipy.stats.qmc`` by name (:func:`engine_names`).
    **options
        The engine's own keywords (``scramble``, ``optimization``, ``strength``, ``radius``,
        ``ncandidates``, ...), passed on unchanged. ``d`` and ``rng`` are the layout's;
        ``l_bounds``/``u_bounds`` are refused (points live in the unit cube). PoissonDisk
        without ``radius`` gets a quarter of the densest packing's distance for n points in
        dim, which scipy's dart throwing fills.

    Raises
    ------
    StratbenchValueError
        For an unknown engine or an engine option that scipy rejects.
    StratbenchTypeError
        For an option the engine does not take (with a did-you-mean).

    Notes
    -----
    A PoissonDisk set that runs out of room before n points raises
    :class:`~stratbench.core.errors.StratbenchValueError` naming ``radius`` (scipy returns
    fewer points; the suite never pads a set).

    References
    ----------
    .. [1] P. Virtanen et al., "SciPy 1.0: fundamental algorithms for scientific computing in
       Python", Nature Methods 17, 2020 (``scipy.stats.qmc``: P. T. Roy et al., 2023,
       "Quasi-Monte Carlo methods in Python", Journal of Open Source Software 8(84)).
    .. [2] A. B. Owen, "A randomized Halton algorithm in R", arXiv:1706.02808, 2017.
    """

    library = "scipy"

    def __init__(self, engine: str = "Sobol", **options):
        self.engine = choice(engine, "engine", "scipy", engine_names())
        from scipy.stats import qmc

        accepted = [k for k in inspect.signature(getattr(qmc, self.engine).__init__).parameters
                    if k not in ("self", *OWN_KEYWORDS)]
        for key in options:
            if key in OWN_KEYWORDS:
                raise StratbenchTypeError(f"scipy: {key!r} is set by the layout (the dimension "
                                          f"and each trial's own generator); leave it out")
            if key in REFUSED_KEYWORDS or key not in accepted:
                close = difflib.get_close_matches(key, accepted, n=1, cutoff=0.5)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                valid = ", ".join(k for k in accepted if k not in REFUSED_KEYWORDS)
                raise StratbenchTypeError(f"scipy engine {self.engine} has no option "
                                          f"{key!r}{hint}; valid: {valid}")
        self.options = dict(options)
        try:
            self._engine(2, 16, np.random.default_rng(0))
        except (TypeError, ValueError) as exc:
            raise StratbenchValueError(f"scipy engine {self.engine} rejects options "
                                       f"{self.options}: {exc}") from None
        self.twin = _twin(self.engine, self.options)

    def _engine(self, dim: int, n: int, rng: np.random.Generator):
        from scipy.stats import qmc

        options = dict(self.options)
        if self.engine == "PoissonDisk" and "radius" not in options:
            options["radius"] = min(min_distance(n, dim, POISSON_RELATIVE_RADIUS), 1.0)
        return getattr(qmc, self.engine)(d=dim, rng=rng, **options)

    def _strength(self) -> int:
        return int(self.options.get("strength", 1)) if self.engine == "LatinHypercube" else 1

    def admits(self, n, dim):
        if self._strength() == 2:
            p = round(n**0.5)
            return p * p == n and _is_prime(p) and dim <= p + 1
        return super().admits(n, dim)

    def nearest(self, n, dim):
        if self._strength() == 2:
            below = [p * p for p in range(2, int(n**0.5) + 1) if _is_prime(p) and dim <= p + 1]
            above = next(p * p for p in range(max(2, int(n**0.5)), 2 * n + 3)
                         if _is_prime(p) and dim <= p + 1 and p * p >= n)
            return sorted(set(below[-1:] + [above]))
        return super().nearest(n, dim)

    def admissible_rule(self, dim):
        if self._strength() == 2:
            return f"n = p^2, p a prime with p + 1 >= {dim}"
        return super().admissible_rule(dim)

    def strata(self, n, dim):
        return [] if self.engine == "PoissonDisk" else super().strata(n, dim)

    def _draw(self, n, dim, seed):
        return self._engine(dim, n, np.random.default_rng(seed)).random(n)

    def _shortfall_hint(self):
        return " (its radius leaves no room): give a smaller 'radius'"

