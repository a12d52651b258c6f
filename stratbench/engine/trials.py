"""The batch engine: many independent trials of a stratified (and warped) estimate at once,
cut into work units (:mod:`stratbench.engine.work_units`) that run on every worker thread."""

from __future__ import annotations

import copy
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import torch

from .. import integrands as _integrands
from .. import samplers as _samplers
from .. import techniques as _techniques
from .. import warps as _warps
from .budget import available_memory, format_bytes, parse_budget
from .work_units import Plan, estimate_cell, format_seconds
from ..core.params import count
from ..core.params import dtype as as_dtype
from ..core.errors import (AllocationError, MemoryBudgetError, NonFiniteValueError,
                           StratbenchTypeError, StratbenchValueError)
from .vector_math import settle_vector_math
from ..integrands import Integrand
from ..samplers import Sampler
from ..core.streams import chunk_generators
from ..warps import Warp


@dataclass(frozen=True)
class TrialResult:
    """Per-trial estimates of one cell (integrand x layout x warp x dim x n).

    Made by :func:`run_trials`.

    Attributes
    ----------
    estimates : torch.Tensor
        float64 ``(trials,)``: the mean of ``f(T(u)) / p(T(u))`` over each trial's n points.
    seconds : float
        Wall time of the whole batch in seconds (sampling, warping, evaluating, summing).
    integrand, sampler, warp : str
        Registered names of the integrand (a callable's ``__name__``), layout and warp.
    dim : int
        Dimension of the unit cube the layout stratifies.
    n : int
        Points per trial.
    trials : int
        Number of trials.
    seed : int
        The seed of the trials' random streams.
    dtype : str
        ``"float64"`` or ``"float32"``, the precision of points and integrand values.
    exact : float or None
        The integrand's exact integral (None for a callable without one).
    abs_exact : float or None
        The integral of ``|f|``, which scales relative errors (None when not known).
    block : int
        Trials per work unit (1 when a trial has several chunks).
    chunks : int
        Chunks per trial.
    workers : int
        Worker threads the run used.
    peak_bytes : int
        The planned peak memory of the run, in bytes.
    technique : str
        The technique's label (:attr:`stratbench.techniques.Technique.label`), ``"plain"``
        without one.
    image : (int, int) or None
        ``(width, height)`` when the trials are the pixels of an image (trial t is pixel
        ``(t mod width, t div width)``), else None.
    pixel_exact : torch.Tensor or None
        float64 ``(height, width)``: each pixel's exact value, for an integrand whose value
        depends on the pixel (else None: every pixel's exact value is :attr:`exact`).
    mean : float
        Mean of the trial estimates (a property).
    variance : float
        Unbiased variance of the trial estimates, two-pass in float64 (a property; NaN for
        one trial).
    stderr : float
        Standard error of :attr:`mean`, ``sqrt(variance / trials)`` (a property; NaN for one
        trial).
    """

    estimates: torch.Tensor
    seconds: float
    integrand: str
    sampler: str
    warp: str
    dim: int
    n: int
    trials: int
    seed: int
    dtype: str
    exact: float | None = None
    abs_exact: float | None = None
    block: int = field(default=1, compare=False)
    chunks: int = field(default=1, compare=False)
    workers: int = field(default=1, compare=False)
    peak_bytes: int = field(default=0, compare=False)
    technique: str = "plain"
    image: tuple[int, int] | None = None
    pixel_exact: torch.Tensor | None = field(default=None, compare=False)

    def error_image(self) -> torch.Tensor:
        """The error of every pixel: estimate minus exact value, laid out as the image.

        Returns
        -------
        torch.Tensor
            float64 ``(height, width)``; trial t at row ``t div width``, column
            ``t mod width``.

        Raises
        ------
        StratbenchValueError
            If the run had no image, did not cover all of it, or has no exact value.
        """
        if self.image is None:
            raise StratbenchValueError("error_image: the run has no image (run_trials(..., "
                                       "image=(width, height)))")
        width, height = self.image
        if self.trials != width * height:
            raise StratbenchValueError(
                f"error_image: {self.trials} trials do not cover the {width} x {height} image")
        exact = self.pixel_exact if self.pixel_exact is not None else self.exact
        if exact is None:
            raise StratbenchValueError(f"error_image: integrand {self.integrand} has no exact value")
        return self.estimates.reshape(height, width) - exact

    def __repr__(self) -> str:
        exact = "" if self.exact is None else f", exact={self.exact:.6g}"
        technique = "" if self.technique == "plain" else f", technique {self.technique}"
        return (f"TrialResult({self.sampler} on {self.integrand}, warp {self.warp}{technique}, dim "
                f"{self.dim}, n {self.n}, {self.trials} trials, {self.dtype}: mean="
                f"{self.mean:.6g}, variance={self.variance:.3g}{exact}, "
                f"seconds={self.seconds:.3g})")

    @property
    def mean(self) -> float:
        """Mean of the trial estimates."""
        return float(self.estimates.mean())

    @property
    def variance(self) -> float:
        """Unbiased variance of the trial estimates (two-pass, float64)."""
        return float(self.estimates.var(correction=1)) if self.trials > 1 else float("nan")

    @property
    def stderr(self) -> float:
        """Standard error of :attr:`mean` (NaN for one trial)."""
        return (self.variance / self.trials) ** 0.5 if self.trials > 1 else float("nan")


def _check_positive_int(name: str, value) -> int:
    return count(value, name)


def resolve_cell(integrand, sampler, warp, dim: int) -> tuple[Integrand, Sampler, Warp]:
    """Turn names, instances or callables into the integrand, layout and warp of a cell.

    Parameters
    ----------
    integrand : str, Integrand or callable
        A registered name (built for ``dim``), an Integrand built for ``dim``, or a callable
        ``x[..., dim] -> [...]`` on the unit cube.
    sampler : str or Sampler
        A registered layout name (built with default parameters) or a layout.
    warp : str, Warp or None
        A registered warp name or a warp; None takes the integrand domain's uniform warp.
    dim : int
        Dimension of the unit cube the layout stratifies (>= 1).

    Returns
    -------
    tuple of (Integrand, Sampler, Warp)
        The three objects of the cell.

    Raises
    ------
    StratbenchTypeError
        If an argument is of the wrong kind, ``dim`` is not an int, or an Integrand was
        built for another dim.
    StratbenchValueError
        If ``dim`` is below 1, a name is not registered, or the warp's codomain is not the
        integrand's domain or does not take ``dim``.
    """
    dim = _check_positive_int("dim", dim)
    f = _integrands.resolve(integrand, dim)
    layout = _samplers.resolve(sampler)
    density = _warps.resolve(warp, f.domain.default_warp)
    _warps.check_pairing(f, density, dim)
    return f, layout, density


#: rows are summed in chunks of this many values, each chunk by one thread
SUM_CHUNK = 4096


def row_sums(values: torch.Tensor) -> torch.Tensor:
    """Sum each row of a matrix in an order fixed by the row length alone.

    A row of at most :data:`SUM_CHUNK` values is reduced by one thread (torch splits a
    reduction across threads only past its grain of 32768 elements), so longer rows are cut
    into chunks of :data:`SUM_CHUNK`, summed, and the chunk sums summed the same way. The
    result does not depend on the number of rows in a block or on the thread count.

    Parameters
    ----------
    values : torch.Tensor
        float64 ``(rows, n)``.

    Returns
    -------
    torch.Tensor
        ``(rows,)``: the row sums, in ``values``' dtype.
    """
    rows, n = values.shape
    if n <= SUM_CHUNK:
        return values.sum(-1)
    full = n - n % SUM_CHUNK
    parts = values[:, :full].reshape(rows, -1, SUM_CHUNK).sum(-1)
    if full < n:
        parts = torch.cat([parts, values[:, full:].sum(-1, keepdim=True)], dim=1)
    return row_sums(parts)


def _non_finite(values, u, x, first, f, layout, density, dim, n, offset=0) -> NonFiniteValueError:
    """The error for a block whose values (or their sum) are not finite, naming the first bad
    trial and point."""
    where = f"integrand {f.name} (layout {layout.name}, warp {density.name}, dim {dim}, n {n})"
    bad = (~torch.isfinite(values)).nonzero()
    if not len(bad):
        return NonFiniteValueError(f"{where}: the sum of finite values overflowed in trial "
                                   f"{first}..{first + len(values) - 1}")
    t, i = int(bad[0, 0]), int(bad[0, 1])
    return NonFiniteValueError(
        f"{where} gave {values[t, i].item()} in trial {first + t} at point {offset + i}: "
        f"u = {u[t, i].tolist()}, x = {x[t, i].tolist()}"
    )


#: seconds between two progress lines of ``progress=True``
PROGRESS_SECONDS = 5.0
#: allocator messages that mean memory ran out (CPU and CUDA caching allocators)
_ALLOCATION_MESSAGES = ("can't allocate memory", "out of memory", "not enough memory",
                        "failed to allocate")

Progress = Callable[[int, int], None]


def _progress_printer(label: str, total: int) -> Progress:
    """A progress callback that writes a line to stderr at most every PROGRESS_SECONDS
    (terminal or not), and one at the end."""
    start = time.perf_counter()
    last = [start]

    def report(done: int, total_points: int) -> None:
        now = time.perf_counter()
        if done < total_points and now - last[0] < PROGRESS_SECONDS:
            return
        last[0] = now
        elapsed = now - start
        left = elapsed * (total_points - done) / done if done else float("nan")
        print(f"[stratbench] {label}: {100 * done / total_points:.0f}% of "
              f"{total_points:.3g} points, {format_seconds(elapsed)} elapsed, "
              f"about {format_seconds(left)} left", file=sys.stderr, flush=True)

    return report


def _resolve_progress(progress, label: str, total: int) -> Progress | None:
    if progress is None or progress is False:
        return None
    if progress is True:
        return _progress_printer(label, total)
    if callable(progress):
        return progress
    raise StratbenchTypeError(f"progress must be a bool or a callable(done, total), got {progress!r}")


def _allocation_failure(exc: BaseException) -> bool:
    if isinstance(exc, MemoryError):
        return True
    oom = getattr(torch, "OutOfMemoryError", None)
    if oom is not None and isinstance(exc, oom):
        return True
    return isinstance(exc, RuntimeError) and any(m in str(exc).lower() for m in _ALLOCATION_MESSAGES)


def run_trials(
    integrand,
    sampler,
    *,
    dim: int,
    n: int,
    trials: int,
    seed: int = 0,
    warp=None,
    dtype: torch.dtype | str = torch.float64,
    device: str | torch.device = "cpu",
    memory_budget: int | str | None = None,
    progress: bool | Progress | None = None,
    first_trial: int = 0,
    technique=None,
    image: tuple[int, int] | None = None,
) -> TrialResult:
    """Estimate the integral ``trials`` times with ``n`` stratified points each.

    Parameters
    ----------
    integrand : str, Integrand or callable
        A registered name (built for ``dim``), an Integrand, or any callable
        ``x[..., dim] -> [...]`` on the unit cube.
    sampler : str or Sampler
        The strata layout; ``n`` must be admissible for it.
    dim : int
        Dimension of the unit cube the layout stratifies (the primary sample space).
    n, trials : int
        Points per trial and number of independent trials.
    seed : int, default 0
        Seed of the random streams (>= 0). Chunk c of trial t draws from a stream of
        ``(seed, t, c)`` only, with chunks fixed by the layout, n and dim, so estimates are
        bit-identical for every memory budget and thread count.
    warp : str, Warp or None
        Importance density ``x = T(u)``; None takes the integrand domain's uniform warp.
    dtype : torch.dtype or {"float64", "float32"}, default torch.float64
        Precision of points and integrand values; sums always accumulate in float64.
        Index-wise layouts draw float32 uniforms natively, so the float32 and float64 runs of
        one seed use different (equally uniform) streams.
    device : str or torch.device, default "cpu"
        Where points are drawn (index-wise layouts: generators on the device), warped and
        evaluated; sums are reduced there and copied once per unit.
    memory_budget : int, str or None
        Upper bound on the memory of the whole call: every worker thread's unit plus the
        tables of chunk sums and estimates (bytes, or e.g. ``"256MiB"``). ``"auto"`` or None:
        a quarter of the memory available when the call starts.
    progress : bool or callable, optional
        True: a line on stderr every few seconds; a callable gets ``(points done, total)``
        after each unit (from worker threads, one call at a time).
    first_trial : int, default 0
        Index of the first trial: the batch runs trials ``first_trial .. first_trial +
        trials - 1`` of the seed's streams, so a cell split into trial ranges (shards) gives
        the same estimates, in order, as one batch of all its trials.
    technique : str, Technique or None
        How each trial spends its ``n`` integrand evaluations
        (:mod:`stratbench.techniques`: ``antithetic``, ``control_variate``, ``mis``, ...);
        None is ``plain``, the mean of ``f(T(u)) / p(T(u))``. ``n`` always counts integrand
        evaluations; a technique's parts draw from streams of their own, each a function of
        ``(seed, trial)``, so the guarantees above hold for every technique.
    image : (int, int), optional
        ``(width, height)``: the trials are the pixels of an image, trial t being pixel
        ``(t mod width, t div width)``; trials ``first_trial .. first_trial + trials - 1``
        must lie in it. A layout that uses the pixel (``zsobol``) is bound to the image
        (:meth:`~stratbench.samplers.Sampler.for_image`; the others ignore it: per-pixel
        independent randomization); an integrand with ``pixel_values`` and ``pixel_exact``
        (``image_disk``) is evaluated per pixel, any other is the same f in every pixel.
        :meth:`TrialResult.error_image` then lays the errors out as the image.

    Returns
    -------
    TrialResult
        ``estimates`` (float64, ``(trials,)``) and ``seconds``.

    Raises
    ------
    StratbenchTypeError, StratbenchValueError
        If an argument is invalid: a count below its minimum, an unknown name, a warp that
        does not reach the integrand's domain, a ``progress`` that is neither a bool nor a
        callable, an ``image`` that is not two ints >= 1 or that the trials overrun, an
        ``n`` the layout cannot produce
        (:class:`~stratbench.core.errors.InadmissibleSampleCount`), or strata of ``n`` too
        fine to hold in ``dtype``.
    MemoryBudgetError
        Before anything runs, if the run cannot fit the budget or the machine's available
        memory (the message gives the estimated size and time).
    AllocationError
        If memory runs out during the run anyway.
    NonFiniteValueError
        If f(T(u)) / p(T(u)) is NaN or infinite, naming the integrand, trial and point.

    Examples
    --------
    >>> import stratbench as sb
    >>> res = sb.run_trials(lambda x: x.sum(-1), "jittered", dim=2, n=64, trials=8, seed=0)
    >>> res.estimates.shape
    torch.Size([8])
    """
    dim, n, trials = count(dim, "dim"), count(n, "n"), count(trials, "trials")
    method = _techniques.resolve(technique)
    if warp is not None and not method.uses_warp:
        raise StratbenchValueError(
            f"technique {method.name} brings its own warps; got warp {warp!r} as well (pass "
            f"warp=None)")
    f, layout, density = resolve_cell(integrand, sampler, warp, dim)
    seed, dtype = count(seed, "seed", minimum=0), as_dtype(dtype)
    first_trial = count(first_trial, "first_trial", minimum=0)
    image = _check_image(image, first_trial, trials)
    pixels = None  # (f.pixel_values, image) for an integrand that depends on the pixel
    pixel_exact = None
    if image is not None:
        layout = layout.for_image(image)
        if callable(getattr(f, "pixel_values", None)):
            pixels = (f.pixel_values, image)
            pixel_exact = f.pixel_exact(image)
    if method.name == _techniques.DEFAULT_TECHNIQUE:
        layout.check(n, dim)
    parts = method.parts(n, layout, dim)
    for part in parts:
        part.layout.check_dtype(part.n, part.dim, dtype)
    method = copy.copy(method)  # bound to this cell only: a shared technique stays unbound
    method.bind(f, density, dim)
    budget = parse_budget(memory_budget)
    # Before any block runs: oneMKL picks a vector-math kernel on a function's first call,
    # and a first call made by several threads at once can run a low-accuracy kernel for one
    # thread's chunk (rare, only in a fresh process). Making every first call here, from one
    # thread, keeps estimates bit-identical from run to run; see engine/vector_math.py.
    settle_vector_math()
    device = torch.device(device)
    itemsize = torch.empty((), dtype=dtype).element_size()
    threads = torch.get_num_threads() if device.type == "cpu" else 1
    plans = []
    for part in parts:
        estimate = estimate_cell(part.layout, part.n, part.dim, trials,
                                 point_dim=f.point_dim * part.evaluations, itemsize=itemsize,
                                 budget=budget, threads=threads)
        if not estimate.fits:
            raise MemoryBudgetError(f"{part.layout.name}: {estimate.reason} (estimated "
                                    f"{estimate.describe()})")
        plans.append(estimate.plan)
    where = f"integrand {f.name} (layout {layout.name}, dim {dim}, n {n}, trials {trials})"
    total = sum(part.n for part in parts) * trials
    report = _resolve_progress(progress, f"{layout.name} n={n} dim={dim}", total)

    start = time.perf_counter()
    means, done = [], 0
    for index, (part, plan) in enumerate(zip(parts, plans)):
        offset = done
        part_report = None if report is None else (
            lambda points, _total, offset=offset: report(offset + points, total))
        means.append(_run_part(method, index, part, plan, f, pixels, density, dim, n, trials,
                               _techniques.part_seed(seed, part.stream), first_trial, dtype, device,
                               part_report, where, budget))
        done += part.n * trials
    estimates = method.combine(means)
    seconds = time.perf_counter() - start
    if not bool(torch.isfinite(estimates).all()):
        bad = int((~torch.isfinite(estimates)).nonzero()[0, 0])
        raise NonFiniteValueError(
            f"{where}: technique {method.label} gave {estimates[bad].item()} in trial "
            f"{first_trial + bad}")
    plan = plans[0]
    return TrialResult(
        estimates=estimates, seconds=seconds, integrand=f.name, sampler=layout.name,
        warp=density.name, dim=dim, n=n, trials=trials, seed=seed,
        dtype=str(dtype).replace("torch.", ""), exact=f.exact, abs_exact=f.abs_exact,
        block=plan.block, chunks=plan.chunks, workers=plan.workers,
        peak_bytes=max(p.peak_bytes for p in plans), technique=method.label, image=image,
        pixel_exact=pixel_exact,
    )


def _at_pixels(f, pixels, indices: range):
    """``f`` itself, or for an integrand that depends on the pixel (``pixels`` is
    ``(pixel_values, image)``) the callable of a unit's trials ``indices``: trial t is pixel
    ``(t mod width, t div width)``."""
    if pixels is None:
        return f
    pixel_values, image = pixels
    t = torch.arange(indices.start, indices.stop, dtype=torch.int64)
    where = torch.stack([t % image[0], t // image[0]], -1)
    return lambda x: pixel_values(x, where, image)


def _run_part(method, index, part, plan, f, pixels, density, dim, n, trials, seed, first_trial,
              dtype, device, report, where, budget) -> torch.Tensor:
    """The per-trial means ``(trials, s)`` of one part's statistics: the part's points drawn
    chunk by chunk from the streams of ``(seed, trial, chunk)``, each chunk's statistics
    summed in an order fixed by the chunk's length, the chunk means weighted by their sizes."""
    layout = part.layout
    chunk_means: list = [None]
    draw_device = device if layout.index_wise else torch.device("cpu")
    shared_keys = _SharedKeys(layout, part.n, part.dim, seed, draw_device, plan.chunks)
    lock = threading.Lock()
    buffers = _UnitBuffers(dtype, device) if device.type == draw_device.type == "cpu" and (
        layout.forms_in_place or dtype == torch.float32) else None  # the CPU loops write into it

    def run_unit(unit: int) -> int:
        block, chunk = divmod(unit, plan.chunks)
        first = block * plan.block
        sets = min(plan.block, trials - first)
        indices = range(first_trial + first, first_trial + first + sets)
        generators = chunk_generators(seed, indices, chunk, draw_device)
        keys = shared_keys.take(block, indices, generators if chunk == 0 else None)
        length = min(part.n, (chunk + 1) * plan.chunk_points) - chunk * plan.chunk_points
        out = buffers.take((sets, length, part.dim)) if buffers is not None else None
        u = layout.sample_chunk(part.n, part.dim, chunk, keys, generators, dtype,
                                out=out).to(device)
        values, x = method.statistics(index, _at_pixels(f, pixels, indices), density, u)
        values = values.transpose(1, 2)  # (rows, s, m)
        rows, stats, points = values.shape
        shift = values[:, :, :1]  # summing h - h[0] keeps f + 1e8 exact to rounding of h itself
        sums = row_sums((values - shift).reshape(rows * stats, points)).reshape(rows, stats)
        if not bool(torch.isfinite(sums).all()):  # NaN and inf reach the sums: scan only then
            column = int((~torch.isfinite(sums)).nonzero()[0, 1])
            raise _non_finite(values[:, column], u, x, first_trial + first, f, layout, density,
                              dim, n, chunk * plan.chunk_points)
        with lock:
            if chunk_means[0] is None:
                chunk_means[0] = torch.empty(trials, plan.chunks, stats, dtype=torch.float64)
        chunk_means[0][first:first + sets, chunk] = (shift[:, :, 0] + sums / points).cpu()
        shared_keys.release(block)
        return sets * points

    _run_units(run_unit, plan, report, part.n * trials, where, budget)
    table = chunk_means[0]
    if plan.chunks == 1:
        return table[:, 0].clone()
    last = part.n - (plan.chunks - 1) * plan.chunk_points
    weights = torch.full((plan.chunks,), plan.chunk_points / part.n, dtype=torch.float64)
    weights[-1] = last / part.n
    stats = table.shape[-1]
    combined = row_sums((table * weights[:, None]).transpose(1, 2).reshape(trials * stats, -1))
    return combined.reshape(trials, stats)


class _UnitBuffers:
    """Each worker thread's buffer for its units' points, reused from unit to unit (memory
    written again instead of fresh pages faulted in); it lives as long as the run."""

    def __init__(self, dtype: torch.dtype, device: torch.device):
        self.dtype, self.device, self.local = dtype, device, threading.local()

    def take(self, shape: tuple[int, int, int]) -> torch.Tensor:
        """A contiguous ``shape`` view of the calling thread's buffer (grown when short)."""
        size = shape[0] * shape[1] * shape[2]
        flat = getattr(self.local, "flat", None)
        if flat is None or flat.numel() < size:
            flat = self.local.flat = torch.empty(size, dtype=self.dtype, device=self.device)
        return flat[:size].view(shape)


def _check_image(image, first_trial: int, trials: int) -> tuple[int, int] | None:
    """``image`` as ``(width, height)``, checked against the trials it must hold."""
    if image is None:
        return None
    if (not isinstance(image, (tuple, list)) or len(image) != 2
            or any(isinstance(v, bool) or not isinstance(v, int) for v in image)):
        raise StratbenchTypeError(f"image must be (width, height), two ints >= 1; got {image!r}")
    width, height = (count(v, f"image[{k}]") for k, v in enumerate(image))
    if first_trial + trials > width * height:
        raise StratbenchValueError(
            f"image {width} x {height} has {width * height} pixels, but the trials run to "
            f"{first_trial + trials - 1} (first_trial {first_trial} + trials {trials}); "
            f"trials must be at most width * height")
    return width, height


class _SharedKeys:
    """The keys of the blocks whose units run: drawn once per block, by the first worker
    that needs them, and dropped when the block's last chunk is done (a block's chunks are
    units in a row, so at most one block per worker is held at a time)."""

    def __init__(self, layout, n: int, dim: int, seed: int, device, chunks: int):
        self.layout, self.n, self.dim, self.seed, self.device = layout, n, dim, seed, device
        self.chunks = chunks
        self.lock = threading.Lock()
        self.held: dict[int, list] = {}  # block -> [ready event, keys, error, chunks left]

    def take(self, block: int, trials: range, streams: list | None):
        """The block's keys; ``streams``: its trials' fresh chunk-0 generators, if the caller
        has them (:meth:`~stratbench.samplers.Sampler.keys_of`)."""
        if self.chunks == 1:
            return self.layout.keys_of(self.n, self.dim, self.seed, trials, self.device, streams)
        with self.lock:
            entry = self.held.get(block)
            first = entry is None
            if first:
                entry = self.held[block] = [threading.Event(), None, None, self.chunks]
        if first:
            try:
                entry[1] = self.layout.keys_of(self.n, self.dim, self.seed, trials, self.device,
                                               streams)
            except BaseException as exc:  # every unit of the block fails with it
                entry[2] = exc
                raise
            finally:
                entry[0].set()
        entry[0].wait()
        if entry[2] is not None:
            raise entry[2]
        return entry[1]

    def release(self, block: int) -> None:
        if self.chunks == 1:
            return
        with self.lock:
            entry = self.held[block]
            entry[3] -= 1
            if not entry[3]:
                del self.held[block]


def _run_units(run_unit, plan: Plan, report: Progress | None, total: int, where: str,
               budget: int) -> None:
    """Run every unit of ``plan`` on ``plan.workers`` threads (each takes the next unit in
    turn); the first failure stops the others and is raised, an allocation failure as
    :class:`~stratbench.core.errors.AllocationError`."""
    lock = threading.Condition()
    state = {"next": 0, "done": 0, "error": None, "started": 0, "entered": 0, "left": 0}

    def worker() -> None:
        while True:
            with lock:
                if state["error"] is not None or state["next"] >= plan.units:
                    return
                unit = state["next"]
                state["next"] += 1
            try:
                points = run_unit(unit)
            except BaseException as exc:  # handed to the caller's thread below
                with lock:
                    if state["error"] is None:
                        state["error"] = exc
                return
            if report is not None:
                with lock:
                    state["done"] += points
                    report(state["done"], total)

    def thread_worker() -> None:
        with lock:
            state["entered"] += 1
        try:
            worker()
        finally:
            with lock:
                state["left"] += 1
                lock.notify_all()

    def wait_for_workers() -> None:
        # Not Thread.join: on CPython 3.11, a join interrupted by Ctrl-C can make later joins
        # return while the thread still runs, and a thread still inside torch when the
        # interpreter exits aborts the process. A thread that enters after an interrupt finds
        # the error set and leaves without touching torch.
        with lock:
            while state["left"] < max(state["entered"], state["started"]):
                lock.wait()

    if plan.workers > 1:
        # one intra-op thread per worker while they run: each worker's ops would otherwise
        # start OpenMP teams of the full thread count, workers * threads threads on as many
        # cores (independent at the bench's shape ran 46 ms on 2 workers against 36 ms on 1;
        # 35 ms with this). torch.set_num_threads also sets the count that threads starting
        # meanwhile inherit; the caller's count is restored however the run ends
        intra = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            try:
                for _ in range(plan.workers):
                    threading.Thread(target=thread_worker).start()
                    with lock:
                        state["started"] += 1
                wait_for_workers()
            except BaseException as exc:  # an interrupt: stop the workers after their current unit
                with lock:
                    state["error"] = state["error"] or exc
                raise
            finally:
                wait_for_workers()
        finally:
            torch.set_num_threads(intra)
    else:
        worker()
    error = state["error"]
    if error is None:
        return
    if _allocation_failure(error):
        raise AllocationError(
            f"{where}: memory ran out during the run ({error}); it was planned at "
            f"{format_bytes(plan.peak_bytes)} under a budget of {format_bytes(budget)} with "
            f"{plan.workers} worker(s) and {format_bytes(available_memory())} now available; "
            f"lower memory_budget, threads, n or trials") from error
    raise error
