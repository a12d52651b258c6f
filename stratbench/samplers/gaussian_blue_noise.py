"""Gaussian blue noise (Ahmed, Ren and Wonka 2022): gradient descent on the energy
``sum_{i != j} G(x_i - x_j)`` of a Gaussian kernel on the torus, from uniform points.

Following the authors' toroidal optimizer (``gbn-toroidal``): the kernel's width is
``s = sigma * n^(-1/d)`` (sigma = 1 by default), each step moves every point at once by
``step * n^(2/d) / n`` (divided by sigma^2 when sigma > 1) times the repulsion
``sum_j (x_i - x_j) G(x_i - x_j)``, and the periodic images of the separable kernel are
summed per axis: the nearest image only, or 2K + 1 images where ``K = floor(8.5 s)`` (8.5
standard deviations take a float64 Gaussian below its last digit) is at least 1.
"""

from __future__ import annotations


import torch

from ..core.params import count, positive_int, real, torch_device
from .base import Sampler
from .cell_points import uniform_streams

#: standard deviations after which a float64 Gaussian falls below its last digit
GAUSSIAN_REACH = 8.5
#: most periodic images per side (the authors' limit)
MAX_IMAGES = 9
#: float64 bytes of one chunk of pair differences (with their images)
CHUNK_BYTES = 2**25


def images(n: int, dim: int, sigma: float) -> int:
    """K: the periodic images per side of the kernel on the unit torus.

    Parameters
    ----------
    n : int
        Points per set.
    dim : int
        Dimension.
    sigma : float
        The kernel's width in units of ``n^(-1/d)``.

    Returns
    -------
    int
        ``min(floor(8.5 sigma n^(-1/d)), 9)``; 0 means the nearest image only.
    """
    return min(int(GAUSSIAN_REACH * sigma * n ** (-1.0 / dim)), MAX_IMAGES)


def _axis_terms(delta: torch.Tensor, inverse: float, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Per axis, the kernel summed over images and its repulsion: ``(sum_m g(delta + m),
    sum_m (delta + m) g(delta + m))`` for ``m = -k .. k``, g = exp(-inverse * t^2)."""
    if k == 0:
        g = delta.square().mul_(-inverse).exp_()
        return g, delta * g
    offsets = torch.arange(-k, k + 1, dtype=delta.dtype, device=delta.device)
    shifted = delta.unsqueeze(-1) + offsets
    g = torch.exp(-inverse * shifted.square())
    return g.sum(-1), (shifted * g).sum(-1)


def energy_and_force(points: torch.Tensor, sigma: float, rows: int | None = None
                     ) -> tuple[torch.Tensor, torch.Tensor]:
    """The Gaussian energy of each set on the torus and every point's repulsion.

    Pairs are taken in chunks of ``rows`` points against all n, so memory is
    O(sets * rows * n * dim), the work O(sets * n^2 * dim).

    Parameters
    ----------
    points : torch.Tensor
        float64 ``(sets, n, dim)`` in [0, 1).
    sigma : float
        The kernel's width in units of ``n^(-1/d)``.
    rows : int, optional
        Points per chunk; default: as many as :data:`CHUNK_BYTES` holds.

    Returns
    -------
    tuple of (torch.Tensor, torch.Tensor)
        ``(sets,)``: ``sum_{i != j} prod_axes G(x_i - x_j) / n^2`` (mean pair energy), and
        ``(sets, n, dim)``: ``sum_{j != i}`` of the kernel's repulsion on point i (a self pair
        adds nothing: its images are symmetric).
    """
    sets, n, dim = points.shape
    k = images(n, dim, sigma)
    width = sigma * n ** (-1.0 / dim)
    inverse = 1.0 / (2 * width * width)
    if rows is None:
        rows = max(1, CHUNK_BYTES // (8 * sets * n * dim * (2 * k + 1) * 3))
    force = torch.empty_like(points)
    energy = torch.zeros(sets, dtype=torch.float64, device=points.device)
    for first in range(0, n, rows):
        part = points[:, first:first + rows]
        delta = part.unsqueeze(2) - points.unsqueeze(1)  # (sets, rows, n, dim)
        delta -= torch.round(delta)
        g, push = _axis_terms(delta, inverse, k)
        if dim == 1:
            force[:, first:first + rows] = push.sum(2)
            kernel = g[..., 0]
        elif dim == 2:
            force[:, first:first + rows] = (push * g.flip(-1)).sum(2)
            kernel = g[..., 0] * g[..., 1]
        else:
            # product of the other axes' kernels: prod_l g_l / g_a, without dividing by ~0
            ones = torch.ones_like(g[..., :1])
            lead = torch.cumprod(torch.cat([ones, g[..., :-1]], -1), -1)
            trail = torch.cumprod(torch.cat([ones, g.flip(-1)[..., :-1]], -1), -1).flip(-1)
            force[:, first:first + rows] = (push * lead * trail).sum(2)
            kernel = g.prod(-1)
        energy += kernel.sum((1, 2))
    self_energy = _axis_terms(torch.zeros((), dtype=torch.float64, device=points.device),
                              inverse, k)[0] ** dim
    return (energy - n * self_energy) / (n * n), force


def descend(points: torch.Tensor, iterations: int, sigma: float, step: float,
            rows: int | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Gradient descent on the Gaussian energy on the torus, all points at once.

    Parameters
    ----------
    points : torch.Tensor
        float64 ``(sets, n, dim)`` in [0, 1): the starting sets.
    iterations : int
        Steps.
    sigma : float
        The kernel's width in units of ``n^(-1/d)``.
    step : float
        The authors' time step (``scale``, 0.25 in their code) before its scaling by
        ``n^(2/d) / n`` (and ``1 / sigma^2`` for sigma > 1).
    rows : int, optional
        Points per chunk of pairs (:func:`energy_and_force`).

    Returns
    -------
    tuple of (torch.Tensor, torch.Tensor)
        The sets after the steps, wrapped into [0, 1), and their energy before each step
        ``(sets, iterations)``.
    """
    sets, n, dim = points.shape
    scale = step * n ** (2.0 / dim) / n
    if sigma > 1:
        scale /= sigma * sigma
    energies = torch.empty(sets, iterations, dtype=torch.float64, device=points.device)
    for it in range(iterations):
        energy, force = energy_and_force(points, sigma, rows)
        energies[:, it] = energy
        points = points + scale * force
        points = points - points.floor()
    return points, energies


class GaussianBlueNoise(Sampler):
    """Gaussian blue noise sets [1]_: n uniform points on the torus, then ``iterations``
    gradient steps on the energy of a Gaussian kernel between all pairs (periodic images).

    Parameters
    ----------
    iterations : int, default 64
        Gradient steps.
    sigma : float, default 1.0
        The kernel's standard deviation in units of the mean spacing ``n^(-1/d)`` (the
        authors' default).
    step : float, default 0.25
        The authors' time step, scaled by ``n^(2/d) / n`` (see :func:`descend`).
    device : str, default "cpu"
        Where the descent runs (any torch device; the sets are returned on the CPU).

    Raises
    ------
    StratbenchValueError
        For a count below 1 or a sigma or step that is not positive.

    Notes
    -----
    Unbiasedness needs no shift: the start is uniform on the torus and every step commutes
    with translations modulo 1 (the energy depends on differences only), so the law of a set is
    invariant under translation and every point is uniform; E[share of a set in a box] is the
    box's volume exactly.

    The pair sums cost O(n^2) per step; pairs are taken in chunks so memory stays
    O(n * chunk). No convergence rate is proven for optimized sets: the layout declares none.

    References
    ----------
    .. [1] A. G. M. Ahmed, J. Ren and P. Wonka, "Gaussian blue noise", ACM Transactions on
       Graphics 41(6), 2022.
    """

    max_dim = 8
    #: O(n^2) per step: the battery draws 2% of its sets (its minimums: 50 per box case, 300
    #: for marginal uniformity)
    battery_scale = 0.02
    exemptions = {
        "declared_stratification": "an optimized set promises no partition, only a low "
                                   "Gaussian energy on the torus",
        "theory": "no convergence rate is proven for Gaussian blue noise sets",
    }
    rate_source = "none: no rate is proven for optimized (Gaussian blue noise) sets"

    def __init__(self, iterations: int = 64, sigma: float = 1.0, step: float = 0.25,
                 device: str = "cpu"):
        self.iterations = positive_int(iterations, "iterations", "gaussian_blue_noise")
        self.sigma = real(sigma, "sigma", "gaussian_blue_noise", low=0.0, low_open=True)
        self.step = real(step, "step", "gaussian_blue_noise", low=0.0, low_open=True)
        self.device = torch_device(device, "device", self.name)

    def expected_slope(self, smoothness, dim, additive=False):
        return None

    def optimize(self, n: int, dim: int, generators: list[torch.Generator]
                 ) -> tuple[torch.Tensor, torch.Tensor]:
        """The sets and their energy before every step.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube, at most 8.
        generators : list of torch.Generator
            One CPU stream per set.

        Returns
        -------
        tuple of (torch.Tensor, torch.Tensor)
            float64 ``(sets, n, dim)`` in [0, 1) and ``(sets, iterations)``.
        """
        n, dim = count(n, "n"), count(dim, "dim")
        start = uniform_streams(generators, n, dim).to(self.device)
        points, energy = descend(start, self.iterations, self.sigma, self.step)
        return points.cpu(), energy.cpu()

    def _sample_streams(self, n, dim, generators):
        group = max(1, CHUNK_BYTES // (8 * n * dim * 4))
        out = torch.empty(len(generators), n, dim, dtype=torch.float64)
        for first in range(0, len(generators), group):
            out[first:first + group] = self.optimize(n, dim, generators[first:first + group])[0]
        return out
