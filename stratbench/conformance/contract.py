"""The contract checks: shape, dtype, the open cube, determinism, own streams, marginal
uniformity, declared strata in both dtypes, admissible counts and the stated theory.

Each check takes a :class:`~stratbench.samplers.Sampler` instance and raises
:class:`ConformanceError` naming the layout, the property and the evidence. A layout exempt
from a property declares it in ``Sampler.exemptions`` (property name -> reason); the suite
then skips it and says why. The statistical check here (marginal uniformity) is a KS test at
its share of the battery's false-alarm rate (:data:`~stratbench.conformance.common.ALPHA`).
"""

from __future__ import annotations

import math

import torch
from scipy import stats

from ..core.errors import InadmissibleSampleCount, StratbenchError
from ..samplers import Sampler
from ..samplers.rates import SMOOTHNESS
from .common import ALPHA, ConformanceError, battery_sets, case, dims, generator, sample

#: dimensions and target sizes the checks use (n rounded to the layout's nearest admissible)
DIMS = (1, 2, 3, 5)
TARGET_N = 64
STRATIFICATION_TARGETS = (16, 64, 100)
#: float32 strata are checked again on large sets, where float32 steps near 1 (2^-24) come
#: close to the cell widths: (dim, target n)
FLOAT32_STRATA_CASES = ((1, 2**16), (2, 2**16), (2, 2**20))
UNIFORMITY_DIMS, UNIFORMITY_N, UNIFORMITY_TRIALS = (1, 2, 5), 16, 3000


def _dims(sampler: Sampler, wanted=DIMS) -> list[int]:
    return dims(sampler, wanted)


def _case(sampler: Sampler, dim: int, target: int = TARGET_N) -> int:
    return case(sampler, dim, target)


def check_shape_dtype_open_cube(sampler: Sampler) -> None:
    """Sets have shape ``(trials, n, dim)`` and the requested dtype, inside the open cube.

    Every value lies strictly inside (0, 1), in float64 and in float32, at dims 1, 2, 3, 5
    (those the layout supports).

    Parameters
    ----------
    sampler : Sampler
        The layout under test (an instance, registered or not).

    Raises
    ------
    ConformanceError
        Naming the layout, the property and the evidence.
    """
    for dim in _dims(sampler):
        n = _case(sampler, dim)
        for dtype in (torch.float64, torch.float32):
            points = sample(sampler, "shape_dtype_open_cube", n, dim, trials=7,
                            generator=generator(0), dtype=dtype)
            if points.shape != (7, n, dim) or points.dtype != dtype:
                raise ConformanceError(sampler, "shape_dtype_open_cube",
                                       f"got {tuple(points.shape)} {points.dtype} for "
                                       f"(7, {n}, {dim}) {dtype}")
            inside = (points > 0) & (points < 1)
            if not bool(inside.all()):
                bad = (~inside).nonzero()[0].tolist()
                raise ConformanceError(sampler, "shape_dtype_open_cube",
                                       f"value {points[tuple(bad)].item()} at {bad} is not in (0, 1)")


def check_determinism(sampler: Sampler) -> None:
    """The same generator state gives the same sets; trials and seeds give different sets.

    Parameters
    ----------
    sampler : Sampler
        The layout under test (an instance, registered or not).

    Raises
    ------
    ConformanceError
        Naming the layout, the property and the evidence.
    """
    dim = _dims(sampler, (3, 2, 1))[0]
    n = _case(sampler, dim)
    a = sample(sampler, "determinism", n, dim, trials=5, generator=generator(11))
    b = sample(sampler, "determinism", n, dim, trials=5, generator=generator(11))
    if not torch.equal(a, b):
        raise ConformanceError(sampler, "determinism",
                               "two runs from the same generator state differ")
    for i in range(5):
        for j in range(i):
            if torch.equal(a[i], a[j]):
                raise ConformanceError(sampler, "determinism",
                                       f"trials {j} and {i} drew the same set")
    other = sample(sampler, "determinism", n, dim, trials=5, generator=generator(12))
    if torch.equal(a, other):
        raise ConformanceError(sampler, "determinism",
                               "seeds 11 and 12 gave the same sets: the generator is ignored")


def check_own_generator(sampler: Sampler) -> None:
    """The layout draws only from the generators given.

    Torch's global generator is left untouched, and each stream's set of
    ``sample_streams`` depends on its own generator only.

    Parameters
    ----------
    sampler : Sampler
        The layout under test (an instance, registered or not).

    Raises
    ------
    ConformanceError
        Naming the layout, the property and the evidence.
    """
    dim = _dims(sampler, (2, 1))[0]
    n = _case(sampler, dim)
    before = torch.get_rng_state()
    sample(sampler, "own_generator", n, dim, trials=3, generator=generator(3))
    if not torch.equal(before, torch.get_rng_state()):
        raise ConformanceError(sampler, "own_generator",
                               "it drew from torch's global generator")
    dim = _dims(sampler, (4, 3, 2, 1))[0]
    n = _case(sampler, dim)
    try:
        streams = sampler.sample_streams(n, dim, [generator(5), generator(6)])
    except StratbenchError as exc:
        raise ConformanceError(sampler, "own_generator", f"sample_streams raised {exc}") from exc
    for k, seed in enumerate((5, 6)):
        alone = sample(sampler, "own_generator", n, dim, trials=1, generator=generator(seed))[0]
        if not torch.equal(streams[k], alone):
            raise ConformanceError(sampler, "own_generator",
                                   f"stream {k} of sample_streams differs from sample() with "
                                   f"its generator alone")


def check_marginal_uniformity(sampler: Sampler) -> None:
    """One point per trial, chosen at random, is uniform in every coordinate (KS test).

    Picking the point at random makes the draws independent across trials and, for an
    unbiased layout, exactly uniform, so the KS null distribution applies; the check's share
    of the battery's false-alarm rate (:data:`~stratbench.conformance.common.ALPHA`) is split
    over the dims and coordinates. It draws :data:`UNIFORMITY_TRIALS` sets (times the layout's
    ``battery_scale``, at least 150).

    Parameters
    ----------
    sampler : Sampler
        The layout under test (an instance, registered or not).

    Raises
    ------
    ConformanceError
        Naming the layout, the property and the evidence.
    """
    tested = _dims(sampler, UNIFORMITY_DIMS)
    level = ALPHA["marginal_uniformity"] / sum(tested)
    trials = battery_sets(sampler, UNIFORMITY_TRIALS, minimum=150)
    for dim in tested:
        n = _case(sampler, dim, UNIFORMITY_N)
        points = sample(sampler, "marginal_uniformity", n, dim, trials=trials,
                        generator=generator(21))
        pick = torch.randint(0, n, (trials,), generator=generator(22))
        chosen = points[torch.arange(trials), pick]
        for axis in range(dim):
            p_value = stats.kstest(chosen[:, axis].numpy(), "uniform").pvalue
            if p_value <= level:
                raise ConformanceError(sampler, "marginal_uniformity",
                                       f"dim {dim}, coordinate {axis}: KS p = {p_value:.2e}")


def cell_counts(points: torch.Tensor, dims: tuple[int, ...], counts: tuple[int, ...]) -> torch.Tensor:
    """Points per cell of a product grid, per set.

    Parameters
    ----------
    points : torch.Tensor
        ``(trials, n, dim)`` points in [0, 1].
    dims : tuple of int
        The axes the grid cuts.
    counts : tuple of int
        Equal intervals along each of ``dims``.

    Returns
    -------
    torch.Tensor
        int64 ``(trials, prod(counts))``; the first of ``dims`` varies slowest.
    """
    index = torch.zeros(points.shape[:-1], dtype=torch.int64)
    for axis, cells in zip(dims, counts):
        index = index * cells + (points[..., axis] * cells).floor().long().clamp_(0, cells - 1)
    return torch.stack([torch.bincount(row, minlength=math.prod(counts)) for row in index])


def strata_broken(sampler: Sampler, points: torch.Tensor, n: int, dim: int, dtype) -> str | None:
    """The first declared partition that a batch of sets breaks.

    Parameters
    ----------
    sampler : Sampler
        The layout whose ``strata(n, dim)`` are checked.
    points : torch.Tensor
        ``(trials, n, dim)`` sets of the layout.
    n : int
        Points per set.
    dim : int
        Dimension of the cube.
    dtype : torch.dtype
        The sets' dtype, for the message.

    Returns
    -------
    str or None
        The broken partition, its cells off and the worst excess; None if all hold.
    """
    for strat in sampler.strata(n, dim):
        counts = cell_counts(points.to(torch.float64), strat.dims, strat.counts)
        off = counts != strat.per_cell
        if bool(off.any()):
            worst = int((counts - strat.per_cell).abs().max())
            return (f"n {n}, dim {dim}, {str(dtype).replace('torch.', '')}: {strat} violated "
                    f"({int(off.sum())} cells off, the worst by {worst})")
    return None


def check_declared_stratification(sampler: Sampler) -> None:
    """Every partition the layout declares (``strata(n, dim)``) holds exactly ``per_cell``
    points per cell, at several n and dims, in float64 and in float32; on large float32 sets
    too, unless the layout refuses them (``check_dtype``) because float32 cannot hold them.
    A layout that declares no partition passes (the report notes it).

    Parameters
    ----------
    sampler : Sampler
        The layout under test (an instance, registered or not).

    Raises
    ------
    ConformanceError
        Naming the layout, the property and the evidence.
    """
    cases = [(dim, target, dtype) for dim in _dims(sampler) for target in STRATIFICATION_TARGETS
             for dtype in (torch.float64, torch.float32)]
    cases += [(dim, target, torch.float32) for dim, target in FLOAT32_STRATA_CASES
              if dim in _dims(sampler, (dim,))]
    for dim, target, dtype in cases:
        n = _case(sampler, dim, target)
        if not sampler.strata(n, dim):
            continue
        if not sampler.holds(n, dim, dtype):
            try:
                sampler.sample(n, dim, generator=generator(8), dtype=dtype)
            except StratbenchError:
                continue  # refused up front, as it must
            raise ConformanceError(sampler, "declared_stratification",
                                   f"n {n}, dim {dim}: holds() says float32 cannot keep its "
                                   f"strata, yet sample() returned float32 points")
        trials = 6 if n <= 4096 else 2
        points = sample(sampler, "declared_stratification", n, dim, trials=trials,
                        generator=generator(8), dtype=dtype)
        broken = strata_broken(sampler, points, n, dim, dtype)
        if broken:
            raise ConformanceError(sampler, "declared_stratification", broken)


def declares_strata(sampler: Sampler) -> bool:
    """Whether the layout declares a partition at any of the suite's cases.

    Parameters
    ----------
    sampler : Sampler
        The layout under test.

    Returns
    -------
    bool
        True if ``strata(n, dim)`` is non-empty for some dim and target n the suite uses.
    """
    return any(sampler.strata(_case(sampler, dim, target), dim)
               for dim in _dims(sampler) for target in STRATIFICATION_TARGETS)


def check_admissible_n(sampler: Sampler) -> None:
    """Inadmissible counts are refused helpfully and rounded to admissible ones.

    An inadmissible n raises InadmissibleSampleCount naming it and admissible neighbours;
    ``round_n`` returns an admissible count.

    Parameters
    ----------
    sampler : Sampler
        The layout under test (an instance, registered or not).

    Raises
    ------
    ConformanceError
        Naming the layout, the property and the evidence.
    """
    dim = _dims(sampler, (2, 1))[0]
    for target in (1, 10, 100, 1000):
        rounded = sampler.round_n(target, dim)
        if not sampler.admits(rounded, dim):
            raise ConformanceError(sampler, "admissible_n",
                                   f"round_n({target}, {dim}) = {rounded} is not admissible")
    bad = next((n for n in range(2, 200) if not sampler.admits(n, dim)), None)
    if bad is None:
        return
    try:
        sampler.sample(bad, dim, generator=generator(0))
    except InadmissibleSampleCount as err:
        if str(bad) not in str(err) or not err.nearest or "nearest" not in str(err):
            raise ConformanceError(sampler, "admissible_n",
                                   f"the message for n = {bad} names no nearest counts: {err}")
        if not all(sampler.admits(m, dim) for m in err.nearest):
            raise ConformanceError(sampler, "admissible_n",
                                   f"nearest counts {err.nearest} are not all admissible")
        return
    raise ConformanceError(sampler, "admissible_n",
                           f"admits({bad}, {dim}) is False but sample() did not raise")


def check_theory(sampler: Sampler) -> None:
    """``expected_slope`` is None or a negative number for every class, and ``log_power`` a
    number >= 0; a randomized layout (one whose trials differ) states a slope for some class
    and dim (None everywhere says nothing to measure against: the default is plain Monte
    Carlo's -1), and a layout that declares strata never states a smooth slope slower than
    -1 (its cells are jittered sampling's at worst fixed strata: -1).

    Parameters
    ----------
    sampler : Sampler
        The layout under test (an instance, registered or not).

    Raises
    ------
    ConformanceError
        Naming the layout, the property and the evidence.
    """
    stated = False
    for dim in _dims(sampler):
        for smoothness in SMOOTHNESS:
            for additive in (False, True):
                slope = sampler.theory(smoothness, dim, additive)
                if slope is not None and not (isinstance(slope, (int, float)) and slope < 0):
                    raise ConformanceError(sampler, "theory",
                                           f"expected_slope({smoothness!r}, {dim}) = {slope!r}")
                stated |= slope is not None
                power = sampler.log_power(smoothness, dim, additive)
                if not (isinstance(power, (int, float)) and power >= 0):
                    raise ConformanceError(
                        sampler, "theory",
                        f"log_power({smoothness!r}, {dim}, additive={additive}) = {power!r}")
        smooth = sampler.theory("smooth", dim, False)
        if smooth is not None and smooth > -1 and sampler.strata(_case(sampler, dim), dim):
            raise ConformanceError(sampler, "theory",
                                   f"expected_slope('smooth', {dim}) = {smooth} is slower than "
                                   f"plain Monte Carlo for a layout that declares strata")
    if not stated and "determinism" not in sampler.exemptions:
        raise ConformanceError(sampler, "theory",
                               "a randomized layout states no slope for any class or dim; "
                               "keep the default (plain Monte Carlo's) or state its rates")
