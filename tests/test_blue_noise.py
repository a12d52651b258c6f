"""Blue-noise layouts and screen-space error: each test checks a property the mathematics
demands (exact identities, to rounding), and the layouts' whole-set properties are left to the
conformance battery (tests/test_samplers.py runs it on every registered layout)."""

from __future__ import annotations

import math

import pytest
import torch

import stratbench as sb
from stratbench.analysis.screen_error import (error_spectrum, low_frequency_error, periodogram,
                                              white_share)
from stratbench.core.errors import StratbenchTypeError, StratbenchValueError
from stratbench.samplers import gaussian_blue_noise as gbn
from stratbench.samplers import sliced_ot
from stratbench.samplers.zsobol import DIGIT_PERMUTATIONS, permuted_index


def _directions(count: int, dim: int, seed: int) -> torch.Tensor:
    theta = torch.randn(count, dim, generator=torch.Generator().manual_seed(seed),
                        dtype=torch.float64)
    return theta / theta.norm(dim=-1, keepdim=True)


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_projected_quantiles_invert_the_closed_form_cdf(dim):
    # F(Q(p)) = p for the CDF of sum_j theta_j U_j, from the subset formula
    theta = _directions(16, dim, dim)
    n = 9
    q = sliced_ot.projected_quantiles(theta, n)
    a = theta.abs().clamp(min=sliced_ot.SMALLEST_COMPONENT)
    rows, signs = sliced_ot._subsets(dim)
    corners = a @ rows.T
    scale = math.factorial(dim) * a.prod(-1)
    value, _ = sliced_ot._sum_cdf(q - theta.clamp(max=0).sum(-1, keepdim=True), corners, signs,
                                  scale, dim)
    p = (torch.arange(n, dtype=torch.float64) + 0.5) / n
    assert torch.allclose(value, p.expand_as(value), atol=1e-9)


def test_projected_quantiles_in_1d_are_the_uniform_quantiles_of_the_segment():
    theta = torch.tensor([[1.0], [-1.0]], dtype=torch.float64)
    q = sliced_ot.projected_quantiles(theta, 4)
    p = torch.tensor([0.125, 0.375, 0.625, 0.875], dtype=torch.float64)
    assert torch.equal(q[0], p) and torch.equal(q[1], p - 1)


def test_sliced_transport_lowers_the_sliced_energy_of_every_set():
    layout = sb.samplers.get("sliced_ot", iterations=32, slices=16)
    gens = [torch.Generator().manual_seed(s) for s in range(4)]
    _, energy = layout.optimize(128, 2, gens)
    # a uniform start is ~1/(6n) per slice; transport reaches a fraction of it
    assert bool((energy[:, -1] < energy[:, 0] / 4).all()), energy[:, [0, -1]]


def test_sliced_ot_is_the_shifted_transported_set():
    # the sample is exactly the optimized set shifted by the last uniform of each stream
    layout = sb.samplers.get("sliced_ot", iterations=8, slices=4)
    points = layout.sample(32, 2, trials=1, generator=torch.Generator().manual_seed(3))
    moved, _ = layout.optimize(32, 2, [torch.Generator().manual_seed(3)])
    _, _, shift = layout._draw(32, 2, [torch.Generator().manual_seed(3)])
    expected = moved + shift
    assert torch.allclose(points, expected - expected.floor(), atol=1e-15)


@pytest.mark.parametrize("n, dim", [(12, 2), (200, 2), (40, 3)])
def test_gaussian_force_is_the_energy_gradient(n, dim):
    # force_i = sum_j (x_i - x_j) G_ij and E = sum_{i != j} G_ij / n^2, G = exp(-|d|^2 / 2s^2):
    # dE/dx_i = -2 force_i / (n^2 s^2); checked by central differences (images when n is small)
    x = torch.rand(1, n, dim, generator=torch.Generator().manual_seed(n), dtype=torch.float64)
    sigma = 1.0
    s = sigma * n ** (-1.0 / dim)
    _, force = gbn.energy_and_force(x, sigma, rows=7)
    h = 1e-6
    for i, axis in ((0, 0), (n // 2, dim - 1)):
        up, down = x.clone(), x.clone()
        up[0, i, axis] += h
        down[0, i, axis] -= h
        slope = (gbn.energy_and_force(up, sigma)[0] - gbn.energy_and_force(down, sigma)[0]) / (2 * h)
        expected = -2 * force[0, i, axis] / (n * n * s * s)
        assert float(abs(slope - expected)) <= 1e-6 * float(abs(expected)) + 1e-9


def test_gaussian_descent_commutes_with_torus_translations():
    # the reason no shift is needed for unbiasedness: the law of a set is translation invariant
    x = torch.rand(2, 64, 2, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    c = torch.tensor([0.3125, 0.71875], dtype=torch.float64)
    a, _ = gbn.descend(x, 5, 1.0, 0.25)
    b, _ = gbn.descend((x + c) % 1.0, 5, 1.0, 0.25)
    gap = (b - (a + c)) - (b - (a + c)).round()
    assert float(gap.abs().max()) < 1e-12


def test_gaussian_images_follow_the_kernel_width():
    assert gbn.images(4096, 2, 1.0) == 0 and gbn.images(16, 2, 1.0) == 2
    assert gbn.images(16, 8, 1.0) == 6 and gbn.images(16, 8, 2.0) == gbn.MAX_IMAGES


def test_zsobol_digit_permutation_keeps_aligned_blocks():
    # each aligned block of 2^(2k - odd) Morton indices (whole base-4 digits below, and the
    # single binary digit of an odd index length) maps onto an aligned block of as many
    morton = torch.arange(4**5, dtype=torch.int64)[None]
    for bits in (30, 29):
        index = permuted_index(morton, torch.tensor([12345]), bits)
        assert torch.unique(index).numel() == morton.numel()
        for k in (1, 2, 3):
            shift = 2 * k - bits % 2
            blocks = index.reshape(-1, 2**shift) >> shift
            assert bool((blocks == blocks[:, :1]).all())
    assert DIGIT_PERMUTATIONS.shape == (24, 4)


def _is_net(points: torch.Tensor) -> bool:
    n = points.shape[0]
    m = n.bit_length() - 1
    for a in range(m + 1):
        cells = (points[:, 0] * 2**a).long() * 2 ** (m - a) + (points[:, 1] * 2 ** (m - a)).long()
        if torch.unique(cells).numel() != n:
            return False
    return True


def test_zsobol_pixels_tile_one_net_and_per_pixel_sobol_does_not():
    # 2 x 2 aligned pixels of 4 samples are 16 consecutive Morton indices: a (0, 4, 2)-net
    zsobol = sb.samplers.get("zsobol", image=(8, 8))
    sets = zsobol.sample_range(4, 2, 0, 4, seed=5, trials=64)
    morton = zsobol._pixels_of(range(64))
    quad = torch.argsort(morton)[:4]
    assert _is_net(sets[quad].reshape(-1, 2))
    assert _is_net(sets.reshape(-1, 2))  # the whole image: a (0, 8, 2)-net
    independent = sb.samplers.get("sobol", scramble="fast_owen").sample_range(4, 2, 0, 4, seed=5,
                                                                              trials=64)
    assert not _is_net(independent.reshape(-1, 2))


def test_zsobol_image_mean_is_stratified_across_pixels():
    # the estimates of x_0 over the 8 x 8 image average a net's points: within 1/(2 * 256)
    res = sb.run_trials(lambda x: x[..., 0], "zsobol", dim=2, n=4, trials=64, seed=0,
                        image=(8, 8))
    assert abs(float(res.estimates.mean()) - 0.5) <= 0.5 / 256
    assert res.image == (8, 8)


def test_zsobol_without_an_image_gives_independent_pixels():
    layout = sb.samplers.get("zsobol")
    assert layout.for_image((4, 4)).image == (4, 4) and layout.image is None
    assert "trial_independence" not in layout.exemptions


def test_image_disk_pixels_add_up_to_the_scene():
    f = sb.integrands.get("image_disk", dim=2, center=[0.4, 0.55], radius=0.3)
    exact = f.pixel_exact((12, 8))
    assert exact.shape == (8, 12)
    assert abs(float(exact.mean()) - f.exact) < 1e-12


def test_error_image_lays_trials_out_row_by_row_against_pixel_exact_values():
    f = sb.integrands.get("image_disk", dim=2, radius=0.3)
    res = sb.run_trials(f, "independent", dim=2, n=8, trials=12, seed=0, image=(4, 3))
    error = res.error_image()
    assert torch.equal(error, res.estimates.reshape(3, 4) - f.pixel_exact((4, 3)))


def test_image_arguments_are_checked():
    with pytest.raises(StratbenchValueError, match="image 4 x 4 has 16 pixels"):
        sb.run_trials(lambda x: x[..., 0], "independent", dim=2, n=4, trials=17, image=(4, 4))
    with pytest.raises(StratbenchTypeError, match="image must be"):
        sb.run_trials(lambda x: x[..., 0], "independent", dim=2, n=4, trials=4, image=(4,))
    res = sb.run_trials(lambda x: x[..., 0], "independent", dim=2, n=4, trials=4)
    with pytest.raises(StratbenchValueError, match="no image"):
        res.error_image()


def test_config_image_must_hold_the_trials():
    from stratbench.experiment.config import ConfigError, parse_config

    config = {"name": "x", "trials": 10, "image": [4, 4], "dims": [2], "ns": [4],
              "integrands": [{"name": "pixel_disk"}], "layouts": [{"name": "zsobol"}]}
    with pytest.raises(ConfigError, match="image"):
        parse_config(config)
    assert parse_config({**config, "trials": 16}).image == (4, 4)


def test_low_frequency_share_of_pure_tones():
    y, x = torch.meshgrid(torch.arange(16.0, dtype=torch.float64),
                          torch.arange(16.0, dtype=torch.float64), indexing="ij")
    assert low_frequency_error(torch.ones(16, 16, dtype=torch.float64)) == pytest.approx(1.0)
    checker = (-1.0) ** (x + y)  # all energy at the Nyquist corner
    assert low_frequency_error(checker) == pytest.approx(0.0, abs=1e-20)
    tone = torch.cos(2 * math.pi * 3 * x / 16)  # 3 cycles per image
    spectrum = error_spectrum(tone)
    assert int(spectrum.power.argmax()) + 1 == 3
    assert float(periodogram(tone).sum()) == pytest.approx(float(tone.square().sum()))
    assert white_share(16, 16) == pytest.approx(math.pi * 0.25**2 / 4, abs=0.02)
