"""Control variates: subtract beta times the error of functions whose integrals are known."""

from __future__ import annotations

import numbers

import torch

from .. import integrands as _integrands
from .. import samplers as _samplers
from ..core.errors import StratbenchTypeError, StratbenchValueError
from ..core.params import count, real
from ..integrands import CallableIntegrand, Integrand
from .base import Part, Technique, weighted

#: the ways to choose beta other than a fixed value
BETA_RULES = ("same", "pilot")


def _as_list(value) -> list:
    return list(value) if isinstance(value, (list, tuple)) else [value]


def _check_function(g, index: int):
    """A control's spec: a registered name, ``{name: ..., params...}``, an Integrand or a
    callable."""
    where = f"technique control_variate: parameter function[{index}]"
    if isinstance(g, str):
        _integrands.lookup(g)
    elif isinstance(g, dict):
        if "name" not in g:
            raise StratbenchValueError(f"{where} is a mapping without 'name': {g!r}")
        _integrands.registry.check_parameters(g["name"], {k: v for k, v in g.items()
                                                          if k != "name"})
    elif not (isinstance(g, Integrand) or callable(g)):
        raise StratbenchTypeError(f"{where} must be a registered integrand name, a mapping "
                                  f"{{name: ...}}, an Integrand or a callable; got {g!r}")
    return g


class ControlVariate(Technique):
    """Control variates: the estimate ``mean(h) - beta @ (mean(c) - mu)``.

    ``h = f(T(u)) / p(T(u))`` is the plain weighted value and ``c_j = g_j(T(u)) / p(T(u))``
    the weighted control values, whose integrals ``mu_j`` are known. Every point costs one
    evaluation of f (the controls are taken to be cheap, as in QMCPy's control variates), so
    n counts evaluations of f.

    Parameters
    ----------
    function : str, dict, Integrand, callable or list of them
        The control function(s): a registered integrand name (built in the cell's dim; its
        ``exact`` is the mean), a mapping ``{name: ..., <parameters>}``, an Integrand, or a
        callable ``x[..., dim] -> [...]`` on the integrand's domain (then ``mean`` is
        needed). Several controls are fitted jointly (least squares).
    mean : float, list of float or None
        The exact integral of each control; None takes each registered control's ``exact``.
    beta : float, list of float, "same" or "pilot", default "same"
        A fixed coefficient per control; ``"same"``: the least-squares coefficient
        ``Cov(c, c)^-1 Cov(c, h)`` estimated from the trial's own points, which leaves a bias
        of order 1/n (``-Cov(beta_hat, mean(c))``, the classic ratio-type bias);
        ``"pilot"``: the same fit from a separate pilot set of ``pilot`` independent uniform
        points on an independent stream, so beta is independent of the main points and the
        estimate is unbiased. The pilot's evaluations are part of n: the layout draws
        ``n - pilot`` points.
    pilot : int, default 64
        Evaluations of the pilot set (``beta="pilot"`` only); at least ``2 + controls``.

    Raises
    ------
    StratbenchTypeError
        If a parameter is of the wrong kind.
    StratbenchValueError
        If a name is not registered, ``beta`` is neither a number, a list of one per control,
        nor one of ``"same"``, ``"pilot"``, ``mean`` has the wrong length, or ``pilot`` is
        too small.

    Examples
    --------
    >>> import stratbench as sb
    >>> cv = sb.techniques.get("control_variate", function=lambda x: x[..., 0], mean=0.5,
    ...                        beta="pilot")
    >>> res = sb.run_trials(lambda x: x[..., 0].exp(), "jittered", dim=1, n=128, trials=8,
    ...                     technique=cv)
    >>> res.estimates.shape
    torch.Size([8])
    """

    def __init__(self, function, mean=None, beta="same", pilot: int = 64):
        functions = _as_list(function)
        if not functions:
            raise StratbenchValueError("technique control_variate: parameter function is empty")
        self.function = [_check_function(g, i) for i, g in enumerate(functions)]
        k = len(self.function)
        if mean is None:
            self.mean = None
        else:
            means = _as_list(mean)
            if len(means) != k:
                raise StratbenchValueError(
                    f"technique control_variate: parameter mean has {len(means)} value(s) for "
                    f"{k} control function(s)")
            self.mean = [real(m, f"mean[{i}]", "technique control_variate")
                         for i, m in enumerate(means)]
        if isinstance(beta, str):
            if beta not in BETA_RULES:
                from ..core.registry import did_you_mean

                raise StratbenchValueError(
                    f"technique control_variate: parameter beta must be a number, a list of "
                    f"{k}, 'same' or 'pilot'; got {beta!r}{did_you_mean(beta, list(BETA_RULES))}")
            self.beta = beta
        else:
            betas = _as_list(beta)
            if len(betas) != k or not all(isinstance(b, numbers.Real) for b in betas):
                raise StratbenchValueError(
                    f"technique control_variate: parameter beta must be a number, a list of "
                    f"{k}, 'same' or 'pilot'; got {beta!r}")
            self.beta = [real(b, f"beta[{i}]", "technique control_variate")
                         for i, b in enumerate(betas)]
        self.pilot = count(pilot, "pilot", "technique control_variate", minimum=k + 2)
        self._controls: list[Integrand] = []
        self._mu = None

    @property
    def label(self) -> str:
        rule = self.beta if isinstance(self.beta, str) else "fixed"
        return f"{self.name}({rule})"

    def composition(self, layout):
        if layout == "independent":
            return ("removes the share rho^2 of the variance that the controls explain "
                    "linearly (61.4x on e^x with g = x)")
        return ("composes with any layout: the layout integrates the residual f - beta . g, "
                "so it pays as far as the controls follow what the layout leaves (a smooth "
                "additive control adds little where the layout already integrates additive "
                "parts well); the fitted beta minimises the variance of independent points, "
                "not the layout's error")

    # -- the point sets -----------------------------------------------------------------
    def _splits(self, n, layout, dim):
        return self.beta != "pilot" or n > self.pilot

    def _parts(self, n, layout, dim):
        if self.beta != "pilot":
            return [Part(n, dim, layout)]
        return [Part(n - self.pilot, dim, layout),
                Part(self.pilot, dim, _samplers.get("independent"), stream=1)]

    def _nearest(self, n, layout, dim):
        if self.beta != "pilot":
            return layout.nearest(n, dim)
        return [self.pilot + m for m in layout.nearest(max(1, n - self.pilot), dim)]

    def admissible_rule(self, layout, dim):
        if self.beta != "pilot":
            return layout.admissible_rule(dim)
        return (f"n = {self.pilot} (pilot) + m, m admissible for {layout.name} "
                f"({layout.admissible_rule(dim)})")

    # -- the controls -------------------------------------------------------------------
    def _bind(self, f, warp, dim):
        controls = []
        for i, g in enumerate(self.function):
            if isinstance(g, str):
                g = _integrands.get(g, dim=dim)
            elif isinstance(g, dict):
                g = _integrands.get(g["name"], dim=dim, **{k: v for k, v in g.items() if k != "name"})
            elif isinstance(g, Integrand):
                g = _integrands.resolve(g, dim)
            else:
                exact = None if self.mean is None else self.mean[i]
                g = CallableIntegrand(g, dim=dim, exact=exact)
            if g.point_dim != f.point_dim:
                raise StratbenchValueError(
                    f"technique control_variate: control {g.name} takes points of "
                    f"{g.point_dim} coordinates, integrand {f.name} of {f.point_dim}")
            controls.append(g)
        if self.mean is not None:
            mu = list(self.mean)
        else:
            missing = [g.name for g in controls if g.exact is None]
            if missing:
                raise StratbenchValueError(
                    f"technique control_variate: parameter mean is needed for control(s) "
                    f"{', '.join(missing)} (no exact value)")
            mu = [g.exact for g in controls]
        self._controls, self._mu = controls, torch.tensor(mu, dtype=torch.float64)

    # -- statistics and the estimate ----------------------------------------------------
    def _statistics(self, index, f, warp, u):
        h, x, w = weighted(f, warp, u)
        columns = [h.to(torch.float64)]
        for g in self._controls:
            c = g(x) if w is None else g(x) * w
            columns.append(c.to(torch.float64))
        values = torch.stack(columns, -1)  # (rows, m, 1 + k): h, c_1..c_k
        if self.beta == "same" or (self.beta == "pilot" and index == 1):
            values = torch.cat([values, _products(values)], -1)
        return values, x

    def _combine(self, means):
        k = len(self._controls)
        main = means[0]
        h, c = main[:, 0], main[:, 1:1 + k]
        if isinstance(self.beta, list):
            beta = torch.tensor(self.beta, dtype=torch.float64).expand(len(h), k)
        else:
            beta = _least_squares(means[1] if self.beta == "pilot" else main, k)
        return h - (beta * (c - self._mu)).sum(-1)


def _products(values: torch.Tensor) -> torch.Tensor:
    """The products ``v_i v_j`` (i <= j) of each point's statistics, ``(rows, m, s(s+1)/2)``."""
    s = values.shape[-1]
    rows, cols = torch.triu_indices(s, s)
    return values[..., rows] * values[..., cols]


def _least_squares(means: torch.Tensor, k: int) -> torch.Tensor:
    """The least-squares coefficients ``Cov(c, c)^-1 Cov(c, h)`` of each trial, ``(trials, k)``,
    from the means of ``h, c`` and their products (as :func:`_products` lays them out)."""
    s = 1 + k
    first = means[:, :s]
    second = torch.zeros(len(means), s, s, dtype=torch.float64)
    rows, cols = torch.triu_indices(s, s)
    second[:, rows, cols] = means[:, s:]
    second[:, cols, rows] = means[:, s:]
    cov = second - first[:, :, None] * first[:, None, :]
    cov_cc, cov_ch = cov[:, 1:, 1:], cov[:, 1:, 0]
    if k == 1:
        return cov_ch / cov_cc[:, :, 0]
    return torch.linalg.solve(cov_cc, cov_ch.unsqueeze(-1)).squeeze(-1)
