"""Sliced optimal transport sampling (Paulin et al. 2020): points moved, one batch of random
directions at a time, towards the quantiles of the uniform cube's projection on each direction.

The target is the uniform cube itself (not the ball the authors' code optimizes and then maps
to the cube): on a direction theta the projection ``theta . x`` of a uniform point is
``sum_j |theta_j| U_j + sum_j min(theta_j, 0)``, a sum of scaled uniforms whose CDF is known in
closed form (:func:`projected_quantiles`). Point i of a sorted projection is sent to the
``(i + 1/2) / n`` quantile, as in the authors' code; each point moves by the mean over the
batch of its 1D displacements along their directions.
"""

from __future__ import annotations

import itertools
import math

import torch

from ..core.params import count, positive_int, torch_device
from .base import Sampler

#: the smallest |theta_j| used in the CDF of a projection in d >= 3 (the closed form divides by
#: prod |theta_j|); a smaller component is read as this one, which moves a quantile by at most
#: half of it
SMALLEST_COMPONENT = 1e-3
#: the table of a projection's CDF in d >= 3: points per direction; Newton steps refine its
#: linear inverse where a step costs at most 2^NEWTON_MAX_DIM subsets per quantile
TABLE_POINTS = 65
NEWTON_STEPS = 2
NEWTON_MAX_DIM = 4
#: float64 bytes of one group of sets' random directions (sets are optimized in groups)
GROUP_BYTES = 2**25


def _subsets(dim: int) -> tuple[torch.Tensor, torch.Tensor]:
    """The 0/1 matrix of all subsets of the axes, ``(2^d, d)``, and their signs (-1)^|S|."""
    rows = torch.tensor(list(itertools.product((0.0, 1.0), repeat=dim)), dtype=torch.float64)
    return rows, (-1.0) ** rows.sum(-1)


def _sum_cdf(s, corners, signs, scale, dim):
    """CDF and density of a sum of scaled uniforms at ``s`` (..., m), from its subset corners
    (..., 2^d) (``Sigma_{j in S} a_j``) and ``scale = d! prod a_j``: one pass over the
    subsets."""
    gap = (s.unsqueeze(-1) - corners.unsqueeze(-2)).clamp_(min=0)
    low = gap.clone()
    for _ in range(dim - 2):  # an integer power by products (faster than pow)
        low.mul_(gap)
    density = (low * signs).sum(-1) * (dim / scale.unsqueeze(-1))
    value = (low.mul_(gap).mul_(signs)).sum(-1) / scale.unsqueeze(-1)
    return value, density


def projected_quantiles(theta: torch.Tensor, n: int) -> torch.Tensor:
    """The ``(i + 1/2) / n`` quantiles of the uniform cube's projection on each direction.

    Parameters
    ----------
    theta : torch.Tensor
        float64 ``(..., dim)``: unit directions.
    n : int
        Quantiles per direction.

    Returns
    -------
    torch.Tensor
        float64 ``(..., n)``, increasing: the quantiles of ``theta . U``, U uniform on the
        cube. In 1D and 2D they are exact (a uniform and a trapezoid); in d >= 3 the closed-form
        CDF of a sum of scaled uniforms, ``F(s) = sum_S (-1)^|S| (s - a_S)_+^d / (d! prod a)``,
        is tabulated at 65 points and inverted linearly, then refined by two Newton steps in
        d = 3, 4 (to rounding); in d >= 5 the linear inverse is kept (its error is below
        2e-3 of the projection's range), each ``|theta_j|`` read as at least
        :data:`SMALLEST_COMPONENT`.
    """
    dim = theta.shape[-1]
    p = (torch.arange(n, dtype=torch.float64, device=theta.device) + 0.5) / n
    a = theta.abs()
    offset = theta.clamp(max=0).sum(-1, keepdim=True)
    if dim == 1:
        return a * p + offset
    if dim == 2:
        low, high = torch.aminmax(a, dim=-1)
        low, high = low.unsqueeze(-1), high.unsqueeze(-1)
        corner = low / (2 * high)  # F at s = low
        rising = torch.sqrt(2 * low * high * p)
        flat = p * high + low / 2
        falling = low + high - torch.sqrt(2 * low * high * (1 - p))
        q = torch.where(p <= corner, rising, torch.where(p >= 1 - corner, falling, flat))
        return q + offset
    a = a.clamp(min=SMALLEST_COMPONENT)
    rows, signs = _subsets(dim)
    rows, signs = rows.to(theta.device), signs.to(theta.device)
    corners = a @ rows.T  # (..., 2^d)
    scale = math.factorial(dim) * a.prod(-1)
    top = a.sum(-1, keepdim=True)
    grid = top * torch.linspace(0, 1, TABLE_POINTS, dtype=torch.float64, device=theta.device)
    table = _sum_cdf(grid, corners, signs, scale, dim)[0].clamp_(0, 1)
    table = torch.cummax(table, -1).values.contiguous()
    levels = p.expand(*table.shape[:-1], n).contiguous()
    right = torch.searchsorted(table, levels).clamp_(1, TABLE_POINTS - 1)
    left = right - 1
    f_left, f_right = table.gather(-1, left), table.gather(-1, right)
    s_left, s_right = grid.gather(-1, left), grid.gather(-1, right)
    share = ((levels - f_left) / (f_right - f_left).clamp(min=1e-300)).clamp_(0, 1)
    s = s_left + share * (s_right - s_left)
    for _ in range(NEWTON_STEPS if dim <= NEWTON_MAX_DIM else 0):
        value, slope = _sum_cdf(s, corners, signs, scale, dim)
        step = (value - levels) / slope.clamp(min=1e-12)
        s = torch.minimum(torch.maximum(s - step, s_left), s_right)
    return s + offset


def transport(points: torch.Tensor, directions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Run sliced optimal transport iterations on a batch of sets.

    Parameters
    ----------
    points : torch.Tensor
        float64 ``(sets, n, dim)``: the starting sets (modified in place and returned).
    directions : torch.Tensor
        float64 ``(sets, iterations, slices, dim)``: each iteration's directions (any
        non-zero vectors; they are normalized).

    Returns
    -------
    tuple of (torch.Tensor, torch.Tensor)
        The moved sets ``(sets, n, dim)``, clamped to the closed cube after each iteration, and
        the sliced energy before each iteration ``(sets, iterations)``: the mean over the
        iteration's slices of ``(1/n) sum_i (sorted projection_i - quantile_i)^2``, a
        Monte Carlo estimate of the squared sliced Wasserstein distance to the uniform cube.
    """
    sets, n, _ = points.shape
    iterations = directions.shape[1]
    energy = torch.empty(sets, iterations, dtype=torch.float64, device=points.device)
    theta_all = directions / directions.norm(dim=-1, keepdim=True).clamp(min=1e-300)
    for it in range(iterations):
        theta = theta_all[:, it]  # (sets, slices, dim)
        projection = torch.matmul(theta, points.transpose(1, 2))  # (sets, slices, n)
        ordered, order = torch.sort(projection, dim=-1)
        shift = projected_quantiles(theta, n) - ordered
        energy[:, it] = shift.square().mean((-1, -2))
        moves = torch.empty_like(shift).scatter_(-1, order, shift)
        points += torch.matmul(moves.transpose(1, 2), theta).div_(theta.shape[1])
        points.clamp_(0.0, 1.0)
    return points, energy


class SlicedOT(Sampler):
    """Sliced optimal transport sets [1]_: ``iterations`` batches of ``slices`` random
    directions move n uniform points towards the uniform cube, then a random toroidal shift.

    Each batch projects every set on its directions, sorts the projections (one
    ``torch.sort`` over ``(sets, slices, n)``) and moves each point by the mean, over the
    batch, of its displacement to the matching quantile of the cube's projection
    (:func:`projected_quantiles`) along each direction; points are clamped to the cube. All
    randomness (start, directions, shift) comes from the set's own generator.

    Parameters
    ----------
    iterations : int, default 64
        Batches of directions. The authors' code defaults to 4096 batches of 64; here the
        mean energy after 64 batches is within 10% (n = 256) and 16% (n = 1024) of its value
        after 512 in 2D, 27% in 3D (the convergence table in ``docs/blue-noise.md``).
    slices : int, default 32
        Directions per batch.
    device : str, default "cpu"
        Where the iterations run (the sets are returned on the CPU).

    Raises
    ------
    StratbenchValueError
        For a count below 1.

    Notes
    -----
    Unbiasedness: points started uniform and moved deterministically are not uniform in
    general (the cube's faces and corners pull differently), so each set is finally shifted by
    a uniform random vector modulo 1 (Cranley and Patterson [2]_). Then every point is uniform
    and E[share of a set in a box] equals the box's volume exactly; the shift leaves the power
    spectrum ``|sum_i exp(2 pi i k . x_i)|^2`` unchanged, though the set's wrapped seams are
    not optimized.

    No convergence rate is proven for optimized sets: the layout declares none.

    References
    ----------
    .. [1] L. Paulin, N. Bonneel, D. Coeurjolly, J.-C. Iehl, A. Webanck, M. Desbrun and
       V. Ostromoukhov, "Sliced optimal transport sampling", ACM Transactions on Graphics
       39(4), 2020.
    .. [2] R. Cranley and T. N. L. Patterson, "Randomization of number theoretic methods for
       multiple integration", SIAM Journal on Numerical Analysis 13(6), 1976.
    """

    #: the exact target's CDF has 2^d terms per slice; above 4D the quantiles come from the
    #: table alone (:data:`NEWTON_MAX_DIM`)
    max_dim = 8
    sorts = True
    #: 64 batches over (sets, 32, n): the battery draws 2% of its sets (its minimums: 50 per
    #: box case, 300 for marginal uniformity)
    battery_scale = 0.02
    exemptions = {
        "declared_stratification": "an optimized set promises no partition, only a low "
                                   "transport energy to the uniform cube",
        "theory": "no convergence rate is proven for sliced optimal transport sets",
    }
    rate_source = "none: no rate is proven for optimized (sliced optimal transport) sets"

    def __init__(self, iterations: int = 64, slices: int = 32, device: str = "cpu"):
        self.iterations = positive_int(iterations, "iterations", "sliced_ot")
        self.slices = positive_int(slices, "slices", "sliced_ot")
        self.device = torch_device(device, "device", self.name)

    def expected_slope(self, smoothness, dim, additive=False):
        return None

    def _draw(self, n, dim, generators):
        """Each set's start, directions and shift, drawn from its own generator in that order."""
        start = torch.empty(len(generators), n, dim, dtype=torch.float64)
        directions = torch.empty(len(generators), self.iterations, self.slices, dim,
                                 dtype=torch.float64)
        shift = torch.empty(len(generators), 1, dim, dtype=torch.float64)
        for k, g in enumerate(generators):
            torch.rand((n, dim), generator=g, dtype=torch.float64, out=start[k])
            torch.randn((self.iterations, self.slices, dim), generator=g, dtype=torch.float64,
                        out=directions[k])
            torch.rand((1, dim), generator=g, dtype=torch.float64, out=shift[k])
        return start, directions, shift

    def optimize(self, n: int, dim: int, generators: list[torch.Generator]
                 ) -> tuple[torch.Tensor, torch.Tensor]:
        """The optimized sets before their shift, and their energy at every iteration.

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
            float64 ``(sets, n, dim)`` in [0, 1] and ``(sets, iterations)``, the energies of
            :func:`transport`.
        """
        n, dim = count(n, "n"), count(dim, "dim")
        start, directions, _ = self._draw(n, dim, generators)
        points, energy = transport(start.to(self.device), directions.to(self.device))
        return points.cpu(), energy.cpu()

    def _sample_streams(self, n, dim, generators):
        per_set = self.iterations * self.slices * dim * 8
        group = max(1, GROUP_BYTES // per_set)
        out = torch.empty(len(generators), n, dim, dtype=torch.float64)
        for first in range(0, len(generators), group):
            start, directions, shift = self._draw(n, dim, generators[first:first + group])
            points, _ = transport(start.to(self.device), directions.to(self.device))
            points = points.cpu() + shift
            out[first:first + group] = points - points.floor()
        return out
