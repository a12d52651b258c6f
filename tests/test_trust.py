"""Regression tests for wrong numbers found from outside: each fails on the code that had the
defect (named in its docstring) and passes on the fix."""

from __future__ import annotations

import pandas as pd
import pytest
import torch
from scipy import stats

import stratbench as sb
from stratbench.core.stats import FALSE_ALARM, Z
from stratbench.core.streams import chunk_generators, seeded_generators, trial_seed


def test_fast_owen_scrambles_the_top_digit():
    """Burley's hash took its seed from words whose bit 0 was always 0, so ``x += seed`` never
    flipped the reversed word's bit 0, the top digit: point 0 lay in [0, 1/2)^d, point 1 in
    [1/2, 1)^d, and E[x y] over sets of n = 2 in 2D was 0.3126 (exact 0.25)."""
    sets = 20_000
    points = sb.samplers.get("sobol", scramble="fast_owen").sample(
        2, 2, trials=sets, generator=torch.Generator().manual_seed(1))
    product = points[..., 0] * points[..., 1]
    # the product of two points per set, each uniform on [0,1]^2: the set mean has
    # variance at most Var(xy) = 7/144 per point pair, so a standard error from the sample
    assert abs(float(product.mean()) - 0.25) <= Z * float(product.mean(1).std()) / sets**0.5
    first_low = (points[:, 0] < 0.5).all(-1).float().mean()
    # P(point 0 in [0, 1/2)^2) = 1/4 for an unbiased scramble (it was 1)
    assert abs(float(first_low) - 0.25) <= Z * (0.25 * 0.75 / sets) ** 0.5


def test_every_digit_of_the_random_words_is_uniform():
    """Every bit of the scrambles' random words is a fair coin (bit 0 was always 0)."""
    from stratbench.samplers.digital import random_words

    words = random_words([torch.Generator().manual_seed(3)], 50_000)[0]
    bits = torch.stack([(words >> k) & 1 for k in range(64)]).double().mean(1)
    assert float((bits - 0.5).abs().max()) <= Z * (0.25 / words.numel()) ** 0.5


def test_streams_use_every_bit_of_their_seed():
    """``manual_seed`` keeps 32 bits of a CPU generator's seed: seeds equal in their low 32
    bits gave the same stream, and 300 000 trials held 14 pairs of identical estimates."""
    low = 12345
    a, b = seeded_generators([low, low + (1 << 32)])
    assert not torch.equal(torch.rand(8, generator=a), torch.rand(8, generator=b))
    assert a.initial_seed() == low and b.initial_seed() == low + (1 << 32)
    # two trial seeds whose low 32 bits agree: their trials' streams differ
    seeds = {}
    for t in range(200_000):
        seeds.setdefault(trial_seed(0, t) & 0xFFFFFFFF, []).append(t)
    pair = next(ts for ts in seeds.values() if len(ts) > 1)
    first, second = chunk_generators(0, pair[:2], 0)
    assert not torch.equal(torch.rand(8, generator=first), torch.rand(8, generator=second))


def test_many_trials_never_share_an_estimate():
    """One run of 300 000 trials of 4 points: a repeated estimate needs two trials to draw the
    same eight uniforms, probability about 300000^2 / 2^(8*52) with independent streams; with
    32-bit seeds it was 14 pairs."""
    res = sb.run_trials(lambda x: x.sum(-1), "independent", dim=2, n=4, trials=300_000, seed=0)
    assert len(torch.unique(res.estimates)) == 300_000


def _chi_square_p_values(images, k):
    """Per point index i (a column of ``images``), the p-value of the chi-square test that
    P(image of i = j) = 1/k for j < k."""
    sets = images.shape[0]
    counts = torch.stack([torch.bincount(column, minlength=k) for column in images.T])
    chi2 = ((counts - sets / k) ** 2 / (sets / k)).sum(1)
    return stats.chi2.sf(chi2.numpy(), k - 1)


@pytest.mark.parametrize("name, params, dim, axis", [
    ("padded", {"block_size": 1}, 2, 1),
    ("correlated_multi_jittered", {}, 1, 0),
    ("correlated_multi_jittered", {}, 3, 2),
])
def test_every_point_lands_in_each_stratum_alike(name, params, dim, axis):
    """Kensler's own rotation (by the pattern mod n) does not make each image uniform: at
    n = 10 over 200 000 patterns its per-index chi-square reaches 82 on 9 degrees of freedom
    (p = 6e-14). With an independent rotation, point i lies in stratum j with probability 1/n
    for every i, j (chi-square per point index, Bonferroni over the indices)."""
    n, sets = 10, 200_000
    points = sb.samplers.get(name, **params).sample(n, dim, trials=sets,
                                                    generator=torch.Generator().manual_seed(5))
    images = (points[..., axis] * n).floor().long()
    assert float(_chi_square_p_values(images, n).min()) > FALSE_ALARM / n


def test_cmj_puts_every_point_in_each_cell_of_a_partial_grid_alike():
    """Where Kensler's grid has more cells than points, point i lies in cell c with
    probability 1 / cells for every i and c (the image of i under a rotated hashed permutation
    of the cells; chi-square per point index)."""
    from stratbench.samplers.correlated_multi_jittered import kensler_grid

    n, sets = 10, 200_000
    m, q = kensler_grid(n, 1.0)
    assert m * q > n
    points = sb.samplers.get("correlated_multi_jittered").sample(
        n, 2, trials=sets, generator=torch.Generator().manual_seed(9))
    cell = (points[..., 1] * q).floor().long() * m + (points[..., 0] * m).floor().long()
    assert float(_chi_square_p_values(cell, m * q).min()) > FALSE_ALARM / n


def test_code_in_the_cache_runs_only_if_it_is_the_generated_source(tmp_path, monkeypatch):
    """A file planted in the cache under a kernel's name used to be executed as it was."""
    import os

    from stratbench.core import cache
    from stratbench.quality import _fast

    monkeypatch.setenv(cache.ENV, str(tmp_path))
    source = _fast.kernel_source("centered", 2)
    name = _fast.kernel_file_name("centered", 2, source)
    planted = tmp_path / "kernels" / name
    planted.parent.mkdir(parents=True)
    marker = tmp_path / "ran"
    planted.write_text(f"open({str(marker)!r}, 'w').close()\n" + source)
    assert not cache.trusted_code(planted, source)
    _fast._generated.cache_clear()
    try:
        if _fast.available():
            _fast._generated("centered", 2)
            assert not marker.exists()  # the planted code never ran
            assert planted.read_text() == source  # replaced by the generated source
            assert cache.trusted_code(planted, source)
        os.chmod(planted, 0o666)  # writable by others: refused even with the right text
        planted.write_text(source)
        assert not cache.trusted_code(planted, source)
        os.chmod(planted, 0o644)
        os.chmod(planted.parent, 0o777)  # a folder others can write, without the sticky bit
        assert not cache.trusted_code(planted, source)
        os.chmod(planted.parent, 0o1777)
        assert cache.trusted_code(planted, source)
    finally:
        _fast._generated.cache_clear()


def test_a_biased_cell_fails_its_verdict_and_the_report_says_so(tmp_path):
    """A layout biased at small n (every set in the lower half of each axis below n = 8) used
    to be fitted and called consistent, its bias visible only as a number in cells.csv."""
    import yaml

    from stratbench.cli import main

    plugin = tmp_path / "biased_layout.py"
    plugin.write_text(
        "import torch\n"
        "from stratbench.samplers import Sampler, register\n\n"
        "@register('lower_half_when_small')\n"
        "class LowerHalf(Sampler):\n"
        "    def _sample(self, n, dim, trials, generator):\n"
        "        u = torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)\n"
        "        return u / 2 if n < 8 else u\n")
    config = tmp_path / "c.yaml"
    config.write_text(yaml.safe_dump({
        "name": "biased", "seed": 1, "trials": 400, "dims": [2], "ns": [2, 4, 16, 64, 256],
        "plugins": [str(plugin)], "integrands": [{"name": "product_exp"}],
        "layouts": ["lower_half_when_small", "independent"]}))
    assert main(["run", str(config), "--out", str(tmp_path / "out")]) == 0
    fits = pd.read_csv(tmp_path / "out" / "fits.csv")
    verdicts = dict(zip(fits["layout_label"], fits["verdict"]))
    assert verdicts["lower_half_when_small"].startswith("biased")
    assert not verdicts["independent"].startswith("biased")
    report = (tmp_path / "out" / "report.md").read_text()
    assert "**Biased cells**" in report and "biased at n = 2, 4" in report


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_discrepancy_columns_describe_the_sets_the_estimates_used(tmp_path, dtype):
    """The quality columns rebuilt each set from the trial's generator, while the engine
    draws keys and chunks from their own streams: for Latin and multi-jittered layouts (and
    float32 cells) the columns described other sets. Each column must be the mean squared
    discrepancy of the engine's own sets, ``sample_range``'s (that these are the sets the
    engine integrates, the battery's stream_consistency checks for every layout)."""
    import yaml

    from stratbench import quality
    from stratbench.cli import main
    from stratbench.experiment.cells import expand_cells
    from stratbench.experiment.config import parse_config, read_yaml

    config = tmp_path / "q.yaml"
    config.write_text(yaml.safe_dump({
        "name": "q", "seed": 7, "trials": 6, "dims": [2], "ns": [64], "dtype": dtype,
        "quality": ["centered"], "integrands": [{"name": "product_exp"}],
        "layouts": ["latin_hypercube", "multi_jittered", "padded"]}))
    assert main(["run", str(config), "--out", str(tmp_path / "out")]) == 0
    cells = pd.read_csv(tmp_path / "out" / "cells.csv")
    experiment = parse_config(read_yaml(config))
    for cell in expand_cells(experiment):
        layout = sb.samplers.get(cell.layout.name, **cell.layout.params)
        sets = layout.sample_range(64, 2, 0, 64, seed=cell.seed(experiment.seed), trials=6,
                                   dtype=getattr(torch, dtype)).double()
        expected = float(quality.squared(quality.discrepancy(sets, "centered"), "centered").mean())
        row = cells[cells["layout_label"] == cell.layout.key].iloc[0]
        assert row["discrepancy_centered"] == pytest.approx(expected, rel=1e-12)
