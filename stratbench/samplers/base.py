"""The Sampler base class: a strata layout of n points in the open unit cube.

Subclassing
-----------
A layout is one file and one ``register`` line (in ``stratbench/samplers/__init__.py``, or in
a plugin module named by a config's ``plugins:`` or the CLI's ``--plugin``). Write one of

``_sample(n, dim, trials, generator)``
    a float64 tensor of shape ``(trials, n, dim)`` with values in the open cube (0, 1)^dim,
    drawn only from ``generator``;
``_sample_streams(n, dim, generators)``
    ``(len(generators), n, dim)``, set k drawn only from ``generators[k]``, to vectorise over
    trials that each have their own generator.

Values at exactly 0 or 1 are nudged inside by the smallest step of the dtype; anything further
outside, or NaN, raises :class:`~stratbench.core.errors.OutsideUnitCubeError` naming the layout
and the first bad point (never clamped). Then declare what the layout promises:

``name``
    set by ``register("my_layout")``: the YAML name.
``admits(n, dim)``, ``nearest(n, dim)``, ``admissible_rule(dim)``
    which n are possible (default: any n >= 1), the admissible counts nearest a request, and
    the rule in words for messages.
``strata(n, dim)``
    the partitions the layout fills evenly (:class:`Stratification`); the conformance suite
    checks each one.
``expected_slope(smoothness, dim, additive=False)``
    the theory: the slope of log variance against log N, or None where no rate is known
    (:mod:`stratbench.samplers.rates` holds the shared ones);
``rate_source``
    that theory in a sentence or two with its sources by author and year (the theory
    table's "source" column); the class docstring's Notes and References give the details.
``log_power(smoothness, dim, additive=False)``
    the power b of a (log N)^b factor in the variance bound (scrambled nets: dim - 1; none for
    additive f, which sees the 1D projections), so that reports read a shallower fitted slope
    at practical N as a log factor, not as "slower".
``sorts``, ``exemptions``
    whether building a set sorts (its cost grows like n log n), and conformance properties the
    layout is exempt from, each with its reason.

Index-wise layouts
------------------
A layout that can build points ``[start, stop)`` of a set without the rest sets
``index_wise = True`` and writes

``_sample_range(n, dim, start, stop, keys, generators, dtype)``
    ``(len(generators), stop - start, dim)`` in ``dtype``: set k's points ``start..stop-1``,
    their per-point randomness drawn only from ``generators[k]``, anything shared by the
    whole set (permutation patterns) taken from ``keys[k]``, the int64 32-bit words
    :meth:`Sampler.key_words` asks for. A layout whose sets share more than words (a
    scramble's tables) overrides :meth:`Sampler.draw_keys` to return them, whatever their
    type, and :meth:`Sampler.key_bytes` to say their size (see :class:`RandomizedSets`).

The engine then cuts each trial into chunks of :meth:`Sampler.chunk_points` points, chunk c
drawing from a stream of ``(seed, trial, c)`` only, so any n runs in bounded memory, chunks of
one trial run on every worker thread, and estimates do not depend on the memory budget or the
thread count. Every other layout builds the whole set (one chunk); :meth:`Sampler.sample_range`
then slices it.

``stratbench.testing.check_sampler(MyLayout())`` runs the conformance suite on it::

    @register("my_layout")
    class MyLayout(Sampler):
        def _sample(self, n, dim, trials, generator):
            return torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)

        def expected_slope(self, smoothness, dim, additive=False):
            return rates.plain(smoothness, dim)
"""

from __future__ import annotations

import math
from abc import ABC
from typing import ClassVar

import torch

from ..core.errors import (InadmissibleSampleCount, LayoutOutputError, OutsideUnitCubeError,
                           StratbenchTypeError, StratbenchValueError)
from ..core.numerics import open_unit_interval
from ..core.params import count
from ..core.params import dtype as as_dtype
from . import in_place, rates
from .cell_points import drawing, widening
from .strata import FLOAT32_CELLS, Stratification, finest_count, round_into_strata


#: coordinates in one chunk of an index-wise layout (2 MiB of float64: cache-sized)
CHUNK_COORDINATES = 2**18


def integer_root(value: int, degree: int) -> int:
    """The exact integer root of ``value``: the ``M`` with ``M**degree == value``.

    Parameters
    ----------
    value : int
        The number whose root is wanted (values below 1 have none).
    degree : int
        The degree of the root, >= 1.

    Returns
    -------
    int
        ``M >= 1`` with ``M**degree == value``, or 0 if no integer has that power.
    """
    if value < 1:
        return 0
    root = round(value ** (1.0 / degree))
    for candidate in (root - 1, root, root + 1):
        if candidate >= 1 and candidate**degree == value:
            return candidate
    return 0


class Sampler(ABC):
    """Base class of the strata layouts: n points in the open unit cube, per trial.

    ``sample(n, dim, trials=, generator=)`` returns ``(trials, n, dim)`` points: it validates
    the arguments, calls the subclass's ``_sample`` (or ``_sample_streams``, or
    ``_sample_range`` for an index-wise layout) and checks its output, so that points always
    lie in the open cube (0, 1)^dim, in float32 too. A subclass declares what it promises
    (admissible counts, strata, theory) through the methods and class attributes below; the
    module docstring of :mod:`stratbench.samplers.base` lists them.

    Attributes
    ----------
    name : str
        The layout's registered (YAML) name, set by ``register``.
    max_dim : int or None
        Largest dimension the layout supports (None: any).
    sorts : bool
        Whether building a set sorts, so that its cost grows like n log n.
    exemptions : dict of str to str
        Conformance properties the layout is exempt from, each with its reason.
    index_wise : bool
        Whether the layout builds points ``[start, stop)`` of a set on its own.
    block_scale : int
        Engine blocks of whole trials, as a multiple of the engine's default.
    battery_scale : float
        Share of the conformance battery's sets the layout draws (1: all of them).
    rate_source : str
        The theory behind :meth:`expected_slope` and :meth:`log_power` in a sentence or two,
        with its sources by author and year: the source column of the theory table
        (:func:`stratbench.analysis.theory.theory_table`).
    discrepancy_from_cells : bool
        Whether the layout's points are independent within cells of equal volume
        (independent sampling is one cell), which makes :meth:`discrepancy_slope` its
        discontinuous rate.
    """

    name: ClassVar[str] = "sampler"
    #: largest dimension the layout supports (``None``: any)
    max_dim: ClassVar[int | None] = None
    #: whether building a set sorts, so that its cost grows like n log n (bench growth fits)
    sorts: ClassVar[bool] = False
    #: conformance properties this layout is exempt from -> the reason
    exemptions: ClassVar[dict[str, str]] = {}
    #: whether the layout builds points ``[start, stop)`` of a set on its own (chunks stream);
    #: False: a set is built whole, in one chunk
    index_wise: ClassVar[bool] = False
    #: engine blocks of whole trials this many times the engine's cache-sized default; layouts
    #: whose per-call cost is tables built in Python amortize it over more sets. Blocks group
    #: trials only, so estimates do not depend on it.
    block_scale: ClassVar[int] = 1
    #: share of the conformance battery's sets this layout draws (1: all of them): a layout
    #: whose sets are slow to build draws fewer, for a weaker test at the same false-alarm rate
    battery_scale: ClassVar[float] = 1.0
    rate_source: ClassVar[str] = ("none declared: plain Monte Carlo's -1 for smooth and "
                                  "discontinuous f (the default)")
    discrepancy_from_cells: ClassVar[bool] = False

    def expected_slope(self, smoothness: str, dim: int, additive: bool = False) -> float | None:
        """The theory's slope of log variance against log N for this layout.

        Parameters
        ----------
        smoothness : {"smooth", "discontinuous", "singular"}
            The class of the integrand on the cube (after any warp).
        dim : int
            Dimension of the cube the layout stratifies.
        additive : bool, default False
            The integrand is a sum of one-dimensional functions.

        Returns
        -------
        float or None
            The slope, or None where no rate is known. The default is plain Monte Carlo's
            (-1 but for singular f): a layout that states nothing is measured against N^-1.
            A subclass states its theory's sources in :attr:`rate_source`.
        """
        return rates.plain(smoothness, dim)

    def log_power(self, smoothness: str, dim: int, additive: bool = False) -> float:
        """The power b of a (log N)^b factor in the variance bound behind the slope.

        Reports read a fitted slope shallower than :meth:`expected_slope` at practical N as
        this log factor, not as slower convergence.

        Parameters
        ----------
        smoothness : {"smooth", "discontinuous", "singular"}
            The class of the integrand on the cube.
        dim : int
            Dimension of the cube.
        additive : bool, default False
            The integrand is a sum of one-dimensional functions.

        Returns
        -------
        float
            b >= 0; the default is 0 (no log factor).
        """
        return 0.0

    def theory(self, smoothness: str, dim: int, additive: bool = False) -> float | None:
        """:meth:`expected_slope` after checking its arguments.

        Parameters
        ----------
        smoothness : {"smooth", "discontinuous", "singular"}
            The class of the integrand on the cube.
        dim : int
            Dimension of the cube, an int >= 1.
        additive : bool, default False
            The integrand is a sum of one-dimensional functions.

        Returns
        -------
        float or None
            The layout's slope of log variance against log N, or None.

        Raises
        ------
        StratbenchValueError
            For an unknown ``smoothness`` or a ``dim`` that is not an int >= 1.
        """
        rates.check_class(smoothness, dim)
        return self.expected_slope(smoothness, dim, additive)

    def discrepancy_slope(self, dim: int) -> float | None:
        """The theory's slope of log E D^2 against log N, D a discrepancy of
        :func:`stratbench.quality.discrepancy` (every kind there is a squared worst-case
        integration error in a kernel space).

        For independent points in cells of equal volume, E D^2 = (1 / N^2) sum over cells of
        [E K(x, x) - E K(x, x')], x and x' independent in the same cell. Each kernel has a
        kink on the diagonal, so a cell of side h contributes O(h): E D^2 falls like the
        variance of an indicator of a box, the discontinuous class's rate (for the L2-star
        kind, the mean squared L2 discrepancy of jittered sampling [1]_ [2]_). Layouts
        whose points are not independent within cells declare no rate here.

        Parameters
        ----------
        dim : int
            Dimension of the cube the layout stratifies.

        Returns
        -------
        float or None
            The slope, or None where the layout declares no rate.

        References
        ----------
        .. [1] F. Pausinger and S. Steinerberger, "On the discrepancy of jittered sampling",
           Journal of Complexity 33, 2016.
        .. [2] M. Kiderlen and F. Pausinger, "Discrepancy of stratified samples from
           partitions of the unit cube", Monatshefte für Mathematik 195, 2021.
        """
        if not self.discrepancy_from_cells:
            return None
        return self.theory(rates.DISCONTINUOUS, dim)

    def admits(self, n: int, dim: int) -> bool:
        """Whether the layout can place exactly ``n`` points in ``dim`` dimensions.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.

        Returns
        -------
        bool
            The default admits every n >= 1.
        """
        return n >= 1

    def nearest(self, n: int, dim: int) -> list[int]:
        """The admissible counts closest to ``n``, for messages and rounding.

        Parameters
        ----------
        n : int
            A requested number of points.
        dim : int
            Dimension of the cube.

        Returns
        -------
        list of int
            The nearest admissible count below ``n`` and the nearest above (either may be
            missing), or ``[n]`` if ``n`` is admissible; empty if none exists in ``dim``.
        """
        return [max(1, n)]

    def admissible_rule(self, dim: int) -> str:
        """The admissible counts in words, for error messages.

        Parameters
        ----------
        dim : int
            Dimension of the cube.

        Returns
        -------
        str
            E.g. ``"n = 2^m"``; the default is ``"any n >= 1"``.
        """
        return "any n >= 1"

    def round_n(self, n: int, dim: int) -> int:
        """The admissible count nearest to ``n`` in log scale (ties go up).

        Parameters
        ----------
        n : int
            A requested number of points, >= 1.
        dim : int
            Dimension of the cube.

        Returns
        -------
        int
            ``n`` itself if admissible, else the count of :meth:`nearest` closest in
            ``log n``.

        Raises
        ------
        StratbenchValueError
            If the layout admits no n in ``dim`` dimensions.
        """
        if self.admits(n, dim):
            return n
        options = self.nearest(n, dim)
        if not options:
            raise StratbenchValueError(f"{self.name} admits no n in dim {dim}")
        return min(options, key=lambda m: (abs(math.log(m / n)), -m))

    def round_ns(self, ns, dim: int) -> list[tuple[int, int]]:
        """Round a sweep's counts to admissible ones (see :meth:`round_n`).

        Parameters
        ----------
        ns : iterable of int
            Requested counts (integer-valued floats such as ``1e3`` are accepted).
        dim : int
            Dimension of the cube.

        Returns
        -------
        list of tuple of (int, int)
            ``(requested, used)`` pairs by increasing used n; a count that rounds to one
            already used is dropped (the first request is kept).

        Raises
        ------
        StratbenchValueError
            For a count that is not a positive integer, or a layout that admits no n.
        """
        seen, pairs = set(), []
        for requested in ns:
            requested = count(requested, "ns")
            used = self.round_n(requested, dim)
            if used not in seen:
                seen.add(used)
                pairs.append((requested, used))
        return sorted(pairs, key=lambda pair: pair[1])

    def check(self, n: int, dim: int) -> None:
        """Raise if ``(n, dim)`` is not a valid request, naming the nearest admissible n.

        Parameters
        ----------
        n : int
            Points per set, >= 1 (:func:`~stratbench.core.params.count`: integer-valued
            floats such as ``1e3`` are accepted, as in YAML; :meth:`sample` converts them).
        dim : int
            Dimension of the cube, >= 1 and at most :attr:`max_dim`.

        Raises
        ------
        StratbenchValueError
            If ``dim`` exceeds :attr:`max_dim`, or ``n`` or ``dim`` is not a positive int.
        InadmissibleSampleCount
            If the layout cannot place ``n`` points in ``dim`` dimensions; its ``nearest``
            holds the admissible counts closest to ``n``.
        """
        n, dim = count(n, "n"), count(dim, "dim")
        if self.max_dim is not None and dim > self.max_dim:
            raise StratbenchValueError(
                f"{self.name} supports dim <= {self.max_dim}; got dim {dim}"
            )
        if not self.admits(n, dim):
            nearest = self.nearest(n, dim)
            shown = ", ".join(str(m) for m in nearest)
            raise InadmissibleSampleCount(
                f"{self.name} needs {self.admissible_rule(dim)}; got {n} for dim {dim}"
                f" (nearest: {shown})",
                n,
                nearest,
            )

    def strata(self, n: int, dim: int) -> list[Stratification]:
        """The partitions this layout fills evenly; the conformance suite checks each one.

        Parameters
        ----------
        n : int
            An admissible number of points.
        dim : int
            Dimension of the cube.

        Returns
        -------
        list of Stratification
            Every partition whose cells each hold exactly ``per_cell`` of the n points in
            every set; empty (the default) when the layout promises none.
        """
        return []

    def holds(self, n: int, dim: int, dtype: torch.dtype) -> bool:
        """Whether every declared partition of ``(n, dim)`` can hold in ``dtype``.

        Parameters
        ----------
        n : int
            An admissible number of points.
        dim : int
            Dimension of the cube.
        dtype : torch.dtype
            float64 or float32.

        Returns
        -------
        bool
            True for float64; for float32, whether no axis has more than 2^24 cells (each
            cell must hold a float32 value; :mod:`~stratbench.samplers.strata`).
        """
        return dtype == torch.float64 or finest_count(self.strata(n, dim)) <= FLOAT32_CELLS

    def check_dtype(self, n: int, dim: int, dtype: torch.dtype) -> None:
        """Raise if the declared strata of ``(n, dim)`` cannot hold in ``dtype``.

        Parameters
        ----------
        n : int
            An admissible number of points (``(n, dim)`` must have passed :meth:`check`).
        dim : int
            Dimension of the cube.
        dtype : torch.dtype or str
            The dtype the points are to be returned in.

        Raises
        ------
        StratbenchValueError
            If some axis has more cells than float32 can hold (see :meth:`holds`); the
            message names the largest admissible n whose strata it can hold.
        """
        dtype = as_dtype(dtype)
        if self.holds(n, dim, dtype):
            return
        low, high = 1, n  # the largest m whose rounded count holds: counts grow with n
        while low < high:
            middle = (low + high + 1) // 2
            if self.holds(self.round_n(middle, dim), dim, dtype):
                low = middle
            else:
                high = middle - 1
        largest = self.round_n(low, dim)
        if not self.holds(largest, dim, dtype) or largest > n:
            largest = None
        cells = finest_count(self.strata(n, dim))
        hint = f"n <= {largest} holds them, " if largest else ""
        raise StratbenchValueError(
            f"{self.name} at n = {n} in dim {dim} declares {cells} cells on one axis, more "
            f"than float32 can hold (2^24: every cell must contain a float32 value); "
            f"{hint}or use dtype float64")

    def sample(
        self,
        n: int,
        dim: int,
        *,
        trials: int = 1,
        generator: torch.Generator | None = None,
        dtype: torch.dtype = torch.float64,
        device: str | torch.device = "cpu",
    ) -> torch.Tensor:
        """Draw ``trials`` independent point sets of ``n`` points in ``(0, 1)^dim``.

        Parameters
        ----------
        n : int
            Points per set; must be admissible (see :meth:`admits`).
        dim : int
            Dimension of the cube, at most :attr:`max_dim`.
        trials : int, default 1
            Independent randomisations, drawn one after another from ``generator``.
        generator : torch.Generator, optional
            The only source of randomness; a fresh, OS-seeded one if omitted.
        dtype : torch.dtype, default torch.float64
            float64 or float32; a layout that declares strata forms float32 sets in float64
            and rounds them into their cells (:meth:`check_dtype` refuses strata too fine for
            float32), one that declares none draws in float32 itself.
        device : str or torch.device, default "cpu"
            Where the returned tensor lives.

        Returns
        -------
        torch.Tensor
            Shape ``(trials, n, dim)``, values strictly inside (0, 1).

        Raises
        ------
        InadmissibleSampleCount
            If the layout cannot place ``n`` points in ``dim`` dimensions.
        StratbenchValueError
            For a ``dim`` above :attr:`max_dim` or strata that ``dtype`` cannot hold.
        StratbenchTypeError
            If ``generator`` is not a ``torch.Generator``.
        OutsideUnitCubeError
            If the layout's own code returns a point outside [0, 1] (a bug in the layout).

        Examples
        --------
        >>> import torch, stratbench as sb
        >>> pts = sb.samplers.get("jittered").sample(16, 2, trials=3,
        ...                                           generator=torch.Generator().manual_seed(0))
        >>> tuple(pts.shape)
        (3, 16, 2)
        """
        n, dim, trials = count(n, "n"), count(dim, "dim"), count(trials, "trials")
        self.check(n, dim)
        dtype = as_dtype(dtype)
        self.check_dtype(n, dim, dtype)
        if generator is None:
            generator = torch.Generator()
            generator.seed()
        elif not isinstance(generator, torch.Generator):
            raise StratbenchTypeError(
                f"generator must be a torch.Generator, got {type(generator).__name__}"
            )
        return self.sample_streams(n, dim, [generator] * trials, dtype).to(device)

    def sample_streams(
        self, n: int, dim: int, generators: list[torch.Generator], dtype: torch.dtype = torch.float64
    ) -> torch.Tensor:
        """One point set per generator, set k drawn from ``generators[k]`` alone.

        This is how the engine gives each trial its own stream. An index-wise layout draws
        its key words and then all n points from each generator; float32 sets of a layout
        that declares strata are its float64 sets rounded into their cells (see
        :meth:`sample`).

        Parameters
        ----------
        n : int
            Points per set; ``(n, dim)`` must already have passed :meth:`check`.
        dim : int
            Dimension of the cube.
        generators : list of torch.Generator
            One generator per set.
        dtype : torch.dtype, default torch.float64
            float64 or float32.

        Returns
        -------
        torch.Tensor
            ``(len(generators), n, dim)`` in ``dtype``, values strictly inside (0, 1).
        """
        generators = list(generators)
        strata, drawn = self._drawing(n, dim, dtype)
        if self.index_wise:
            keys = self.draw_keys(n, dim, generators)
            points = self._range_points(n, dim, 0, n, keys, generators, drawn, dtype)
        else:
            points = self._sample_streams(n, dim, generators)
        return self._finish(points, (len(generators), n, dim), dtype, strata)

    def _drawing(self, n: int, dim: int, dtype: torch.dtype) -> tuple[list, torch.dtype]:
        """The strata to round float32 points into, and the dtype to form them in: a layout
        that declares strata forms float32 sets in float64 and rounds them into their cells
        once (:func:`~stratbench.samplers.strata.round_into_strata`); one that declares
        none draws in float32 itself."""
        if dtype == torch.float64:
            return [], dtype
        strata = self.strata(n, dim)
        return strata, (torch.float64 if strata else dtype)

    def chunk_points(self, n: int, dim: int) -> int:
        """Points in each chunk of a set (the last may be shorter).

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.

        Returns
        -------
        int
            A function of ``(n, dim)`` only: about :data:`CHUNK_COORDINATES` coordinates for
            an index-wise layout, n (one chunk) for the others.
        """
        if not self.index_wise:
            return n
        return max(1, min(n, CHUNK_COORDINATES // dim))

    def chunk_count(self, n: int, dim: int) -> int:
        """Chunks in one set.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.

        Returns
        -------
        int
            ``ceil(n / chunk_points(n, dim))``.
        """
        return -(-n // self.chunk_points(n, dim))

    def key_words(self, n: int, dim: int) -> int:
        """32-bit words an index-wise layout shares across all chunks of a set.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.

        Returns
        -------
        int
            The number of key words per set (default 0: the chunks share nothing).
        """
        return 0

    def key_bytes(self, n: int, dim: int) -> int:
        """Memory of one set's keys while its chunks are built.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.

        Returns
        -------
        int
            Bytes per set, which the engine's memory plan counts in the budget: 8 per key
            word by default.
        """
        return 8 * self.key_words(n, dim)

    def draw_keys(self, n: int, dim: int, generators: list[torch.Generator]) -> torch.Tensor:
        """Draw each set's key words, the randomness its chunks share.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.
        generators : list of torch.Generator
            One key stream per set.

        Returns
        -------
        torch.Tensor
            int64 ``(len(generators), key_words(n, dim))`` of 32-bit words, row k from
            ``generators[k]``, on that generator's device.
        """
        words = self.key_words(n, dim)
        device = generators[0].device if generators else "cpu"
        if not words:
            return torch.zeros(len(generators), 0, dtype=torch.int64, device=device)
        return torch.stack([torch.randint(0, 2**32, (words,), generator=g, dtype=torch.int64,
                                          device=device) for g in generators])

    def keys_of(self, n: int, dim: int, seed: int, trials: range,
                device: str | torch.device = "cpu", streams: list | None = None):
        """The keys that every chunk of the given trials of ``seed`` shares.

        They are :meth:`draw_keys` of each trial's key stream
        (:func:`~stratbench.core.streams.key_generator`); layouts without key words make no
        generators.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.
        seed : int
            The run's seed.
        trials : range
            The trial numbers.
        device : str or torch.device, default "cpu"
            Where the keys are drawn.
        streams : list of torch.Generator, optional
            The trials' fresh chunk-0 generators, when the caller has them: a layout whose
            keys come from the trial streams (:class:`RandomizedSets`) draws from them
            instead of seeding them again.

        Returns
        -------
        torch.Tensor or object
            int64 ``(len(trials), key_words)``, or the randomization a
            :class:`RandomizedSets` layout draws.
        """
        from ..core.streams import key_generators

        if not self.key_words(n, dim):
            return torch.zeros(len(trials), 0, dtype=torch.int64, device=device)
        return self.draw_keys(n, dim, key_generators(seed, trials, device))

    def sample_chunk(self, n: int, dim: int, chunk: int, keys: torch.Tensor,
                     generators: list[torch.Generator], dtype: torch.dtype = torch.float64,
                     out: torch.Tensor | None = None) -> torch.Tensor:
        """Chunk ``chunk`` of each set: its points ``[chunk * chunk_points, ...)``.

        A layout that is not index-wise has one chunk, built whole from ``generators``. With
        ``out``, the chunk is written into that buffer (reused by the caller): a layout that
        forms its points in place (:meth:`_form_into`) writes them there directly, any other
        is formed as without ``out`` and copied in; the values are the same either way.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.
        chunk : int
            The chunk's number, in ``[0, chunk_count(n, dim))``.
        keys : torch.Tensor or object
            The sets' keys (:meth:`keys_of`); unused by a layout that is not index-wise.
        generators : list of torch.Generator
            Set k's stream for this chunk in ``generators[k]``.
        dtype : torch.dtype, default torch.float64
            float64 or float32.
        out : torch.Tensor, optional
            A contiguous ``(len(generators), points in the chunk, dim)`` tensor of ``dtype``
            to write the chunk into.

        Returns
        -------
        torch.Tensor
            ``(len(generators), points in the chunk, dim)`` in ``dtype``, in the open cube
            (``out`` itself when given).

        Raises
        ------
        StratbenchValueError
            If ``chunk`` lies outside the set's chunks, or ``out`` has another shape, dtype
            or device or is not contiguous.
        """
        size = self.chunk_points(n, dim)
        start, stop = chunk * size, min(n, (chunk + 1) * size)
        if not 0 <= start < n:
            raise StratbenchValueError(
                f"{self.name}: chunk {chunk} is outside the {self.chunk_count(n, dim)} chunks "
                f"of n={n} in dim {dim}")
        if out is not None:
            generators = list(generators)
            self._check_out(out, (len(generators), stop - start, dim), dtype, generators)
            # inside drawing(float32) a float64 set draws float32 uniforms: the loops that
            # draw into the buffer do not, so the set is formed as without out
            if widening(dtype) or not self._form_into(n, dim, start, stop, keys, generators,
                                                      out):
                self._formed_into(n, dim, start, stop, keys, generators, out)
            return out
        strata, drawn = self._drawing(n, dim, dtype)
        if self.index_wise:
            points = self._range_points(n, dim, start, stop, keys, list(generators), drawn, dtype)
        else:
            points = self._sample_streams(n, dim, list(generators))
        return self._finish(points, (len(generators), stop - start, dim), dtype, strata)

    def _range_points(self, n, dim, start, stop, keys, generators, drawn, dtype,
                      into: torch.Tensor | None = None) -> torch.Tensor:
        """:meth:`_sample_range` in ``drawn``, its uniforms drawn in ``dtype`` (float32 ones
        widened where a float32 set is formed in float64; a float64 set as an enclosing
        :func:`~stratbench.samplers.cell_points.drawing` says) and, given ``into``, into it."""
        with drawing(None if dtype == torch.float64 else dtype, into):
            return self._sample_range(n, dim, start, stop, keys, generators, drawn)

    def _formed_into(self, n, dim, start, stop, keys, generators, out) -> None:
        """A chunk formed as without ``out``, finished into ``out``: a layout that forms its
        points in place of its uniforms (drawn into ``out``) is finished there, float32
        points that are rounded from float64 ones go straight into it (one compiled pass),
        the others are copied."""
        strata, drawn = self._drawing(n, dim, out.dtype)
        if self.index_wise:
            points = self._range_points(n, dim, start, stop, keys, generators, drawn, out.dtype,
                                        out)
            if points.data_ptr() == out.data_ptr() and points.dtype == out.dtype and \
                    points.shape == out.shape and points.is_contiguous():
                self._finish_in_place(out)
                return
        else:
            points = self._sample_streams(n, dim, generators)
        if strata and points.dtype == torch.float64 and in_place.served(out) and \
                tuple(points.shape) == tuple(out.shape) and points.numel():
            low, high = torch.aminmax(points)
            if not (float(low) >= 0 and float(high) <= 1):  # NaN fails both
                self._raise_outside(points)
            in_place.round_into(points, strata, out, self.name)
            return
        out.copy_(self._finish(points, tuple(out.shape), out.dtype, strata))

    def _check_out(self, out, shape: tuple[int, ...], dtype: torch.dtype, generators) -> None:
        """Refuse an ``out`` buffer that is not a contiguous ``shape`` tensor of ``dtype`` on
        the generators' device (where the chunk is drawn)."""
        device = generators[0].device if generators else torch.device("cpu")
        if not isinstance(out, torch.Tensor):
            raise StratbenchTypeError(f"{self.name}: out must be a torch.Tensor, got "
                                      f"{type(out).__name__}")
        problems = [what for what, bad in (
            (f"shape {shape}", tuple(out.shape) != shape), (f"dtype {dtype}", out.dtype != dtype),
            (f"device {device}", out.device.type != torch.device(device).type),
            ("contiguous memory", not out.is_contiguous())) if bad]
        if problems:
            raise StratbenchValueError(
                f"{self.name}: out must have {', '.join(problems)}; got shape "
                f"{tuple(out.shape)}, {out.dtype} on {out.device}"
                f"{'' if out.is_contiguous() else ', not contiguous'}")

    @property
    def forms_in_place(self) -> bool:
        """Whether the layout writes chunks into a caller's buffer itself (it overrides
        :meth:`_form_into`); the others are formed whole and copied in."""
        return type(self)._form_into is not Sampler._form_into

    def _form_into(self, n: int, dim: int, start: int, stop: int, keys, generators: list,
                   out: torch.Tensor) -> bool:
        """Write points ``[start, stop)`` of each set, finished (in the open cube, float32
        rounded into their strata), into ``out``, as :meth:`sample_chunk` forms them.

        The default serves nothing: :meth:`sample_chunk` then forms the chunk and copies it
        into ``out``. A layout that overrides this must give the same values bit for bit.

        Parameters
        ----------
        n, dim, start, stop : int
            The set's size and dimension, and the chunk's point range.
        keys : object
            The sets' keys (:meth:`keys_of`).
        generators : list of torch.Generator
            The chunk's streams, one per set.
        out : torch.Tensor
            Contiguous ``(len(generators), stop - start, dim)`` in the dtype asked for.

        Returns
        -------
        bool
            Whether ``out`` now holds the chunk.
        """
        return False

    def sample_range(self, n: int, dim: int, start: int, stop: int, *, seed: int, trials: int = 1,
                     dtype: torch.dtype = torch.float64,
                     device: str | torch.device = "cpu", first_trial: int = 0) -> torch.Tensor:
        """Points ``[start, stop)`` of the sets the engine builds for some trials of ``seed``.

        An index-wise layout builds only the chunks that hold the range; the others build each
        whole set and slice it. Concatenating ranges gives exactly the full sets.

        Parameters
        ----------
        n : int
            Points per set; must be admissible.
        dim : int
            Dimension of the cube.
        start, stop : int
            The range of point indices, ``0 <= start < stop <= n``.
        seed : int
            The run's seed.
        trials : int, default 1
            Number of consecutive trials.
        dtype : torch.dtype, default torch.float64
            float64 or float32.
        device : str or torch.device, default "cpu"
            Where the points are built and returned.
        first_trial : int, default 0
            The first trial's number.

        Returns
        -------
        torch.Tensor
            ``(trials, stop - start, dim)`` in ``dtype``, trials ``first_trial ..
            first_trial + trials - 1``.

        Raises
        ------
        InadmissibleSampleCount
            If the layout cannot place ``n`` points in ``dim`` dimensions.
        StratbenchValueError
            For a range outside ``[0, n)``, or strata that ``dtype`` cannot hold.

        Examples
        --------
        >>> import torch, stratbench as sb
        >>> s = sb.samplers.get("jittered")
        >>> whole = s.sample_range(64, 2, 0, 64, seed=3)
        >>> torch.equal(torch.cat([s.sample_range(64, 2, 0, 40, seed=3),
        ...                        s.sample_range(64, 2, 40, 64, seed=3)], dim=1), whole)
        True
        """
        from ..core.streams import chunk_generators

        self.check(n, dim)
        dtype = as_dtype(dtype)
        self.check_dtype(n, dim, dtype)
        if not (isinstance(start, int) and isinstance(stop, int) and 0 <= start < stop <= n):
            raise StratbenchValueError(
                f"{self.name}: need 0 <= start < stop <= n={n}, got start={start!r}, stop={stop!r}")
        size = self.chunk_points(n, dim)
        numbers = range(first_trial, first_trial + trials)
        keys = self.keys_of(n, dim, seed, numbers, device)
        parts = []
        for chunk in range(start // size, (stop - 1) // size + 1):
            generators = chunk_generators(seed, numbers, chunk, device)
            points = self.sample_chunk(n, dim, chunk, keys, generators, dtype)
            lo, hi = max(start - chunk * size, 0), min(stop - chunk * size, points.shape[1])
            parts.append(points[:, lo:hi])
        points = torch.cat(parts, dim=1) if len(parts) > 1 else parts[0].contiguous()
        return points.to(device)  # the layouts that build their sets on the CPU

    def _finish(self, points: torch.Tensor, shape: tuple[int, ...], dtype: torch.dtype,
                strata: list[Stratification] = ()) -> torch.Tensor:
        """Check a layout's output (shape, inside the closed cube) and move it into the open
        cube in ``dtype``, each coordinate rounded into its cells of ``strata``."""
        if tuple(points.shape) != shape:
            raise LayoutOutputError(
                f"{self.name} returned shape {tuple(points.shape)}, expected {shape}")
        # index-wise layouts draw in the dtype asked for, float64 where float32 strata are
        # rounded from it (_drawing); the others build float64 sets
        allowed = (torch.float64, dtype) if self.index_wise and not strata else (torch.float64,)
        if points.dtype not in allowed:
            entry = "_sample_range" if self.index_wise else "_sample"
            raise LayoutOutputError(
                f"{self.name} ({type(self).__name__}) returned {points.dtype} points from "
                f"{entry}; the contract is {' or '.join(str(d) for d in allowed)} (the base "
                f"class rounds them into their strata in the dtype asked for)")
        if points.numel() == 0:
            return points.to(dtype=dtype)
        low, high = torch.aminmax(points)
        if not (float(low) >= 0 and float(high) <= 1):  # NaN fails both
            self._raise_outside(points)
        if points.dtype != dtype:  # rounding can reach 0 or 1: look again
            points = (round_into_strata(points, strata, dtype) if strata
                      else points.to(dtype=dtype))
            low, high = torch.aminmax(points)
        if float(low) == 0 or float(high) == 1:
            open_unit_interval(points, inplace=True)
        return points

    def _finish_in_place(self, points: torch.Tensor) -> None:
        """:meth:`_finish` of points already in the dtype asked for, of a layout that declares
        no strata, in place: checked inside the closed cube, exact 0 or 1 nudged inside."""
        if points.numel() == 0:
            return
        low, high = torch.aminmax(points)
        if not (float(low) >= 0 and float(high) <= 1):  # NaN fails both
            self._raise_outside(points)
        if float(low) == 0 or float(high) == 1:
            open_unit_interval(points, inplace=True)

    def _raise_outside(self, points: torch.Tensor) -> None:
        """Raise naming the first point outside [0, 1] (or NaN)."""
        bad = ~((points >= 0) & (points <= 1))
        trial, index, axis = (int(v) for v in bad.nonzero()[0])
        raise OutsideUnitCubeError(
            f"layout {self.name} returned a point outside the unit cube: trial {trial}, "
            f"point {index} = {points[trial, index].tolist()} (coordinate {axis}); "
            f"_sample must return values in (0, 1)")

    def _sample_streams(self, n: int, dim: int, generators: list[torch.Generator]) -> torch.Tensor:
        out = torch.empty(len(generators), n, dim, dtype=torch.float64)
        for k, generator in enumerate(generators):
            points = self._sample(n, dim, 1, generator)
            if points.dtype != torch.float64:
                raise LayoutOutputError(
                    f"{self.name} ({type(self).__name__}) returned {points.dtype} points from "
                    f"_sample; the contract is torch.float64 (the base class rounds them into "
                    f"their strata in the dtype asked for)")
            out[k] = points[0]
        return out

    def _sample(self, n: int, dim: int, trials: int, generator: torch.Generator) -> torch.Tensor:
        """Float64 points of shape ``(trials, n, dim)`` in [0, 1), from ``generator`` only."""
        return self._sample_streams(n, dim, [generator] * trials)

    def for_image(self, image: tuple[int, int]) -> "Sampler":
        """The layout for trials laid out as the pixels of an image.

        A layout that uses the pixel of a set (``zsobol``) returns a copy bound to the image;
        the default ignores it and returns the layout itself (per-pixel independent
        randomization).

        Parameters
        ----------
        image : (int, int)
            ``(width, height)``; trial t is pixel ``(t mod width, t div width)``.

        Returns
        -------
        Sampler
            The layout to run the image's trials with.
        """
        return self

    def __new__(cls, *args, **kwargs):
        # Checked when a layout is built, not when its class is defined: cloudpickle rebuilds
        # a class sent by value (a plugin file's layout on a Dask worker) as an empty class
        # first and adds its methods afterwards.
        if (cls._sample is Sampler._sample and cls._sample_streams is Sampler._sample_streams
                and not cls.index_wise):
            raise StratbenchTypeError(f"{cls.__name__} must define _sample or _sample_streams")
        if cls.index_wise and not callable(getattr(cls, "_sample_range", None)):
            raise StratbenchTypeError(f"{cls.__name__} sets index_wise and must define _sample_range")
        return super().__new__(cls)

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in vars(self).items() if not k.startswith("_"))
        return f"{type(self).__name__}({params})"


class RandomizedSets:
    """Mixin for index-wise layouts whose sets are one randomization of a fixed point set (a
    scramble, a shift): ``randomize(n, dim, generators)`` draws it, one per generator, and
    ``points(randomization, n, dim, start, stop)`` forms points ``[start, stop)`` from the
    indices and the randomization alone.

    The randomization is each set's keys, drawn on the CPU from the trial's own stream (that
    of chunk 0), so a set built whole, in chunks or through :meth:`Sampler.sample` with the
    trial's generator is the same set; the chunks draw nothing of their own. Put it before
    :class:`Sampler` in the bases.
    """

    index_wise = True

    def keys_of(self, n, dim, seed, trials, device="cpu", streams=None):
        """Each trial's randomization, drawn on the CPU from the trial's chunk-0 stream.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.
        seed : int
            The run's seed.
        trials : range
            The trial numbers.
        device : str or torch.device, default "cpu"
            Unused: randomizations are drawn on the CPU.
        streams : list of torch.Generator, optional
            The trials' fresh chunk-0 CPU generators, used instead of seeding them again.

        Returns
        -------
        object
            What :meth:`randomize` returns for the trials' sets.
        """
        from ..core.streams import chunk_generators

        if streams is None or any(g.device.type != "cpu" for g in streams):
            streams = chunk_generators(seed, trials, 0)
        return self.randomize(n, dim, streams)

    def draw_keys(self, n, dim, generators):
        """The randomization of one set per generator: :meth:`randomize`.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.
        generators : list of torch.Generator
            One stream per set.

        Returns
        -------
        object
            What :meth:`randomize` returns.
        """
        return self.randomize(n, dim, generators)

    def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
        return self.points(keys, n, dim, start, stop)
