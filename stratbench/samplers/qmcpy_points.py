"""QMCPy's discrete distributions as a layout: ``qmcpy`` with ``distribution: DigitalNetB2 |
Lattice | Halton | IIDStdUniform`` (the ``qmcpy`` extra)."""

from __future__ import annotations

import difflib
import inspect

from ..core.errors import StratbenchTypeError, StratbenchValueError
from ..core.params import choice
from .base import Sampler
from .foreign_points import ForeignPoints
from .halton import Halton
from .independent import Independent
from .lattice import Lattice
from .sobol import Sobol

#: the distributions the layout runs (QMCPy 2.x's unit-cube generators)
DISTRIBUTIONS = ("DigitalNetB2", "Lattice", "Halton", "IIDStdUniform")
#: keywords the layout sets itself: the dimension, the trial's seed, one set per call
OWN_KEYWORDS = ("dimension", "seed", "replications")


def _twin(distribution: str, options: dict) -> Sampler | None:
    """The built-in layout of the same construction under QMCPy's default randomization, or
    None for other randomizations or generating tables."""
    defaults = {"DigitalNetB2": {"randomize": "LMS DS", "order": "RADICAL INVERSE"},
                "Lattice": {"randomize": "SHIFT", "order": "RADICAL INVERSE"},
                "Halton": {"randomize": "LMS DP"}, "IIDStdUniform": {}}[distribution]
    if any(options.get(k, v) != v for k, v in defaults.items()):
        return None
    if distribution == "DigitalNetB2":
        return Sobol("lms")  # Joe-Kuo directions, linear matrix scramble + digital shift
    if distribution == "Lattice":
        return Lattice()  # n = 2^m in radical-inverse order, one uniform shift
    if distribution == "Halton":
        return Halton("permute_digits")  # rates only (None beyond 1D)
    return Independent()


class QMCPyPoints(ForeignPoints):
    """A QMCPy discrete distribution, a fresh one per trial seeded from the trial.

    Set k is ``Distribution(dimension=dim, seed=SeedSequence(words), **options)(n)``, the
    first n points of the randomized sequence, ``words`` drawn from trial k's generator
    alone (the suite's (seed, trial) stream contract). Strata, counts and theory are the
    built-in layout's the construction matches under QMCPy's default randomization:
    ``DigitalNetB2`` is ``sobol`` (``LMS DS``: linear matrix scramble and digital shift;
    n = 2^m), ``Lattice`` is ``lattice`` (a uniform shift; n = 2^m; QMCPy's own generating
    vector), ``Halton`` takes ``halton``'s rates without its strata (QMCPy's ``LMS DP``
    scramble is not the built-in's), ``IIDStdUniform`` is ``independent``. Other
    randomizations declare no strata and plain Monte Carlo's rates.

    Parameters
    ----------
    distribution : str, default "DigitalNetB2"
        One of :data:`DISTRIBUTIONS`.
    **options
        The distribution's own keywords (``randomize``, ``order``, ``generating_matrices``,
        ...); ``dimension``, ``seed`` and ``replications`` are the layout's.

    Raises
    ------
    StratbenchValueError
        For an unknown distribution, QMCPy not installed, or options QMCPy rejects.
    StratbenchTypeError
        For an option the distribution does not take (with a did-you-mean).

    References
    ----------
    .. [1] S.-C. T. Choi, F. J. Hickernell, R. Jagadeeswaran, M. J. McCourt and A. G. Sorokin,
       "Quasi-Monte Carlo software", in Monte Carlo and Quasi-Monte Carlo Methods 2020,
       Springer, 2022.
    """

    library = "qmcpy"
    #: QMCPy builds a generator in a few ms: the battery draws a tenth of its sets
    battery_scale = 0.1

    def __init__(self, distribution: str = "DigitalNetB2", **options):
        self.engine = choice(distribution, "distribution", "qmcpy", DISTRIBUTIONS)
        cls = _distribution_class(self.engine)
        accepted = [k for k in inspect.signature(cls.__init__).parameters
                    if k not in ("self", *OWN_KEYWORDS) and not k.startswith("_")]
        for key in options:
            if key in OWN_KEYWORDS:
                raise StratbenchTypeError(f"qmcpy: {key!r} is set by the layout; leave it out")
            if key not in accepted:
                close = difflib.get_close_matches(key, accepted, n=1, cutoff=0.5)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise StratbenchTypeError(f"qmcpy distribution {self.engine} has no option "
                                          f"{key!r}{hint}; valid: {', '.join(accepted)}")
        self.options = dict(options)
        try:
            cls(dimension=2, seed=0, **self.options)(4)
        except Exception as exc:  # QMCPy raises its own ParameterError and others
            raise StratbenchValueError(f"qmcpy distribution {self.engine} rejects options "
                                       f"{self.options}: {type(exc).__name__}: {exc}") from None
        self.twin = _twin(self.engine, self.options)

    def strata(self, n, dim):
        return [] if self.engine == "Halton" else super().strata(n, dim)

    def admits(self, n, dim):
        if self.engine in ("DigitalNetB2", "Lattice"):  # radical-inverse order: n = 2^m
            return n >= 1 and n & (n - 1) == 0 and n <= 2**30
        return n >= 1

    def nearest(self, n, dim):
        if self.engine in ("DigitalNetB2", "Lattice"):
            return Sobol().nearest(n, dim)
        return [max(1, n)]

    def admissible_rule(self, dim):
        return "n = 2^m" if self.engine in ("DigitalNetB2", "Lattice") else "any n >= 1"

    def _draw(self, n, dim, seed):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # QMCPy's notes on n and on default randomization
            return _distribution_class(self.engine)(dimension=dim, seed=seed, **self.options)(n)


def _distribution_class(name: str):
    try:
        import qmcpy
    except ImportError as exc:
        raise StratbenchValueError(f"the qmcpy layout needs QMCPy ({exc}): "
                                   f"pip install 'stratbench[qmcpy]'") from None
    return getattr(qmcpy, name)
