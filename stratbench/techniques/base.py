"""The Technique base class: how a trial turns its integrand evaluations into one estimate.

A technique splits a trial's ``n`` integrand evaluations into *parts*, each a point set the
layout draws (:class:`Part`: its size, its dimension, the layout, and which stream it draws
from); for every point of a part it forms a few per-point *statistics* (the weighted value
``f(T(u)) / p(T(u))``, control values, their products); the engine averages every statistic
over each part's points, chunk by chunk exactly as it averages the plain estimate; the
technique then *combines* the per-trial means into the trial's estimate. Every statistic the
engine sees is a mean over points, so a technique inherits the engine's guarantees: a trial's
estimate is a function of ``(seed, trial)`` alone, whatever the chunk size, memory budget or
thread count.

Subclassing
-----------
Validate parameters in ``__init__`` (constructor keywords are the YAML parameters), then write

* ``_parts(n, layout, dim) -> list[Part]``: the point sets of one trial; their integrand
  evaluations must add up to ``n`` (the base class checks it, and checks each part's size
  against its layout, naming the nearest admissible ``n`` of the technique);
* ``_statistics(index, f, warp, u) -> (values, x)``: for part ``index`` and its uniforms
  ``u`` of shape ``(rows, m, part.dim)``, the per-point statistics ``(rows, m, s)`` and the
  points ``x`` the integrand saw (for error messages);
* ``_combine(means) -> (trials,)``: the estimate from the per-part means, each
  ``(trials, s)``.

Override ``_bind(f, warp, dim)`` to build what depends on the integrand (a control function
in ``dim`` dimensions), ``admissible_rule`` and ``_nearest`` for messages. Register with
``register("name")`` in ``stratbench/techniques/__init__.py`` (a plugin calls
``stratbench.techniques.register`` the same way).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import torch

from ..core.errors import InadmissibleSampleCount, StratbenchValueError
from ..core.params import count
from ..core.streams import derive_seed
from ..samplers import Sampler


@dataclass(frozen=True)
class Part:
    """One point set of a trial.

    Attributes
    ----------
    n : int
        Points the layout draws for this part.
    dim : int
        Dimension of the cube the layout stratifies for this part (``dim``, or ``dim + 1``
        where a coordinate chooses among warps).
    layout : Sampler
        The layout that draws the part's points.
    stream : int
        Which stream the part draws from: 0 is the trial's own stream (the plain estimate's
        points), ``k > 0`` an independent stream of its own (see :func:`part_seed`).
    evaluations : int
        Integrand evaluations per point (2 for an antithetic pair).
    """

    n: int
    dim: int
    layout: Sampler
    stream: int = 0
    evaluations: int = 1

    @property
    def cost(self) -> int:
        """Integrand evaluations of the part, ``n * evaluations``."""
        return self.n * self.evaluations


def part_seed(seed: int, stream: int) -> int:
    """The seed of a part's stream.

    Parameters
    ----------
    seed : int
        The run's seed.
    stream : int
        The part's :attr:`Part.stream`.

    Returns
    -------
    int
        ``seed`` itself for stream 0 (so a technique's first part draws the very points the
        plain estimate draws), else ``derive_seed(seed, "technique part", stream)``.
    """
    return seed if stream == 0 else derive_seed(seed, "technique part", stream)


class Technique(ABC):
    """A variance-reduction technique applied on top of a layout (and a warp).

    Attributes
    ----------
    name : str
        The registered name (set by the registry's decorator).
    uses_warp : bool
        Whether the technique takes the run's ``warp`` (mis brings its own warps).
    """

    name: ClassVar[str] = "technique"
    uses_warp: ClassVar[bool] = True

    # -- the point sets -------------------------------------------------------------------
    def parts(self, n: int, layout: Sampler, dim: int) -> list[Part]:
        """The point sets of one trial of ``n`` integrand evaluations.

        Parameters
        ----------
        n : int
            Integrand evaluations per trial (>= 1).
        layout : Sampler
            The run's layout.
        dim : int
            Dimension of the integrand's unit cube.

        Returns
        -------
        list of Part
            The parts; their evaluations add up to ``n``.

        Raises
        ------
        InadmissibleSampleCount
            If the technique cannot spend exactly ``n`` evaluations with this layout; the
            message gives the rule and the nearest admissible ``n``.
        """
        n, dim = count(n, "n"), count(dim, "dim")
        parts = self._parts(n, layout, dim) if self._splits(n, layout, dim) else None
        if parts is not None:
            if sum(p.cost for p in parts) != n:
                raise StratbenchValueError(
                    f"technique {self.name} spends {sum(p.cost for p in parts)} evaluations "
                    f"for n {n}")
            if all(p.layout.admits(p.n, p.dim) for p in parts):
                return parts
        nearest = self.nearest(n, layout, dim)
        shown = ", ".join(str(m) for m in nearest) or "none"
        raise InadmissibleSampleCount(
            f"technique {self.name} with layout {layout.name} needs "
            f"{self.admissible_rule(layout, dim)}; got {n} for dim {dim} (nearest: {shown})",
            n, nearest)

    def _splits(self, n: int, layout: Sampler, dim: int) -> bool:
        """Whether ``n`` splits into parts at all (before the layouts check the sizes)."""
        return True

    def admits(self, n: int, layout: Sampler, dim: int) -> bool:
        """Whether ``n`` evaluations are admissible for the technique with ``layout``.

        Parameters
        ----------
        n : int
            Integrand evaluations per trial.
        layout : Sampler
            The run's layout.
        dim : int
            Dimension of the integrand's unit cube.

        Returns
        -------
        bool
            True if :meth:`parts` accepts ``n``.
        """
        try:
            self.parts(n, layout, dim)
        except InadmissibleSampleCount:
            return False
        return True

    def nearest(self, n: int, layout: Sampler, dim: int) -> list[int]:
        """The admissible counts closest to ``n``, for messages and rounding.

        Parameters
        ----------
        n : int
            A requested number of evaluations.
        layout : Sampler
            The run's layout.
        dim : int
            Dimension of the integrand's unit cube.

        Returns
        -------
        list of int
            The nearest admissible count below ``n`` and the nearest above (either may be
            missing); ``[n]`` if ``n`` is admissible.
        """
        found = sorted({m for m in self._nearest(n, layout, dim)
                        if m >= 1 and self._admits_quietly(m, layout, dim)})
        below = [m for m in found if m <= n]
        above = [m for m in found if m > n]
        if below and below[-1] == n:
            return [n]
        return ([below[-1]] if below else []) + ([above[0]] if above else [])

    def _admits_quietly(self, m, layout, dim) -> bool:
        try:
            return self._splits(m, layout, dim) and all(
                p.layout.admits(p.n, p.dim) for p in self._parts(m, layout, dim))
        except (TypeError, ValueError):
            return False

    def _nearest(self, n: int, layout: Sampler, dim: int) -> list[int]:
        """Candidate counts near ``n`` (filtered by admissibility); default: the layout's."""
        return layout.nearest(n, dim)

    def admissible_rule(self, layout: Sampler, dim: int) -> str:
        """The admissible counts in words, for error messages.

        Parameters
        ----------
        layout : Sampler
            The run's layout.
        dim : int
            Dimension of the integrand's unit cube.

        Returns
        -------
        str
            The default is the layout's own rule.
        """
        return layout.admissible_rule(dim)

    def round_n(self, n: int, layout: Sampler, dim: int) -> int:
        """The admissible count nearest to ``n`` in log scale (ties go up).

        Parameters
        ----------
        n : int
            A requested number of evaluations, >= 1.
        layout : Sampler
            The run's layout.
        dim : int
            Dimension of the integrand's unit cube.

        Returns
        -------
        int
            ``n`` if admissible, else the count of :meth:`nearest` closest in ``log n``.

        Raises
        ------
        StratbenchValueError
            If no count near ``n`` is admissible.
        """
        if self.admits(n, layout, dim):
            return n
        options = self.nearest(n, layout, dim)
        if not options:
            raise StratbenchValueError(
                f"technique {self.name} with layout {layout.name} admits no n near {n} in "
                f"dim {dim}")
        return min(options, key=lambda m: (abs(math.log(m / n)), -m))

    def round_ns(self, ns, layout: Sampler, dim: int) -> list[tuple[int, int]]:
        """Round a sweep's counts to admissible ones (see :meth:`round_n`).

        Parameters
        ----------
        ns : iterable of int
            Requested counts.
        layout : Sampler
            The run's layout.
        dim : int
            Dimension of the integrand's unit cube.

        Returns
        -------
        list of tuple of (int, int)
            ``(requested, used)`` pairs by increasing used n, repeats of a used n dropped.
        """
        seen, pairs = set(), []
        for requested in ns:
            used = self.round_n(count(requested, "ns"), layout, dim)
            if used not in seen:
                seen.add(used)
                pairs.append((requested, used))
        return sorted(pairs, key=lambda pair: pair[1])

    @abstractmethod
    def _parts(self, n: int, layout: Sampler, dim: int) -> list[Part]: ...

    # -- binding to a cell ----------------------------------------------------------------
    def bind(self, f, warp, dim: int) -> None:
        """Prepare for a cell: build what depends on the integrand and the dimension.

        Parameters
        ----------
        f : Integrand
            The cell's integrand.
        warp : Warp
            The cell's warp (the integrand domain's uniform warp by default).
        dim : int
            Dimension of the integrand's unit cube.

        Raises
        ------
        StratbenchTypeError, StratbenchValueError
            If the technique's parameters do not fit the integrand (a control function of
            another dimension, a warp that does not map onto the integrand's domain).
        """
        self._bind(f, warp, dim)

    def _bind(self, f, warp, dim: int) -> None:
        return None

    # -- per-point statistics and the estimate --------------------------------------------
    def statistics(self, index: int, f, warp, u: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The per-point statistics of part ``index`` at its uniforms.

        Parameters
        ----------
        index : int
            The part's position in :meth:`parts`.
        f : Integrand
            The cell's integrand (bound with :meth:`bind`).
        warp : Warp
            The cell's warp.
        u : torch.Tensor
            ``(rows, m, part_dim)`` uniforms of the part's layout.

        Returns
        -------
        tuple of (torch.Tensor, torch.Tensor)
            float64 ``(rows, m, s)`` statistics, and the ``(rows, m, point_dim)`` points the
            integrand was evaluated at (for messages).

        Raises
        ------
        StratbenchValueError
            If the subclass returns statistics of another leading shape.
        """
        values, x = self._statistics(index, f, warp, u)
        if values.dim() == 2:
            values = values.unsqueeze(-1)
        if values.shape[:2] != u.shape[:2]:
            raise StratbenchValueError(
                f"technique {self.name} returned statistics of shape {tuple(values.shape)} for "
                f"points of shape {tuple(u.shape)}")
        return values.to(torch.float64), x

    @abstractmethod
    def _statistics(self, index: int, f, warp, u: torch.Tensor): ...

    def combine(self, means: list[torch.Tensor]) -> torch.Tensor:
        """Each trial's estimate from the per-part means of its statistics.

        Parameters
        ----------
        means : list of torch.Tensor
            One float64 ``(trials, s)`` table per part, in the order of :meth:`parts`.

        Returns
        -------
        torch.Tensor
            float64 ``(trials,)``: the estimates.

        Raises
        ------
        StratbenchValueError
            If the subclass returns another shape.
        """
        estimates = self._combine(means).to(torch.float64)
        if estimates.shape != means[0].shape[:1]:
            raise StratbenchValueError(
                f"technique {self.name} combined {tuple(means[0].shape)} means into shape "
                f"{tuple(estimates.shape)}")
        return estimates

    @abstractmethod
    def _combine(self, means: list[torch.Tensor]) -> torch.Tensor: ...

    @property
    def label(self) -> str:
        """The technique in words, for results and messages (its name)."""
        return self.name

    def composition(self, layout: str) -> str:
        """How the technique composes with a layout, in words (for reports).

        Parameters
        ----------
        layout : str
            A layout's registered name.

        Returns
        -------
        str
            Why the technique can or cannot add to what the layout's stratification already
            does; ``""`` where there is nothing to say.
        """
        return ""

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in vars(self).items() if not k.startswith("_"))
        return f"{type(self).__name__}({params})"


def weighted(f, warp, u: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``f(T(u)) / p(T(u))`` at uniforms ``u``, as the plain estimate forms it.

    Parameters
    ----------
    f : Integrand
        The integrand.
    warp : Warp
        The warp ``T``.
    u : torch.Tensor
        ``(..., dim)`` uniforms.

    Returns
    -------
    tuple of torch.Tensor
        The values ``(...)``, the points ``x = T(u)`` and the weights ``1 / p(x)`` (None for
        the identity warp).
    """
    x = warp.forward(u)
    if warp.is_identity:
        return f(x), x, None
    w = warp.weight(u, x)
    return f(x) * w, x, w
