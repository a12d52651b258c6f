"""Adapters: a stratbench layout where another library expects its own point generator.

``scipy_engine(layout, d, seed=..., **params)`` is a ``scipy.stats.qmc.QMCEngine``
(:mod:`~stratbench.adapters.to_scipy`); ``qmcpy_distribution(layout, d, seed=..., **params)``
a QMCPy discrete distribution (:mod:`~stratbench.adapters.to_qmcpy`, with the ``qmcpy``
extra). The other direction, a scipy engine or a QMCPy distribution run as a layout, is the
``scipy`` and ``qmcpy`` layouts of :mod:`stratbench.samplers`.

Each adapter draws trial t's set from the suite's (seed, trial) streams
(:meth:`stratbench.samplers.Sampler.sample_range`), so the points equal those a run of the
same seed uses in trial t.
"""

from __future__ import annotations

__all__ = ["scipy_engine", "LayoutEngine", "qmcpy_distribution"]


def __getattr__(name):
    if name in ("scipy_engine", "LayoutEngine"):
        from . import to_scipy

        return getattr(to_scipy, name)
    if name in ("qmcpy_distribution", "LayoutDistribution"):
        from . import to_qmcpy

        return getattr(to_qmcpy, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(__all__ + ["LayoutDistribution"])
