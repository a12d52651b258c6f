"""One conformance suite over every registered sampler (strata layout), through the public
``stratbench.testing.check_sampler``; then layout-specific properties."""

from __future__ import annotations

import pytest
import torch

import stratbench as sb
from stratbench.core.stats import Z
from stratbench.core.errors import InadmissibleSampleCount, StratbenchTypeError, UnknownNameError
from stratbench.core.numerics import open_unit_interval
from stratbench.samplers.permutations import kensler_permute

from stratbench.conformance import CHECKS, ConformanceError, cell_counts
from stratbench.samplers import Sampler, Stratification
from stratbench.testing import check_sampler

SAMPLERS = sb.samplers.buildable()  # from_file needs a path: tests/test_from_file.py


def gen(seed=0):
    return torch.Generator().manual_seed(seed)


def case(name, dim, target=64):
    sampler = sb.samplers.get(name)
    return sampler, sampler.round_n(target, dim)


@pytest.mark.parametrize("check", list(CHECKS))
@pytest.mark.parametrize("name", SAMPLERS)
def test_conformance(name, check):
    """Every registered layout passes every property of stratbench.testing.check_sampler."""
    report = check_sampler(sb.samplers.get(name), checks=[check])
    if check in report.exempt:
        pytest.skip(f"{name} exempt from {check}: {report.exempt[check]}")
    assert report.passed == [check]


def test_every_layout_that_partitions_declares_its_stratification():
    """The stratification check cannot pass vacuously: only the layouts that promise no
    partition (plain Monte Carlo, a Kronecker sequence, a Poisson disk set, the optimized
    blue-noise sets) are exempt."""
    exempt = {name for name in SAMPLERS
              if "declared_stratification" in sb.samplers.get(name).exemptions}
    assert exempt == {"independent", "kronecker", "poisson_disk", "sliced_ot",
                      "gaussian_blue_noise"}
    for name in SAMPLERS:
        sampler = sb.samplers.get(name)
        if name not in exempt:
            assert sampler.strata(sampler.round_n(64, 2), 2), name


def test_open_interval_clamp_in_float32():
    edge = torch.tensor([0.0, 1e-50, 1.0 - 1e-12, 1.0], dtype=torch.float64)
    for dtype in (torch.float32, torch.float64):
        inside = open_unit_interval(edge.to(dtype))
        assert bool((inside > 0).all()) and bool((inside < 1).all())


class _Uniform(Sampler):
    """A correct toy layout: one jittered stratum per point along the first axis."""

    name = "toy_uniform"

    def _sample(self, n, dim, trials, generator):
        u = torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)
        u[..., 0] = (torch.arange(n, dtype=torch.float64) + u[..., 0]) / n
        return u

    def strata(self, n, dim):
        return [Stratification((0,), (n,), 1)]

    def expected_slope(self, smoothness, dim, additive=False):
        return -1.0 if smoothness != "singular" else None


class _OutsideCube(_Uniform):
    name = "toy_outside"

    def _sample(self, n, dim, trials, generator):
        return 2 * torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)


class _IgnoresGenerator(_Uniform):
    name = "toy_global_rng"

    def _sample(self, n, dim, trials, generator):
        u = torch.rand(trials, n, dim, dtype=torch.float64)
        u[..., 0] = (torch.arange(n, dtype=torch.float64) + u[..., 0]) / n
        return u


class _FixedGenerator(_Uniform):
    name = "toy_fixed_seed"

    def _sample(self, n, dim, trials, generator):
        return super()._sample(n, dim, trials, torch.Generator().manual_seed(1))


class _FalseClaim(_Uniform):
    name = "toy_false_claim"

    def strata(self, n, dim):
        return [Stratification(tuple(range(dim)), (2,) * dim, n // 2**dim)] if n >= 2**dim else []


class _Minimal(Sampler):
    """A layout that writes only ``_sample``: no strata, no theory, no registration."""

    def _sample(self, n, dim, trials, generator):
        return torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)


def test_check_sampler_passes_a_correct_user_layout():
    report = check_sampler(_Uniform())
    assert report.passed == list(CHECKS) and not report.exempt and not report.notes


def test_a_minimal_layout_passes_with_notes_on_what_it_leaves_to_the_defaults():
    report = check_sampler(_Minimal())
    assert report.passed == list(CHECKS) and not report.exempt
    assert report.layout == "_Minimal"
    assert any("declares no stratification" in note for note in report.notes)
    assert any("N^-1" in note for note in report.notes)
    assert _Minimal().expected_slope("smooth", 3) == -1.0


@pytest.mark.parametrize("layout, check, message", [
    (_OutsideCube(), "shape_dtype_open_cube", "outside the unit cube"),
    (_IgnoresGenerator(), "own_generator", "global generator"),
    (_FixedGenerator(), "determinism", "drew the same set|generator is ignored"),
    (_FalseClaim(), "declared_stratification", "violated"),
])
def test_check_sampler_catches(layout, check, message):
    """Each defect is caught by its own check, and by the whole suite."""
    with pytest.raises(ConformanceError, match=message) as err:
        check_sampler(layout, checks=[check])
    assert err.value.layout == layout.name and err.value.check == check
    with pytest.raises(ConformanceError):
        check_sampler(layout)


def test_points_outside_the_cube_raise_instead_of_being_clamped():
    with pytest.raises(sb.StratbenchError, match=r"toy_outside returned a point outside"):
        sb.run_trials(lambda x: x.prod(-1), _OutsideCube(), dim=3, n=64, trials=4)


@pytest.mark.parametrize(
    "name, dim, expected",
    [
        ("jittered", 2, [(0, 1)]),
        ("latin_hypercube", 3, [(0,), (1,), (2,)]),
        ("multi_jittered", 2, [(0, 1), (0,), (1,)]),
        ("correlated_multi_jittered", 2, [(0, 1), (0,), (1,)]),
        ("sobol", 2, [(0, 1)]),
        ("padded", 3, [(0, 1), (2,)]),
    ],
)
def test_layouts_declare_their_property(name, dim, expected):
    """Each layout promises (and the suite above then checks) its own stratification."""
    sampler, n = case(name, dim)
    assert {s.dims for s in sampler.strata(n, dim)} >= set(expected)


@pytest.mark.parametrize("n", [7, 335, 4478, 4481])
def test_multi_jittered_counts_without_a_near_square_grid_fill_kenslers_grid(n):
    """An n whose best factorisation is a sliver (335 = 5 x 67, 4478 = 2 x 2239, primes)
    takes Kensler's near-square m x q grid: no cell and no Latin row of the full grid holds
    two points (each set keeps n of its cells)."""
    from stratbench.samplers.multi_jittered import MAX_ASPECT, grid_shape

    m, q = grid_shape(n)
    assert m * q >= n > m * (q - 1) and q <= MAX_ASPECT * m
    points = sb.samplers.get("multi_jittered").sample(n, 2, trials=3, generator=gen(n))
    cells = cell_counts(points, (1, 0), (q, m)).view(3, q, m)
    assert int(cells.max()) == 1 and bool((cells.sum((1, 2)) == n).all())
    for axis in (0, 1):
        assert int(cell_counts(points, (axis,), (m * q,)).max()) == 1
    assert sb.samplers.get("multi_jittered").strata(n, 2) == []


@pytest.mark.parametrize("name", ["multi_jittered", "correlated_multi_jittered"])
@pytest.mark.parametrize("n, trials", [(7, 4000), (335, 2000), (4481, 400)])
def test_grids_with_more_cells_than_points_stay_unbiased(name, n, trials):
    """Where Kensler's grid has m * q > n cells, the cells each set keeps are a random choice,
    so every cell is sampled with probability n / (m * q): the top-right cell (which keeping
    the first n in row order never samples) is occupied in a binomial number of sets, and
    x * y is estimated without bias. Each test at the suite's 1e-4 false-alarm rate."""
    from scipy.stats import binomtest

    from stratbench.samplers.multi_jittered import kensler_grid

    m, q = kensler_grid(n)
    assert m * q > n
    points = sb.samplers.get(name).sample(n, 2, trials=trials, generator=gen(n))
    x, y = points[..., 0], points[..., 1]
    occupied = int(((x >= (m - 1) / m) & (y >= (q - 1) / q)).any(-1).sum())
    assert binomtest(occupied, trials, n / (m * q)).pvalue >= 1e-4, (occupied, trials)
    estimates = (x * y).mean(-1)
    stderr = float(estimates.std()) / trials**0.5
    assert abs(float(estimates.mean()) - 0.25) <= Z * stderr


def test_sobol_first_two_dims_form_a_zero_m_two_net():
    sampler = sb.samplers.get("sobol")
    m = 8
    shapes = {s.counts for s in sampler.strata(2**m, 2)}
    assert shapes == {(2**a, 2 ** (m - a)) for a in range(m + 1)}


def test_jittered_message_matches_design():
    with pytest.raises(InadmissibleSampleCount, match=r"jittered needs n = 1\*M\^2; got 10 for dim 2 \(nearest: 9, 16\)"):
        sb.samplers.get("jittered").sample(10, 2, generator=gen())


def test_jittered_explicit_strata_and_per_stratum():
    sampler = sb.samplers.get("jittered", strata=[4, 4, 2], per_stratum=2)
    points = sampler.sample(64, 3, trials=2, generator=gen())
    assert cell_counts(points, (0, 1, 2), (4, 4, 2)).eq(2).all()
    with pytest.raises(InadmissibleSampleCount):
        sampler.sample(32, 3, generator=gen())


def test_grid_is_fixed_strata_with_more_points_per_cell():
    sampler = sb.samplers.get("grid", strata=3)
    points = sampler.sample(9 * 5, 2, trials=2, generator=gen())
    assert cell_counts(points, (0, 1), (3, 3)).eq(5).all()


def test_unknown_names_and_parameters_suggest():
    with pytest.raises(UnknownNameError, match="did you mean 'jittered'"):
        sb.samplers.get("jitterd")
    with pytest.raises(StratbenchTypeError, match="did you mean 'per_stratum'"):
        sb.samplers.get("jittered", per_strata=2)
    with pytest.raises(ValueError, match="per_stratum"):
        sb.samplers.get("jittered", per_stratum=0)


def _reference_permute(i, l, p):
    """Kensler's listing 3 in plain Python (32-bit unsigned arithmetic)."""
    m = 0xFFFFFFFF
    w = l - 1
    for s in (1, 2, 4, 8, 16):
        w |= w >> s
    while True:
        i ^= p; i = (i * 0xE170893D) & m
        i ^= p >> 16
        i ^= (i & w) >> 4
        i ^= p >> 8; i = (i * 0x0929EB3F) & m
        i ^= p >> 23
        i ^= (i & w) >> 1; i = (i * (1 | p >> 27)) & m
        i = (i * 0x6935FA69) & m
        i ^= (i & w) >> 11; i = (i * 0x74DCB303) & m
        i ^= (i & w) >> 2; i = (i * 0x9E501CC3) & m
        i ^= (i & w) >> 2; i = (i * 0xC860A3DF) & m
        i &= w
        i ^= i >> 5
        if i < l:
            return (i + p) % l


@pytest.mark.parametrize("length", [1, 2, 7, 16, 100, 1000])
@pytest.mark.parametrize("pattern", [0, 1, 0x51633E2D, 0xFFFFFFFF])
def test_kensler_permute_matches_reference_and_is_a_permutation(length, pattern):
    idx = torch.arange(length, dtype=torch.int64)
    got = kensler_permute(idx, length, torch.tensor(pattern, dtype=torch.int64))
    assert got.tolist() == [_reference_permute(i, length, pattern) for i in range(length)]
    assert sorted(got.tolist()) == list(range(length))


def test_a_layout_without_a_sampling_method_is_refused_when_built():
    class Hollow(Sampler):
        """Defines neither _sample nor _sample_streams."""

    with pytest.raises(sb.StratbenchTypeError, match="Hollow must define _sample or _sample_streams"):
        Hollow()


def _reference_fmix32(x):
    """MurmurHash3's fmix32 (Appleby), in Python integers."""
    x ^= x >> 16
    x = (x * 0x85EBCA6B) & 0xFFFFFFFF
    x ^= x >> 13
    x = (x * 0xC2B2AE35) & 0xFFFFFFFF
    return x ^ (x >> 16)


def test_mix32_is_murmur3s_finaliser():
    from stratbench.samplers.permutations import indexed_pattern, mix32

    words = [0, 1, 2, 0x9E3779B9, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFF, 123456789]
    assert _reference_fmix32(1) == 0x514E28B7  # the published value
    assert mix32(torch.tensor(words)).tolist() == [_reference_fmix32(w) for w in words]
    got = indexed_pattern(torch.tensor([[7], [0xFFFFFFFF]]), torch.arange(5).view(1, -1))
    assert got.tolist() == [[_reference_fmix32((p + i * 0x9E3779B9) & 0xFFFFFFFF) for i in range(5)]
                            for p in (7, 0xFFFFFFFF)]


@pytest.mark.parametrize("length", [1, 7, 16, 1000])
def test_a_rotation_replaces_kenslers_final_rotation(length):
    """kensler_permute(i, l, p, rotation=r) is Kensler's hash of i rotated by r mod l where
    Kensler's listing rotates by p mod l."""
    pattern, rotation = 0x51633E2D, 0xDEADBEEF
    idx = torch.arange(length, dtype=torch.int64)
    got = kensler_permute(idx, length, torch.tensor(pattern), rotation=torch.tensor(rotation))
    assert got.tolist() == [(_reference_permute(i, length, pattern) - pattern + rotation) % length
                            for i in range(length)]


def _latin_support(point, axis):
    """The 8 rows of a Latin set of 8 points: any of them, for every point and axis."""
    return range(8)


def _multi_jittered_support(point, axis):
    """The 1D strata of 16 that a point of a 4 x 4 multi-jittered set may occupy: pair (0, 1)
    keeps point k in cell (column k % 4, row k // 4), so its x lies in one of its column's
    4 strata and its y in one of its row's; pair (2, 3) takes its cells in a shuffled order
    and axis 4 is a 1D Latin set, so there any of the 16."""
    if axis == 0:
        return range(4 * (point % 4), 4 * (point % 4) + 4)
    if axis == 1:
        return range(4 * (point // 4), 4 * (point // 4) + 4)
    return range(16)


@pytest.mark.parametrize("name, n, dim, support", [
    ("latin_hypercube", 8, 3, _latin_support),
    ("multi_jittered", 16, 5, _multi_jittered_support),
])
def test_each_point_lies_in_each_of_its_strata_equally_often(name, n, dim, support):
    """A fixed point's 1D stratum on every axis is uniform over the strata it may occupy (what
    the rotations by independent key words guarantee; Kensler's own rotation would pass this
    test as well): a chi-square test per (point, axis), with a Bonferroni split of the 1e-4
    false-alarm rate, after checking that no trial puts it elsewhere."""
    from scipy.stats import chisquare

    trials = 8000
    points = sb.samplers.get(name).sample_range(n, dim, 0, n, seed=11, trials=trials)
    tests = [(point, axis) for point in (0, 5, n - 1) for axis in range(dim)]
    for point, axis in tests:
        allowed = support(point, axis)
        stratum = (points[:, point, axis] * n).floor().long()
        assert int(stratum.min()) >= allowed.start and int(stratum.max()) < allowed.stop
        counts = torch.bincount(stratum - allowed.start, minlength=len(allowed))
        assert chisquare(counts.numpy()).pvalue >= 1e-4 / len(tests), (point, axis, counts)


def test_multi_jittered_shuffles_each_column_on_its_own():
    """What separates multi-jittered from Kensler's correlated variant: each column's sub-rows
    are its own permutation. Two columns of an 8 x 8 grid share theirs with probability 1/8! if
    independent (always under CMJ); over 200 sets, 3 or more coincidences have probability
    below 1e-7."""
    n, sets = 64, 200

    def sub_rows(name):
        x = sb.samplers.get(name).sample_range(n, 2, 0, n, seed=2, trials=sets)[..., 0]
        cell = (x * 8).floor()
        return ((x * 8 - cell) * 8).floor().long().view(sets, 8, 8)  # (set, row, column)

    mj = sub_rows("multi_jittered")
    assert int((mj[:, :, 0] == mj[:, :, 1]).all(-1).sum()) <= 2
    cmj = sub_rows("correlated_multi_jittered")
    assert bool((cmj == cmj[:, :, :1]).all())


@pytest.mark.parametrize("name, params, n", [
    ("latin_hypercube", {}, 2**32 + 1),
    ("multi_jittered", {}, 2**33),
    ("correlated_multi_jittered", {}, 2**33),
    ("correlated_multi_jittered", {"aspect": 2.0}, 2**32 - 1),  # 2^32 + 54837 cells
])
def test_permuted_ranges_past_32_bits_are_refused_before_anything_runs(name, params, n):
    """Kensler's permutation covers 2^32 entries: a set or grid past that is not admitted,
    and the message names the largest count that is."""
    layout = sb.samplers.get(name, **params)
    assert layout.admits(2**20, 2) and not layout.admits(n, 2)
    with pytest.raises(InadmissibleSampleCount, match="32-bit") as info:
        layout.check(n, 2)
    nearest = info.value.nearest[0]
    assert nearest < n and layout.admits(nearest, 2) and layout.permuted_length(nearest) <= 2**32
