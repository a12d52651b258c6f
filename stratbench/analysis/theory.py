"""Expected convergence slopes of the variance, Var ~ N^slope: each layout declares its own
(:meth:`stratbench.samplers.Sampler.expected_slope`); this module looks the layout up and asks.
"""

from __future__ import annotations

import inspect
import math

from .. import samplers as _samplers
from ..core.errors import StratbenchTypeError
from ..core.markdown_table import markdown_table
from ..samplers.foreign_points import ForeignPoints
from ..samplers.rates import DISCONTINUOUS, SMOOTH


def expected_slope(sampler, smoothness: str, dim: int, *, additive: bool = False,
                   **params) -> float | None:
    """The theoretical slope of log variance against log N.

    Parameters
    ----------
    sampler : str or Sampler
        A registered layout name (built with ``params``) or a Sampler instance, whose own
        :meth:`~stratbench.samplers.Sampler.expected_slope` answers.
    smoothness : {"smooth", "discontinuous", "singular"}
        The integrand class (after any warp: the class of f(T(u)) / p(T(u)) on the cube).
    dim : int
        Dimension of the stratified unit cube.
    additive : bool
        The integrand is a sum of one-dimensional functions.
    **params
        Parameters of a layout given by name (e.g. ``block_size=1`` for ``padded``).

    Returns
    -------
    float or None
        The slope, or None where the layout's theory gives no rate.

    Raises
    ------
    UnknownNameError
        For a name that is not registered (with a did-you-mean).

    Examples
    --------
    >>> round(expected_slope("jittered", "smooth", dim=3), 4)
    -1.6667
    >>> expected_slope("padded", "smooth", 4, additive=True, block_size=1)
    -3.0
    """
    if isinstance(sampler, str):
        sampler = _samplers.get(sampler, **params)
    elif not isinstance(sampler, _samplers.Sampler):
        raise StratbenchTypeError(
            f"sampler must be a registered name or a Sampler, got {type(sampler).__name__}")
    return sampler.theory(smoothness, dim, additive)


def halving_factor(slope: float | None) -> float | None:
    """Samples needed to halve the variance at this slope: 2^(1/|slope|).

    Parameters
    ----------
    slope : float or None
        Slope of log variance against log N.

    Returns
    -------
    float or None
        The factor by which N must grow to halve the variance; None when halving is
        impossible: no slope, or a slope >= 0 (the variance does not fall).

    Examples
    --------
    >>> round(halving_factor(-2.0), 4)
    1.4142
    >>> halving_factor(0.5) is None
    True
    """
    if slope is None or not math.isfinite(slope) or slope >= 0:
        return None
    return 2.0 ** (-1.0 / slope)


#: dimensions shown in the theory table
TABLE_DIMS = (1, 2, 3, 4, 6)


def _slope_text(value: float | None) -> str:
    return "—" if value is None else f"{value:.3g}"


def _source(layout) -> str:
    """The layout's own statement of its theory (``rate_source``), on one line."""
    return " ".join(layout.rate_source.split()) or "no rate declared"


def _rate_text(layout, smoothness: str, dim: int, additive: bool = False) -> str:
    """The declared slope, with " + log" where the layout declares a log factor."""
    text = _slope_text(layout.theory(smoothness, dim, additive))
    return text + " + log" if layout.log_power(smoothness, dim, additive) > 0 else text


def native_layouts() -> list[str]:
    """The registered layouts with a theory of their own, in registration order.

    Returns
    -------
    list of str
        Every registered name but those of another library's generators (``scipy``,
        ``qmcpy``: :class:`~stratbench.samplers.foreign_points.ForeignPoints`), which state
        the theory of the built-in layout they match, whose row it is.
    """
    return [name for name in _samplers.registry.registered()
            if not issubclass(_samplers.lookup(name), ForeignPoints)]


def theory_rows(names=None) -> list[list[str]]:
    """One row per registered layout (default parameters), asked for its own theory.

    Parameters
    ----------
    names : sequence of str, optional
        Registered layout names, in table order (default: :func:`native_layouts`).

    Returns
    -------
    list of list of str
        Per layout: its name; smooth and discontinuous slopes for d in :data:`TABLE_DIMS` (a
        trailing "+ log" where the layout declares a log factor); additive smooth in d = 4;
        the source (the layout's :attr:`~stratbench.samplers.Sampler.rate_source`). A layout
        that cannot be built without arguments (``from_file``) gets dashes and what it needs.
    """
    rows = []
    for name in names or native_layouts():
        if name not in _samplers.buildable():  # e.g. from_file: its sets come with its path
            needs = [k for k, p in _samplers.parameters(name).items()
                     if p.default is inspect.Parameter.empty]
            rows.append([name, "—", "—", "—", f"no rate declared (needs {', '.join(needs)})"])
            continue
        layout = _samplers.get(name)
        row = [name]
        for smoothness in (SMOOTH, DISCONTINUOUS):
            row.append(", ".join(_rate_text(layout, smoothness, dim) for dim in TABLE_DIMS))
        row.append(_rate_text(layout, SMOOTH, 4, additive=True))
        row.append(_source(layout))
        rows.append(row)
    return rows


def theory_table(names=None) -> str:
    """The theory table as markdown, generated from the layouts themselves.

    Parameters
    ----------
    names : sequence of str, optional
        Registered layout names, in table order (default: :func:`native_layouts`).

    Returns
    -------
    str
        A GitHub-flavoured markdown table of :func:`theory_rows`.

    Examples
    --------
    >>> "| jittered |" in theory_table(["jittered"])
    True
    """
    dims = ", ".join(str(d) for d in TABLE_DIMS)
    header = ["layout", f"smooth, d = {dims}", f"discontinuous, d = {dims}",
              "additive smooth, d = 4", "source"]
    return markdown_table(header, theory_rows(names))
