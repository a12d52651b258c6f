"""Layouts from files: the round trip through ``stratbench points``, the conformance
properties on file-backed sets, and the errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy import stats

import stratbench as sb
from stratbench.cli import main
from stratbench.core.errors import InadmissibleSampleCount, StratbenchError, StratbenchValueError
from stratbench.core.stats import FALSE_ALARM
from stratbench.samplers.from_file import FromFile
from stratbench.samplers.point_files import read_points, write_points
from stratbench.testing import CHECKS, check_sampler

ROUND_TRIP = [name for name in ("pmj02", "sobol", "jittered") if name in sb.samplers.names()]


def gen(seed=0):
    return torch.Generator().manual_seed(seed)


def product_cos(x):
    return torch.cos(3 * x).prod(-1)


@pytest.mark.parametrize("suffix", [".dat", ".csv", ".npy"])
@pytest.mark.parametrize("name", ROUND_TRIP)
def test_round_trip_through_points_gives_the_layouts_own_estimates(tmp_path, name, suffix):
    """``stratbench points --seed S --trials T`` writes trial t's set; from_file over the
    folder gives run_trials(seed=S) the same estimates, bit for bit."""
    n, dim, trials, seed = 64, 2, 12, 17
    out = tmp_path / name / f"set{suffix}"
    assert main(["points", name, "--n", str(n), "--dim", str(dim), "--seed", str(seed),
                 "--trials", str(trials), "--out", str(out)]) == 0
    layout = sb.samplers.get("from_file", path=str(out.parent))
    assert (layout.n, layout.dim, layout.files) == (n, dim, trials)
    own = sb.run_trials(product_cos, name, dim=dim, n=n, trials=trials, seed=seed)
    read = sb.run_trials(product_cos, layout, dim=dim, n=n, trials=trials, seed=seed)
    assert torch.equal(own.estimates, read.estimates)


def test_points_writes_the_engines_sets_when_a_set_spans_several_chunks(tmp_path):
    """At n = 2^18 jittered builds each set in 2 chunks, each from its own stream: the files
    hold exactly the sets of trials 0..2 (built chunk by chunk), not one stream per set."""
    n, dim, trials, seed = 2**18, 2, 3, 5
    layout = sb.samplers.get("jittered")
    assert layout.chunk_count(n, dim) == 2
    out = tmp_path / "big" / "set.npy"
    assert main(["points", "jittered", "--n", str(n), "--seed", str(seed), "--trials",
                 str(trials), "--out", str(out)]) == 0
    engine = layout.sample_range(n, dim, 0, n, seed=seed, trials=trials).numpy()
    for t in range(trials):
        assert np.array_equal(np.load(out.parent / f"set_{t:04d}.npy"), engine[t])
    assert torch.equal(layout.sample_range(n, dim, 0, n, seed=seed, first_trial=2)[0],
                       torch.from_numpy(engine[2]))


@pytest.mark.parametrize("suffix", [".dat", ".csv", ".npy"])
def test_files_round_trip_bit_for_bit(tmp_path, suffix):
    points = sb.samplers.get("independent").sample(50, 3, generator=gen(1))[0].numpy()
    path = write_points(tmp_path / f"p{suffix}", points)
    assert np.array_equal(read_points(path), points)


def test_reads_utk_style_dat_with_comments(tmp_path):
    path = tmp_path / "utk.dat"
    path.write_text("# 3 points\n0.25 0.5\n\n0.75 0.125  # last\n0.5 0.875\n")
    assert read_points(path).tolist() == [[0.25, 0.5], [0.75, 0.125], [0.5, 0.875]]


@pytest.fixture
def one_file(tmp_path):
    points = sb.samplers.get("jittered").sample(64, 2, generator=gen(2))[0].numpy()
    return write_points(tmp_path / "one.dat", points)


@pytest.fixture
def folder(tmp_path):
    sets = sb.samplers.get("sobol").sample(32, 3, trials=8, generator=gen(3)).numpy()
    for t, points in enumerate(sets):
        write_points(tmp_path / "sets" / f"{t:02d}.npy", points)
    return tmp_path / "sets"


def layouts(one_file, folder):
    return [FromFile(str(one_file), randomize="shift"),
            FromFile(str(one_file), randomize="digital_shift"),
            FromFile(str(folder)), FromFile(str(folder), randomize="digital_shift")]


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_conformance_shape_dtype_open_cube_and_determinism(one_file, folder, dtype):
    for layout in layouts(one_file, folder):
        n, dim = layout.n, layout.dim
        points = layout.sample(n, dim, trials=5, generator=gen(11), dtype=dtype)
        assert points.shape == (5, n, dim) and points.dtype == dtype
        assert bool((points > 0).all()) and bool((points < 1).all())
        assert torch.equal(points, layout.sample(n, dim, trials=5, generator=gen(11), dtype=dtype))
        before = torch.get_rng_state()
        layout.sample(n, dim, trials=3, generator=gen(3))
        assert torch.equal(before, torch.get_rng_state())
        streams = layout.sample_streams(n, dim, [gen(5), gen(6)])
        for k, seed in enumerate((5, 6)):
            assert torch.equal(streams[k], layout.sample(n, dim, generator=gen(seed))[0])


def test_conformance_randomized_sets_differ_and_are_uniform(one_file):
    """Every point of a shifted set is uniform: one random point per trial passes a KS test
    in each coordinate (false alarm FALSE_ALARM / dim each)."""
    for randomize in ("shift", "digital_shift"):
        layout = FromFile(str(one_file), randomize=randomize)
        trials = 3000
        points = layout.sample(64, 2, trials=trials, generator=gen(21))
        assert not torch.equal(points[0], points[1])
        chosen = points[torch.arange(trials), torch.randint(0, 64, (trials,), generator=gen(22))]
        for d in range(2):
            assert stats.kstest(chosen[:, d].numpy(), "uniform").pvalue > FALSE_ALARM / 2


def test_digital_shift_keeps_the_elementary_intervals(folder):
    """A digital shift permutes dyadic intervals, so a (0, m, 2)-net stays one (Sobol')."""
    layout = FromFile(str(folder), randomize="digital_shift")
    points = layout.sample(32, 3, trials=4, generator=gen(4))
    for strat in sb.samplers.get("sobol").strata(32, 3):
        index = torch.zeros(points.shape[:-1], dtype=torch.int64)
        for axis, cells in zip(strat.dims, strat.counts):
            index = index * cells + (points[..., axis] * cells).floor().long()
        counts = torch.stack([torch.bincount(row, minlength=32) for row in index])
        assert bool((counts == 1).all())


def test_admits_only_its_files_n_and_names_it(one_file):
    layout = FromFile(str(one_file), randomize="shift")
    assert layout.admits(64, 2) and not layout.admits(63, 2) and not layout.admits(64, 3)
    assert layout.admits(64, 1)  # the first coordinate: a projection
    with pytest.raises(InadmissibleSampleCount, match=r"n = 64 and dim <= 2.*nearest: 64"):
        layout.sample(100, 2, generator=gen())
    with pytest.raises(StratbenchValueError, match="dim <= 2"):
        layout.sample(64, 3, generator=gen())
    assert layout.round_n(100, 2) == 64


def test_passes_check_sampler_with_its_declared_exemptions(one_file, folder):
    """The public conformance suite on file-backed layouts: every property but the declared
    stratification (files promise none); a folder read as is is also exempt (with reasons)
    from uniformity and determinism."""
    for layout in layouts(one_file, folder):
        report = check_sampler(layout)
        assert set(report.passed) | set(report.exempt) == set(CHECKS)
        expected = {"declared_stratification", "theory"} | (
            set() if layout.randomize != "none" else {"marginal_uniformity", "determinism",
                                                       "unbiased_boxes", "trial_independence"})
        assert set(report.exempt) == expected


def test_folder_trials_beyond_its_files_are_an_error(folder):
    with pytest.raises(StratbenchValueError, match="holds 8 sets, one per trial; trial 8"):
        sb.run_trials(product_cos, FromFile(str(folder)), dim=3, n=32, trials=9, seed=0)
    randomized = FromFile(str(folder), randomize="shift")
    assert sb.run_trials(product_cos, randomized, dim=3, n=32, trials=9, seed=0).estimates.shape == (9,)


def test_clear_errors(tmp_path, one_file):
    with pytest.raises(StratbenchValueError, match="needs randomize: shift or digital_shift"):
        FromFile(str(one_file))
    with pytest.raises(StratbenchValueError, match="no such file or folder"):
        FromFile(str(tmp_path / "missing.dat"), randomize="shift")
    with pytest.raises(StratbenchValueError, match="did you mean 'shift'"):
        FromFile(str(one_file), randomize="shfit")
    with pytest.raises(StratbenchError, match="needs parameter 'path'"):
        sb.samplers.get("from_file")
    mixed = tmp_path / "mixed"
    write_points(mixed / "a.dat", np.full((4, 2), 0.5))
    write_points(mixed / "b.dat", np.full((5, 2), 0.5))
    with pytest.raises(StratbenchValueError, match="same n and dim; a.dat has 4 points in dim 2, "
                                                   "b.dat 5 in dim 2"):
        FromFile(str(mixed))
    edge = tmp_path / "edge.csv"
    edge.write_text("x0,x1\n0.5,0.5\n0.0,0.25\n")
    with pytest.raises(StratbenchValueError, match=r"point 1 = \[0.0, 0.25\] lies outside the open"):
        FromFile(str(edge), randomize="shift")
    ragged = tmp_path / "ragged.dat"
    ragged.write_text("0.1 0.2\n0.3\n")
    with pytest.raises(StratbenchValueError, match="line 2 has 1 coordinates"):
        FromFile(str(ragged), randomize="shift")
    with pytest.raises(StratbenchValueError, match="holds no point files"):
        (tmp_path / "empty").mkdir()
        FromFile(str(tmp_path / "empty"))


def test_points_command_usage_errors_and_picture(tmp_path, capsys):
    assert main(["points", "jittered", "--n", "10", "--out", str(tmp_path / "x.dat")]) == 2
    assert "nearest: 9, 16" in capsys.readouterr().err
    assert main(["points", "jittered", "--out", str(tmp_path / "x.txt")]) == 2
    assert main(["points", "jittered", "--param", "per_stratum", "--out",
                 str(tmp_path / "x.dat")]) == 2
    assert main(["points", "jittered", "--param", "strata=[4, 4]", "--n", "16", "--out",
                 str(tmp_path / "grid.dat")]) == 0
    assert read_points(tmp_path / "grid.dat").shape == (16, 2)
    assert main(["points", "sobol", "--n", "256", "--out", str(tmp_path / "s.png")]) == 0
    assert (tmp_path / "s.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
