"""Multiple importance sampling: several warps' samples combined by a heuristic's weights."""

from __future__ import annotations

import numbers

import torch

from .. import warps as _warps
from ..core.errors import StratbenchTypeError, StratbenchValueError
from ..core.params import choice, flag, real
from ..warps import Warp
from .base import Part, Technique

#: the weighting heuristics (Veach and Guibas 1995; pbrt-v4's BalanceHeuristic, PowerHeuristic)
HEURISTICS = ("balance", "power")


def _build_warp(spec, index: int) -> Warp:
    if isinstance(spec, Warp):
        return spec
    if isinstance(spec, str):
        return _warps.get(spec)
    if isinstance(spec, dict) and "name" in spec:
        return _warps.get(spec["name"], **{k: v for k, v in spec.items() if k != "name"})
    raise StratbenchTypeError(
        f"technique mis: parameter warps[{index}] must be a registered warp name, a mapping "
        f"{{name: ..., <parameters>}} or a Warp; got {spec!r}")


class MultipleImportance(Technique):
    """Multiple importance sampling (Veach and Guibas 1995) over several warps.

    The multi-sample estimator draws ``n_i`` points for warp ``i`` (each warp's uniforms
    stratified by the layout, from a stream of its own) and sums
    ``(1 / n_i) sum_j w_i(x_ij) f(x_ij) / p_i(x_ij)`` over the warps, with the balance
    heuristic ``w_i = n_i p_i / sum_k n_k p_k`` or the power heuristic
    ``w_i = (n_i p_i)^2 / sum_k (n_k p_k)^2``. The one-sample variant draws one set of n
    points in ``dim + 1`` dimensions: the first coordinate picks warp i with probability
    ``c_i = n_i / n``, the others are its uniforms, and the estimate is the mean of
    ``w_i f / (c_i p_i)``. Both are unbiased whenever the warps' densities cover the support
    of f jointly; the balance heuristic's variance is at most that of any other weighting
    plus ``(1/min n_i - 1/n) I^2`` (Veach's Theorem 9.2).

    Every weight needs each warp's density at every other warp's points: a warp's
    :meth:`~stratbench.warps.Warp.density` on its codomain, which every warp has.

    Parameters
    ----------
    warps : list
        Two or more warps: registered names, mappings ``{name: ..., <parameters>}`` or Warp
        objects; each must map onto the integrand's domain.
    counts : list of int, optional
        Relative sample counts per warp (default: equal). Warp i gets
        ``n * counts[i] / sum(counts)`` points, which must be a whole number admissible for
        the layout.
    heuristic : {"balance", "power"}, default "balance"
        The weighting; ``power`` uses the exponent 2.
    one_sample : bool, default False
        The one-sample estimator instead of the multi-sample one.

    Raises
    ------
    StratbenchTypeError
        If a warp or count is of the wrong kind.
    StratbenchValueError
        If there are fewer than two warps, a count is not a positive integer, the counts'
        length differs from the warps', or the heuristic is unknown.

    References
    ----------
    E. Veach and L. J. Guibas, "Optimally combining sampling techniques for Monte Carlo
    rendering", SIGGRAPH 1995; E. Veach, "Robust Monte Carlo methods for light transport
    simulation", PhD thesis, Stanford 1997, chapter 9.

    Examples
    --------
    >>> import stratbench as sb
    >>> mis = sb.techniques.get("mis", warps=[{"name": "power", "alpha": -2.0},
    ...                                       {"name": "power", "alpha": 0.5}])
    >>> f = lambda x: 3 * x[..., 0] ** 2 + 0.5 * x[..., 0] ** -0.5
    >>> res = sb.run_trials(f, "jittered", dim=1, n=256, trials=100, seed=0, technique=mis)
    >>> abs(res.mean - 2.0) < 1e-9  # the balance heuristic is exact for this f
    True
    """

    uses_warp = False

    def __init__(self, warps, counts=None, heuristic: str = "balance", one_sample: bool = False):
        if not isinstance(warps, (list, tuple)) or len(warps) < 2:
            raise StratbenchValueError(
                f"technique mis: parameter warps must be a list of two or more warps; got {warps!r}")
        self.warps = [_build_warp(w, i) for i, w in enumerate(warps)]
        if counts is None:
            counts = [1] * len(self.warps)
        if not isinstance(counts, (list, tuple)) or len(counts) != len(self.warps):
            raise StratbenchValueError(
                f"technique mis: parameter counts must be a list of {len(self.warps)} positive "
                f"integers (one per warp); got {counts!r}")
        for i, c in enumerate(counts):
            if isinstance(c, bool) or not isinstance(c, numbers.Integral) or c < 1:
                raise StratbenchValueError(
                    f"technique mis: parameter counts[{i}] must be a positive integer; got {c!r}")
        self.counts = [int(c) for c in counts]
        self.heuristic = choice(heuristic, "heuristic", "technique mis", HEURISTICS)
        self.one_sample = flag(one_sample, "one_sample", "technique mis")
        self._exponent = 1.0 if self.heuristic == "balance" else 2.0
        total = sum(self.counts)
        self._shares = torch.tensor([c / total for c in self.counts], dtype=torch.float64)

    @property
    def label(self) -> str:
        return f"{self.name}({self.heuristic}{', one sample' if self.one_sample else ''})"

    def composition(self, layout):
        return ("each warp's uniforms are stratified by the layout (one-sample: a coordinate "
                "of the layout picks the warp); the layout keeps its rate where the combined "
                "integrand f / sum_k c_k p_k is smooth, and the counts per warp must each be "
                "admissible for it")

    # -- the point sets -----------------------------------------------------------------
    def _splits(self, n, layout, dim):
        return self.one_sample or n % sum(self.counts) == 0

    def _parts(self, n, layout, dim):
        if self.one_sample:
            return [Part(n, dim + 1, layout)]
        unit = n // sum(self.counts)
        return [Part(unit * c, dim, layout, stream=i) for i, c in enumerate(self.counts)]

    def _nearest(self, n, layout, dim):
        if self.one_sample:
            return layout.nearest(n, dim + 1)
        total, found = sum(self.counts), set()
        for c in self.counts:
            for m in layout.nearest(max(1, round(n * c / total)), dim):
                if (m * total) % c == 0:
                    found.add(m * total // c)
        return sorted(found)

    def admissible_rule(self, layout, dim):
        if self.one_sample:
            return f"n admissible for {layout.name} in dim {dim + 1} ({layout.admissible_rule(dim + 1)})"
        return (f"n a multiple of {sum(self.counts)} with n * counts[i] / {sum(self.counts)} "
                f"admissible for {layout.name} ({layout.admissible_rule(dim)})")

    def _bind(self, f, warp, dim):
        for w in self.warps:
            _warps.check_pairing(f, w, dim)

    # -- statistics and the estimate ----------------------------------------------------
    def _ratios(self, x, own_weight):
        """``p_k(x) / p_own(x)`` for every warp k, ``(rows, m, warps)``."""
        return torch.stack([w.density(x).to(torch.float64) for w in self.warps], -1) * \
            own_weight.to(torch.float64).unsqueeze(-1)

    def _mis_weight(self, ratios, own: torch.Tensor) -> torch.Tensor:
        """The heuristic's weight of the own warp over its density, times p_own:
        ``w_own / c_own`` from the ratios ``p_k / p_own``."""
        shares = self._shares.to(ratios.device)
        q = (shares * ratios).pow(self._exponent).sum(-1)  # sum_k (c_k p_k / p_own)^beta
        c_own = shares[own]
        return c_own.pow(self._exponent - 1.0) / q  # (c_own)^beta / q / c_own

    def _statistics(self, index, f, warp, u):
        if self.one_sample:
            edges = torch.cumsum(self._shares, 0)[:-1].to(u.device, u.dtype)
            own = torch.bucketize(u[..., 0].contiguous(), edges, right=True)
            rest = u[..., 1:]
            xs = torch.stack([w.forward(rest) for w in self.warps], -2)
            x = xs.gather(-2, own[..., None, None].expand(*own.shape, 1, xs.shape[-1])).squeeze(-2)
            weights = torch.stack([w.weight(rest, xk) for w, xk in
                                   zip(self.warps, xs.unbind(-2))], -1)
            own_weight = weights.gather(-1, own[..., None]).squeeze(-1)
        else:
            own = torch.full(u.shape[:-1], index, dtype=torch.long, device=u.device)
            x = self.warps[index].forward(u)
            own_weight = self.warps[index].weight(u, x)
        ratios = self._ratios(x, own_weight)
        values = f(x).to(torch.float64) * own_weight.to(torch.float64) * \
            self._mis_weight(ratios, own)
        if not self.one_sample:
            values = values * self._shares[index]  # mean over n_i points, summed over warps
        return values, x

    def _combine(self, means):
        return sum(m[:, 0] for m in means)
