"""Chunk-addressable streams: index-wise layouts build any range of a set, the engine cuts
trials into chunks, and estimates do not depend on budgets, threads or how a set is split."""

from __future__ import annotations

import math

import pytest
import torch

import stratbench as sb
from stratbench.core.stats import Z
from stratbench.core.streams import chunk_generator, chunk_seed, key_generator, trial_seed
from stratbench.samplers import base as sampler_base
from stratbench.samplers.cell_points import drawing
from sizes import scaled

def _default_constructible() -> list[str]:
    """Layouts that build without parameters (``from_file`` needs a path)."""
    names = []
    for name in sb.samplers.names():
        try:
            sb.samplers.get(name)
        except TypeError:
            continue
        names.append(name)
    return names


LAYOUTS = _default_constructible()
INDEX_WISE = [name for name in LAYOUTS if sb.samplers.get(name).index_wise]
#: every layout the engine streams, by name or ``name:parameter=value``
STREAMING = ["independent", "jittered", "grid", "padded", "correlated_multi_jittered",
             "latin_hypercube", "multi_jittered", "lattice", "kronecker", "pmj02"] + \
    [f"sobol:scramble={s}" for s in ("none", "shift", "lms", "owen", "fast_owen")] + \
    [f"halton:scramble={s}" for s in ("permute_digits", "owen", "none")]
#: streaming layouts that promise no partition of the cube
UNSTRATIFIED = {"independent", "kronecker"}
#: the unrandomized sets (the same in every trial: no unbiased estimate to test)
RANDOMIZED = [spec for spec in STREAMING if not spec.endswith("scramble=none")]


def _layout(spec: str):
    """The layout a STREAMING entry names."""
    name, _, parameter = spec.partition(":")
    params = dict([parameter.split("=")]) if parameter else {}
    return sb.samplers.get(name, **params)


@pytest.fixture
def small_chunks(monkeypatch):
    """Chunks of 48 coordinates, so small sets span many chunks."""
    monkeypatch.setattr(sampler_base, "CHUNK_COORDINATES", 48)


@pytest.fixture
def restore_threads():
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


def product_exp(x):
    return torch.exp(x).prod(-1)


def test_the_required_layouts_stream():
    assert all(_layout(spec).index_wise for spec in STREAMING)
    assert {spec.partition(":")[0] for spec in STREAMING} <= set(INDEX_WISE)


def test_chunk_zero_is_the_trial_stream_and_other_chunks_differ():
    assert chunk_seed(7, 3, 0) == trial_seed(7, 3)
    seeds = {chunk_seed(7, t, c) for t in range(20) for c in range(20)}
    assert len(seeds) == 400
    a = torch.rand(4, generator=chunk_generator(7, 3, 1))
    assert torch.equal(a, torch.rand(4, generator=chunk_generator(7, 3, 1)))
    assert not torch.equal(a, torch.rand(4, generator=key_generator(7, 3)))


def _n(name: str, dim: int, target: int) -> int:
    return _layout(name).round_n(target, dim)


@pytest.mark.parametrize("name", LAYOUTS)
@pytest.mark.parametrize("dim", [1, 3])
def test_ranges_concatenate_to_the_whole_set(name, dim, small_chunks):
    layout = sb.samplers.get(name)
    n = _n(name, dim, scaled(name, 100, 24))
    whole = layout.sample_range(n, dim, 0, n, seed=4, trials=3)
    assert whole.shape == (3, n, dim)
    for cuts in ([0, 1, n], [0, 17, 18, 60, n], [0, n // 2, n]):
        cuts = sorted(set(min(c, n) for c in cuts))
        parts = [layout.sample_range(n, dim, a, b, seed=4, trials=3) for a, b in zip(cuts, cuts[1:])]
        assert torch.equal(torch.cat(parts, dim=1), whole)
    if layout.index_wise:
        assert layout.chunk_count(n, dim) > 1
    else:
        assert layout.chunk_count(n, dim) == 1


@pytest.mark.parametrize("name", STREAMING)
@pytest.mark.parametrize("dim", [2, 3])
def test_sets_built_in_chunks_keep_their_stratification(name, dim, small_chunks):
    layout = _layout(name)
    n = _n(name, dim, 144)
    assert layout.chunk_count(n, dim) > 3
    points = layout.sample_range(n, dim, 0, n, seed=11, trials=4)
    assert bool(((points > 0) & (points < 1)).all())
    strata = layout.strata(n, dim)
    assert strata or name in UNSTRATIFIED
    for s in strata:
        index = torch.zeros(points.shape[:2], dtype=torch.int64)
        for axis, count in zip(s.dims, s.counts):
            index = index * count + (points[..., axis] * count).long().clamp(max=count - 1)
        cells = math.prod(s.counts)
        for t in range(points.shape[0]):
            filled = torch.bincount(index[t], minlength=cells)
            assert bool((filled == s.per_cell).all()), (s, filled)


@pytest.mark.parametrize("name", RANDOMIZED)
def test_chunked_estimates_are_unbiased(name, small_chunks):
    dim = 2
    n = _n(name, dim, 100)
    res = sb.run_trials(product_exp, _layout(name), dim=dim, n=n, trials=300, seed=2)
    assert res.chunks > 1
    assert abs(res.mean - (math.e - 1) ** 2) <= Z * res.stderr


@pytest.mark.parametrize("name", STREAMING)
def test_estimates_are_bit_identical_across_budgets_threads_and_chunkings(name, small_chunks,
                                                                          restore_threads):
    """Units of whole trials or of single chunks, 1 or 3 workers, budgets from generous down
    to one unit: the same bits (chunk sums are combined in an order fixed by n)."""
    dim = 2
    n = _n(name, dim, 150)
    runs = []
    for threads in (1, 3):
        torch.set_num_threads(threads)
        keys = _layout(name).key_bytes(n, dim)  # one trial's keys beside each unit
        for budget in ("1GiB", 20_000 + 2 * keys, 12_000 + keys):
            res = sb.run_trials(product_exp, _layout(name), dim=dim, n=n, trials=5, seed=8,
                                memory_budget=budget)
            runs.append((res.workers, res.estimates))
    workers = [w for w, _ in runs]
    assert min(workers) == 1 and max(workers) > 1, workers
    for _, estimates in runs[1:]:
        assert torch.equal(estimates, runs[0][1])


@pytest.mark.parametrize("name", STREAMING)
def test_the_engine_evaluates_the_sets_sample_range_gives(name, small_chunks):
    dim = 2
    n = _n(name, dim, 120)
    res = sb.run_trials(lambda x: x.sum(-1), _layout(name), dim=dim, n=n, trials=3, seed=5)
    points = _layout(name).sample_range(n, dim, 0, n, seed=5, trials=3)
    direct = points.sum(-1).mean(-1)
    assert torch.allclose(res.estimates, direct, rtol=1e-13, atol=0)


def test_a_trials_chunks_do_not_depend_on_the_other_trials(small_chunks):
    layout = sb.samplers.get("latin_hypercube")
    few = layout.sample_range(200, 2, 0, 200, seed=3, trials=2)
    many = layout.sample_range(200, 2, 0, 200, seed=3, trials=6)
    assert torch.equal(few, many[:2])


def test_float32_draws_its_own_uniforms_where_no_strata_are_declared():
    layout = sb.samplers.get("independent")
    p32 = layout.sample_range(4096, 2, 0, 4096, seed=1, dtype=torch.float32)
    p64 = layout.sample_range(4096, 2, 0, 4096, seed=1, dtype=torch.float64)
    assert p32.dtype == torch.float32 and bool(((p32 > 0) & (p32 < 1)).all())
    assert not torch.equal(p32, p64.to(torch.float32))  # a stream of its own, not a rounding


@pytest.mark.parametrize("name", ["jittered", "latin_hypercube", "sobol", "pmj02"])
def test_float32_sets_are_the_float64_sets_rounded_into_their_strata(name):
    """Within one float32 step of the float64 set formed from the same uniforms (the float32
    draws of its streams, widened: drawing(float32)), and in the same cell of every declared
    partition (rounding to nearest alone broke them)."""
    layout = sb.samplers.get(name)
    n = _n(name, 2, 2**16)
    p32 = layout.sample_range(n, 2, 0, n, seed=1, dtype=torch.float32)
    with drawing(torch.float32):
        p64 = layout.sample_range(n, 2, 0, n, seed=1, dtype=torch.float64)
    step = torch.finfo(torch.float32).eps  # float32 steps are at most 2^-23 below 1
    assert float((p32.double() - p64).abs().max()) <= step
    for strat in layout.strata(n, 2):
        for axis, cells in zip(strat.dims, strat.counts):
            assert torch.equal((p32[..., axis].double() * cells).floor(),
                               (p64[..., axis] * cells).floor())


@pytest.mark.parametrize("name", RANDOMIZED)
def test_float32_estimates_agree_with_float64_within_their_error(name):
    dim = 2
    n = _n(name, dim, 1024)
    runs = {dtype: sb.run_trials(product_exp, _layout(name), dim=dim, n=n, trials=200, seed=6,
                                 dtype=dtype)
            for dtype in (torch.float32, torch.float64)}
    exact = (math.e - 1) ** 2
    for res in runs.values():
        assert abs(res.mean - exact) <= Z * res.stderr


def test_a_chunk_outside_the_set_is_refused():
    layout = sb.samplers.get("independent")
    with pytest.raises(ValueError, match="chunk 5 is outside"):
        layout.sample_chunk(10, 2, 5, layout.draw_keys(10, 2, [torch.Generator()]),
                            [torch.Generator()])
    with pytest.raises(ValueError, match="start < stop"):
        layout.sample_range(10, 2, 4, 4, seed=0)


def test_an_index_wise_layout_must_build_ranges():
    broken = type("Broken", (sb.samplers.Sampler,), {"index_wise": True})
    with pytest.raises(TypeError, match="_sample_range"):
        broken()


@pytest.mark.parametrize("device", ["cpu", torch.device("cpu")])
@pytest.mark.parametrize("name", ["jittered", "sobol", "latin_hypercube"])
def test_the_device_path_integrates_the_sets_it_draws(device, name):
    """On the device asked for (here the CPU, by the code a CUDA device takes: generators,
    draws, warps and sums follow ``device``), each estimate is the mean of f over the set
    ``sample_range`` returns for that trial and device, to rounding; a device path drawing
    other sets than the streams define would differ by about one standard deviation."""
    n = _n(name, 2, 256)
    res = sb.run_trials(product_exp, name, dim=2, n=n, trials=8, seed=0, device=device)
    points = sb.samplers.get(name).sample_range(n, 2, 0, n, seed=0, trials=8, device=device)
    assert points.device == torch.device(device) and res.estimates.device.type == "cpu"
    means = product_exp(points).mean(1)
    assert float((res.estimates - means).abs().max()) <= 64 * n * torch.finfo(torch.float64).eps


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
@pytest.mark.parametrize("name", RANDOMIZED)
def test_on_a_cuda_device_estimates_match_in_distribution_and_repeat(name):
    dim = 2
    n = _n(name, dim, 4096)
    a = sb.run_trials(product_exp, _layout(name), dim=dim, n=n, trials=200, seed=1, device="cuda")
    b = sb.run_trials(product_exp, _layout(name), dim=dim, n=n, trials=200, seed=1, device="cuda")
    assert torch.equal(a.estimates, b.estimates)
    assert abs(a.mean - (math.e - 1) ** 2) <= Z * a.stderr


def test_a_failure_drawing_a_trials_keys_reaches_the_caller_from_every_worker(small_chunks,
                                                                              restore_threads):
    """The first worker on a trial draws its keys; the others wait for them. When the draw
    fails, every unit of the trial fails with that same error, so the caller sees it and not
    a secondary one."""

    class FailingKeys(sb.samplers.Sampler):
        index_wise = True

        def key_words(self, n, dim):
            return 1

        def draw_keys(self, n, dim, generators):
            raise ValueError("no keys today")

        def _sample_range(self, n, dim, start, stop, keys, generators, dtype):
            raise AssertionError("never reached")

    torch.set_num_threads(3)
    with pytest.raises(ValueError, match="no keys today"):
        sb.run_trials(product_exp, FailingKeys(), dim=2, n=500, trials=2, seed=0)
