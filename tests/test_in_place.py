"""sample_chunk(..., out=buffer): the in-place loops give the reference points bit for bit."""

import numpy as np
import pytest
import torch

import stratbench as sb
from stratbench.core.errors import StratbenchValueError
from stratbench.core.numerics import open_unit_interval
from stratbench.core.streams import chunk_generators
from stratbench.samplers import compiled, in_place
from stratbench.samplers.strata import round_into_strata

pytestmark = pytest.mark.skipif(compiled.numba is None, reason="the loops need numba")

SERVED = [("sobol", {"scramble": "none"}), ("sobol", {"scramble": "shift"}), ("sobol", {}),
          ("lattice", {}), ("lattice", {"periodize": "tent"}), ("kronecker", {}),
          ("independent", {}), ("jittered", {}), ("jittered", {"per_stratum": 3}),
          ("grid", {"strata": 3}), ("latin_hypercube", {}), ("padded", {}),
          ("padded", {"block_size": 1}), ("padded", {"per_stratum": 2}),
          ("multi_jittered", {}), ("correlated_multi_jittered", {})]
SHAPES = [(1, 2**19, 1), (2, 2**12, 3), (3, 64, 3), (4, 1024, 4), (3, 16, 2), (3, 2**17, 2)]
# (dim, n, sets); dim 1 and the last: two chunks (the last starting at an odd index); n = 16:
# nets of fewer than 2^6 points


def _chunk(layout, n, dim, chunk, sets, dtype, out=None):
    streams = chunk_generators(11, range(sets), chunk)
    keys = layout.keys_of(n, dim, 11, range(sets), "cpu", chunk_generators(11, range(sets), 0))
    return layout.sample_chunk(n, dim, chunk, keys, streams, dtype, out=out)


@pytest.mark.parametrize("name, params", SERVED)
@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_in_place_points_are_the_reference_points(name, params, dtype):
    layout = sb.samplers.get(name, **params)
    assert layout.forms_in_place
    for dim, n, sets in SHAPES:
        n = layout.round_n(n, dim)
        for chunk in range(layout.chunk_count(n, dim)):
            reference = _chunk(layout, n, dim, chunk, sets, dtype)
            buffer = torch.full(reference.shape, 7.0, dtype=dtype)  # stale values must go
            got = _chunk(layout, n, dim, chunk, sets, dtype, out=buffer)
            assert got.data_ptr() == buffer.data_ptr()
            assert torch.equal(got, reference), (name, params, dim, n, chunk, dtype)
            with compiled.using(compiled.TORCH):  # the torch path formed and copied in
                assert torch.equal(_chunk(layout, n, dim, chunk, sets, dtype,
                                          out=torch.empty_like(buffer)), reference)


OTHERS = [name for name in sb.samplers.buildable() if name not in ("poisson_disk", "from_file")
          and not sb.samplers.get(name).forms_in_place] + ["sobol:owen", "sobol:fast_owen"]


@pytest.mark.parametrize("name", OTHERS)
def test_a_layout_without_its_own_loop_is_rounded_or_copied_in(name):
    """float64 sets rounded into their strata straight into a float32 buffer (one compiled
    pass), or copied: the points are the reference's either way."""
    name, _, scramble = name.partition(":")
    layout = sb.samplers.get(name, **({"scramble": scramble} if scramble else {}))
    # the optimized sets (battery_scale < 1/10: seconds per set) at smaller n: the rounding
    # into strata and the copy do not depend on how the points were found
    sizes = ((2, 256), (3, 512)) if type(layout).battery_scale >= 0.1 else ((2, 64), (3, 64))
    for dim, n in sizes:
        n = layout.round_n(n, dim)
        for dtype in (torch.float64, torch.float32):
            reference = _chunk(layout, n, dim, 0, 3, dtype)
            got = _chunk(layout, n, dim, 0, 3, dtype, out=torch.full_like(reference, 7.0))
            assert torch.equal(got, reference), (name, dim, n, dtype)


def test_float32_rounding_keeps_each_point_in_its_cells():
    """Points placed within 1e-9 of cell edges k/n (either side): the loop's float32 values
    are round_into_strata's, nudged into the open cube, and a wrong shift is caught."""
    layout, n, dim = sb.samplers.get("lattice"), 1000, 2
    base = layout.whole_base(n, dim)
    edges = torch.tensor([[0.25, 0.5], [0.999, 0.001]], dtype=torch.float64)
    shifts = torch.cat([(edges + side * 1e-9 - base[7]).remainder(1.0)
                        for side in (-1.0, 1.0)])
    strata = layout.strata(n, dim)
    reference = open_unit_interval(round_into_strata(layout.shifted(base, shifts), strata,
                                                     torch.float32))
    out = torch.empty(len(shifts), n, dim, dtype=torch.float32)
    counts = in_place.cell_counts(strata, dim, torch.float32)
    in_place.shifted_into(base, shifts, False, counts, out, "lattice")
    assert torch.equal(out, reference)
    in_place.shifted_into(base, shifts + 2e-9, False, counts, out, "lattice")
    assert not torch.equal(out, reference)


def test_engine_estimates_do_not_depend_on_the_buffers():
    for name in ("sobol", "lattice", "independent"):
        run = lambda: sb.run_trials(lambda x: x.sum(-1), name, dim=3, n=1024, trials=40,
                                    seed=5, dtype=torch.float32).estimates
        with compiled.using(compiled.TORCH):
            reference = run()
        assert torch.equal(run(), reference), name


@pytest.mark.parametrize("bad, words", [
    (torch.empty(2, 64, 3), "shape"), (torch.empty(3, 64, 2, dtype=torch.float32), "dtype"),
    (torch.empty(3, 2, 64).transpose(1, 2), "contiguous")])
def test_a_wrong_buffer_is_refused_by_name(bad, words):
    with pytest.raises(StratbenchValueError, match=f"out must have .*{words}"):
        _chunk(sb.samplers.get("sobol"), 64, 2, 0, 3, torch.float64, out=bad)


def test_over_sets_covers_every_set_once():
    seen = np.zeros(37, dtype=np.int64)

    def run(lo, hi):
        seen[lo:hi] += 1
    in_place.over_sets(run, 37, 2**20)
    assert (seen == 1).all()


def test_round_into_takes_several_counts_per_axis():
    """Cells of 3 and of 4 on one axis (neither refines the other), points 1e-9 either side
    of their edges: the one-pass rounding is round_into_strata's, in the open cube."""
    from stratbench.samplers.strata import Stratification

    strata = [Stratification((0,), (3,), 1), Stratification((0,), (4,), 1),
              Stratification((1,), (5,), 1)]
    edges = torch.tensor([1 / 3, 2 / 3, 0.25, 0.75, 0.2, 0.0, 1.0], dtype=torch.float64)
    x = torch.cat([edges - 1e-9, edges + 1e-9, edges]).clamp(0.0, 1.0)
    points = torch.stack([x, x.flip(0)], dim=-1)[None]
    reference = open_unit_interval(round_into_strata(points, strata, torch.float32))
    out = torch.empty_like(points, dtype=torch.float32)
    in_place.round_into(points, strata, out, "test")
    assert torch.equal(out, reference)


def test_float32_sets_are_formed_from_float32_uniforms():
    """Inside drawing(float32), a float64 block is the float32 draws of the same streams,
    widened exactly; outside, the streams draw float64."""
    from stratbench.samplers.cell_points import drawing, uniform_range
    native = uniform_range(chunk_generators(3, range(2), 0), 50, 3, torch.float32)
    with drawing(torch.float32):
        widened = uniform_range(chunk_generators(3, range(2), 0), 50, 3, torch.float64)
    assert widened.dtype == torch.float64 and torch.equal(widened, native.double())
    plain = uniform_range(chunk_generators(3, range(2), 0), 50, 3, torch.float64)
    assert not torch.equal(plain.float().double(), plain)  # float64 draws: not float32 values


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_a_buffer_takes_the_first_block_of_its_shape_only(dtype):
    from stratbench.samplers.cell_points import drawing, uniform_range
    buffer = torch.full((2, 50, 3), 7.0, dtype=dtype)
    with drawing(dtype, buffer):
        first = uniform_range(chunk_generators(3, range(2), 0), 50, 3, torch.float64)
        second = uniform_range(chunk_generators(3, range(2), 0), 50, 3, torch.float64)
    assert (buffer < 1).all()  # drawn into
    assert second.data_ptr() != buffer.data_ptr() and second.data_ptr() != first.data_ptr()
    assert (first.data_ptr() == buffer.data_ptr()) == (dtype == torch.float64)
    assert torch.equal(first, second) and torch.equal(first, buffer.double())


def test_the_compiled_jitter_rounds_as_torch_addcmul_does():
    """The probe says whether torch.addcmul fuses its multiply-add; the jittered loop rounds
    the same way, so the two paths agree on every coordinate (also on a CPU that does not
    fuse). About 6% of random triples tell the two apart: all 4097 agreeing by chance has
    probability below 1e-100."""
    a, b, c = torch.rand(3, 4097, dtype=torch.float64,
                         generator=torch.Generator().manual_seed(5))
    fused_somewhere = bool((c + a * b != torch.addcmul(c, a, b)).any())
    assert (compiled.addcmul_is_fused() is False) == (not fused_somewhere)


def test_the_fused_multiply_add_rounds_once():
    """a * b + c with a single rounding: (1 + 2^-30)^2 - 1 keeps its 2^-60 term, which a
    rounded product loses."""
    compiled._compile_pending()  # binds the helper to its numba intrinsic
    fma = compiled._fused_multiply_add
    fused = compiled.numba.njit(lambda a, b, c: fma(a, b, c))
    tiny = 2.0**-30
    assert fused(1 + tiny, 1 + tiny, -1.0) == 2 * tiny + tiny * tiny
    assert (1 + tiny) * (1 + tiny) - 1.0 == 2 * tiny


@pytest.mark.parametrize("name, params, dim, n", [
    ("multi_jittered", {}, 2, 1009), ("correlated_multi_jittered", {}, 2, 1000),
    ("correlated_multi_jittered", {"aspect": 2}, 4, 4096)])
def test_sets_that_declare_no_strata_keep_their_float32_arithmetic(name, params, dim, n):
    """Kensler's grid short of n cells: no declared strata, so a float32 set is formed in
    float32 (in the buffer too), not in float64 and rounded."""
    layout = sb.samplers.get(name, **params)
    assert layout.admits(n, dim) and not layout.strata(n, dim)
    for dtype in (torch.float64, torch.float32):
        reference = _chunk(layout, n, dim, 0, 3, dtype)
        buffer = torch.full(reference.shape, 7.0, dtype=dtype)
        got = _chunk(layout, n, dim, 0, 3, dtype, out=buffer)
        assert got.data_ptr() == buffer.data_ptr() and torch.equal(got, reference), dtype


@pytest.mark.parametrize("name", ["jittered", "independent", "latin_hypercube", "padded"])
def test_a_float64_buffer_inside_drawing_float32_gets_the_widened_set(name):
    from stratbench.samplers.cell_points import drawing
    layout = sb.samplers.get(name)
    n = layout.round_n(64, 2)
    with drawing(torch.float32):
        reference = _chunk(layout, n, 2, 0, 2, torch.float64)
        got = _chunk(layout, n, 2, 0, 2, torch.float64, out=torch.full_like(reference, 7.0))
    assert torch.equal(got, reference)
    assert not torch.equal(reference, _chunk(layout, n, 2, 0, 2, torch.float64))  # other draws
