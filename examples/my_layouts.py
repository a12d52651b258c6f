"""A layout written outside the package, as a user would: Latin hypercube rows along the first
axis only, independent uniforms on the others.

Compare it with the baselines the field uses (one command, a leaderboard in the results)::

    stratbench compare latin_rows --plugin examples/my_layouts.py --suite quick

Its theory: the first axis is stratified one point per row, so for an additive f it reaches the
one-dimensional jittered rate in dim 1 (-3) and plain Monte Carlo's -1 elsewhere.
"""

import torch

import stratbench as sb
from stratbench.samplers import Sampler, Stratification


class LatinRows(Sampler):
    """One point per row of the first axis (a random permutation of rows), independent
    uniforms on the other axes."""

    def _sample(self, n, dim, trials, generator):
        u = torch.rand(trials, n, dim, generator=generator, dtype=torch.float64)
        order = torch.argsort(torch.rand(trials, n, generator=generator), dim=1)
        u[..., 0] = (order.to(torch.float64) + u[..., 0]) / n
        return u

    def strata(self, n, dim):
        return [Stratification((0,), (n,), 1)]

    def expected_slope(self, smoothness, dim, additive=False):
        """1D jittered's rate in dim 1 (Stein 1987), plain Monte Carlo's -1 otherwise."""
        if smoothness == "singular":
            return None
        return -3.0 if dim == 1 and smoothness == "smooth" else -1.0


sb.samplers.register("latin_rows")(LatinRows)
