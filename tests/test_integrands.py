"""One conformance suite over every registered integrand.

Every registered name must appear in ``CASES`` (dims and parameters to test) and in
``QUADRATURE`` (how to integrate it numerically, independently of its ``exact``), or in
``EXEMPT`` with a reason; a missing name makes a test fail, so the suite stays complete.
"""

from __future__ import annotations

import inspect
import itertools
import math
from dataclasses import dataclass, field

import mpmath
import numpy as np
import pytest
import torch
from scipy import stats

import stratbench as sb
from stratbench.core.domains import CUBE, HEMISPHERE, UNIT_DISK, Domain
from stratbench.integrands import SMOOTHNESS, genz

#: two-sided false-alarm rate of each Monte Carlo assertion |mean - exact| <= q * stderr
from stratbench.core.stats import FALSE_ALARM as MC_FALSE_ALARM  # noqa: E402
MC_TRIALS = 200
#: the quantile: Student t with trials - 1 degrees of freedom (the stderr is estimated);
#: within 3% of the normal z = 4.42 at this many trials
MC_Q = float(stats.t.isf(MC_FALSE_ALARM / 2, MC_TRIALS - 1))
#: relative agreement (to the integral of |f|) required between ``exact`` and the independent
#: iterated quadrature; the rules below resolve every case here to 3e-14 or better
QUAD_RTOL = 1e-12


@dataclass(frozen=True)
class Case:
    dim: int
    params: dict = field(default_factory=dict)
    #: test name -> reason this case is exempt from it
    skip: dict = field(default_factory=dict)

    def build(self, name):
        return sb.integrands.get(name, dim=self.dim, **self.params)

    def __repr__(self):
        extra = ",".join(f"{k}={v}" for k, v in self.params.items())
        return f"d{self.dim}" + (f"-{extra}" if extra else "")


INFINITE_VARIANCE = {"mc": "alpha >= 1/2: infinite variance, a z-test on the mean is not valid"}

CASES: dict[str, list[Case]] = {
    "genz_oscillatory": [Case(1), Case(2, {"a": [3.0, 7.5], "u": [0.2, 0.9]}),
                         Case(3, {"a": 2.0, "u": 0.3}), Case(6)],
    "genz_product_peak": [Case(1), Case(2, {"a": [2.0, 9.0], "u": [0.1, 0.7]}), Case(3), Case(6)],
    "genz_corner_peak": [Case(1), Case(2, {"a": [0.5, 3.0]}), Case(3), Case(10, {"a": 0.2})],
    "genz_gaussian": [Case(1), Case(2, {"a": [3.0, 8.0], "u": [0.3, 0.95]}), Case(3), Case(5)],
    "genz_continuous": [Case(1, {"u": 0.3}), Case(2, {"a": [2.0, 6.0], "u": [0.25, 0.8]}),
                        Case(3), Case(5)],
    "genz_discontinuous": [Case(1, {"u": 0.7}), Case(2, {"a": [1.0, 2.0], "u": [0.3, 0.6]}),
                           Case(3, {"a": 1.5}), Case(5, {"a": 1.0})],
    "ball": [Case(1), Case(2, {"radius": 0.3}), Case(3), Case(4, {"radius": 0.5})],
    "halfspace": [Case(2), Case(2, {"normal": [1.0, -2.0], "offset": 0.2}),
                  Case(3, {"normal": [0.3, -1.0, 0.0], "offset": -0.25}),
                  Case(3, {"normal": [1.0, 1.0, 1.0], "offset": 0.6}),
                  Case(1, {"offset": -0.3}), Case(6, {"offset": 0.4})],
    "singular_product": [Case(1, skip=INFINITE_VARIANCE), Case(2, {"alpha": 0.25}),
                         Case(3, {"alpha": 0.25}), Case(2, {"alpha": -0.5}),
                         Case(3, skip=INFINITE_VARIANCE)],
    "sum_squared": [Case(1), Case(3), Case(5)],
    "sum_exp": [Case(1), Case(3), Case(6)],  # additive
    "periodic_product": [Case(1), Case(3), Case(2, {"c": [0.9, -0.4]})],
    "product_exp": [Case(1), Case(2), Case(3), Case(6), Case(2, {"offset": 1e8}), Case(2, {"centered": True}),
                    Case(1, {"offset": -2.0})],
    "bilinear": [Case(1), Case(2), Case(3), Case(5)],
    "pixel_edge": [Case(2), Case(2, {"angle": 2.2, "offset": -0.4}),
                   Case(2, {"angle": -0.2, "offset": 0.45})],
    "pixel_disk": [Case(2), Case(2, {"center": [0.1, 0.8], "radius": 0.6}),
                   Case(2, {"center": [1.2, 0.5], "radius": 0.4}),
                   Case(2, {"center": [0.5, 0.5], "radius": 0.62})],
    "pixel_lens_time": [Case(5), Case(5, {"center": [0.3, 0.9], "radius": 0.5})],
    "image_disk": [Case(2), Case(2, {"center": [0.3, 0.6], "radius": 0.2})],
    "cosine_lobe": [Case(2), Case(2, {"exponent": 0.0}), Case(2, {"exponent": 3.5}),
                    Case(2, {"exponent": 20.0})],
    "disk_light": [Case(2), Case(2, {"radius": 0.5, "height": 2.0, "radiance": 3.0}),
                   Case(2, {"occluder_height": 0.5, "occluder_edge": 0.2}),
                   Case(2, {"radius": 2.0, "occluder_height": 0.25, "occluder_edge": -0.3}),
                   Case(2, {"occluder_height": 0.5, "occluder_edge": 0.7})],
    "keister": [Case(1), Case(2), Case(3), Case(5)],
    "sobol_g": [Case(1), Case(2, {"a": [0.0, 4.5]}), Case(3, {"a": 1.0}), Case(6)],
    "morokoff_caflisch": [Case(1), Case(2), Case(3, {"variant": "reciprocal"}), Case(6)],
    "ishigami": [Case(3), Case(3, {"a": 5.0, "b": 0.3})],
    "asian_geometric": [Case(1), Case(1, {"strike": 110.0, "volatility": 0.4}),
                        Case(8, {"construction": "brownian_bridge"}),
                        Case(8, {"construction": "pca", "rate": 0.0})],
}

#: (test, integrand) pairs exempt for every case, each with its reason
EXEMPT: dict[tuple[str, str], str] = {
    ("quadrature", "pixel_lens_time"): "dim 5 > 3: checked factor by factor in "
                                        "test_pixel_lens_time_factors",
}

NAMES = sb.integrands.names()


def cases_for(test: str, keep=lambda case: True):
    """pytest params (name, case) for every registered name; a name without a case fails."""
    out = []
    for name in NAMES:
        if (test, name) in EXEMPT:
            continue
        chosen = [c for c in CASES.get(name, []) if keep(c) and test not in c.skip]
        if not chosen:
            out.append(pytest.param(name, None, id=f"{name}-MISSING"))
        out.extend(pytest.param(name, c, id=f"{name}-{c!r}") for c in chosen)
    return out


def need(case, name, test):
    if case is None:
        pytest.fail(f"integrand {name!r} has no case for {test}: add it to CASES (or EXEMPT)")


@pytest.mark.parametrize("name", NAMES)
def test_every_integrand_has_cases(name):
    assert CASES.get(name), f"add {name!r} to CASES in tests/test_integrands.py"


# ----------------------------------------------------------------------------- shape, dtype
def domain_points(domain: Domain, dim: int, shape, dtype, seed=0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    if domain is CUBE:
        return torch.rand(*shape, dim, generator=g, dtype=torch.float64).clamp(1e-12, 1 - 1e-12).to(dtype)
    if domain is UNIT_DISK:
        u = torch.rand(*shape, 2, generator=g, dtype=torch.float64)
        r, phi = 0.999 * u[..., 0].sqrt(), 2 * math.pi * u[..., 1]
        return torch.stack((r * phi.cos(), r * phi.sin()), -1).to(dtype)
    if domain is HEMISPHERE:
        v = torch.randn(*shape, 3, generator=g, dtype=torch.float64)
        v[..., 2] = v[..., 2].abs() + 1e-6
        return (v / v.norm(dim=-1, keepdim=True)).to(dtype)
    raise AssertionError(f"unknown domain {domain}")


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
@pytest.mark.parametrize("name, case", cases_for("shape"))
def test_shape_dtype_exact_and_metadata(name, case, dtype):
    need(case, name, "shape")
    f = case.build(name)
    assert isinstance(f.domain, Domain)
    assert f.point_dim == f.domain.points_dim(case.dim)
    x = domain_points(f.domain, case.dim, (3, 5), dtype)
    values = f(x)
    assert values.shape == (3, 5) and values.dtype == dtype and values.device == x.device
    assert bool(torch.isfinite(values).all())
    if f.nonnegative:
        assert bool((values >= 0).all())
    assert isinstance(f.exact, float) and math.isfinite(f.exact)
    assert f.abs_exact is None or (math.isfinite(f.abs_exact) and f.abs_exact >= abs(f.exact) * (1 - 1e-12))
    assert f.smoothness in SMOOTHNESS
    with pytest.raises(ValueError, match="last axis"):
        f(torch.zeros(4, f.point_dim + 1, dtype=dtype))
    for key in case.params:
        assert hasattr(f, key), f"{name} should store parameter {key} as an attribute"
    assert repr(f).startswith(type(f).__name__)


@pytest.mark.parametrize("name", NAMES)
def test_docstring_summary_and_parameters(name):
    cls = sb.integrands.lookup(name)
    doc = inspect.getdoc(cls) or ""
    assert doc and doc.splitlines()[0].strip(), f"{name}: no one-line summary"
    assert "Parameters\n----------" in doc, f"{name}: no numpydoc Parameters section"
    for param in sb.integrands.parameters(name):
        assert f"\n{param} :" in doc or f", {param} :" in doc, f"{name}: parameter {param} undocumented"


#: integrands whose ``a`` is not a per-axis coefficient, each with the reason
SCALAR_A = {"ishigami": "a and b weigh the function's two terms (Ishigami and Homma's names)"}


@pytest.mark.parametrize("name", [n for n in NAMES if n not in SCALAR_A])
def test_per_dimension_parameters_are_tuples_of_length_dim(name):
    for case in CASES.get(name, []):
        f = case.build(name)
        for key in ("a", "u"):
            if key in sb.integrands.parameters(name):
                value = getattr(f, key)
                assert isinstance(value, tuple) and len(value) == case.dim
                assert all(isinstance(v, float) for v in value)


@pytest.mark.parametrize("name", NAMES)
def test_declared_additive_integrands_are_additive(name):
    """f additive means f(x) + f(y) = f(z) + f(w) when z, w swap any coordinates of x, y."""
    for case in CASES.get(name, []):
        f = case.build(name)
        if not getattr(f, "additive", False) or case.dim == 1:
            continue
        assert f.domain is CUBE
        x, y = domain_points(CUBE, case.dim, (2, 50), torch.float64).unbind(0)
        swap = torch.arange(case.dim) % 2 == 0
        z, w = torch.where(swap, y, x), torch.where(swap, x, y)
        torch.testing.assert_close(f(x) + f(y), f(z) + f(w), rtol=1e-13, atol=0)


# ----------------------------------------------------------------------------- quadrature
def _gauss(n):
    x, w = np.polynomial.legendre.leggauss(n)
    y = (x + 1) / 2
    return y, 1 - y, w / 2


def _tanh_sinh(h=1 / 12, tmax=4.5):
    t = np.arange(-tmax, tmax + h / 2, h)
    s = np.pi / 2 * np.sinh(t)
    y, ybar = 1 / (1 + np.exp(-2 * s)), 1 / (1 + np.exp(2 * s))
    w = h * (np.pi / 4) * np.cosh(t) / np.cosh(s) ** 2
    return y, ybar, w


#: rules on (0, 1) as (y, 1 - y, weights): Gauss-Legendre for pieces where f is smooth up to
#: the ends, tanh-sinh where it has endpoint singularities (square roots, x^-alpha)
RULES = {"gl": _gauss(48), "gl8": _gauss(8), "mid": _gauss(1), "ts": _tanh_sinh()}


def iterated_quadrature(f, levels, transform=None) -> float:
    """Integrate f over [0,1]^k one coordinate at a time, each cut into pieces at breakpoints.

    ``levels[j] = (rule, breaks)``: ``breaks(P)`` gives the breakpoints (M, b) of coordinate j
    for the outer coordinates P (M, j) (NaN: none), chosen where f or an inner integral has a
    kink or jump, so each piece is integrated by a rule that converges fast on it. ``transform``
    maps the parameter points to the integrand's points and returns the Jacobian.
    """
    P = np.zeros((1, 0))
    W = np.ones(1)
    for rule, breaks in levels:
        y, ybar, w = RULES[rule]
        m = len(P)
        b = np.zeros((m, 0)) if breaks is None else np.asarray(breaks(P), dtype=float).reshape(m, -1)
        b = np.where(np.isfinite(b), np.clip(b, 0.0, 1.0), 0.0)
        edges = np.sort(np.concatenate([np.zeros((m, 1)), b, np.ones((m, 1))], axis=1), axis=1)
        lo, hi = edges[:, :-1], edges[:, 1:]
        length = hi - lo
        x = np.where(y <= 0.5, lo[..., None] + length[..., None] * y,
                     hi[..., None] - length[..., None] * ybar)
        weights = W[:, None, None] * length[..., None] * w
        keep = (length > 0)[..., None] & np.ones_like(w, dtype=bool)
        rows = np.broadcast_to(np.arange(m)[:, None, None], x.shape)
        P = np.concatenate([P[rows[keep]], x[keep][:, None]], axis=1)
        W = weights[keep]
    pts = torch.from_numpy(P)
    jac = torch.ones(len(P), dtype=torch.float64)
    if transform is not None:
        pts, jac = transform(pts)
    values = f(pts).to(torch.float64) * jac
    return float((torch.from_numpy(W) * values).sum())


def linear_breaks(normal, offsets, k):
    """Breakpoints of coordinate k where sum_j n_j (x_j - 1/2) = o passes through a vertex of
    the box of the inner coordinates (where a cut cube's volume has its kinks)."""
    normal = np.asarray(normal, dtype=float)
    d = len(normal)

    def breaks(P):
        if normal[k] == 0.0:
            return np.full((len(P), 1), np.nan)
        base = ((P - 0.5) * normal[:k]).sum(1) if k else np.zeros(len(P))
        tails = np.array([sum(normal[j] * (v[j - k - 1] - 0.5) for j in range(k + 1, d))
                          for v in itertools.product((0, 1), repeat=d - k - 1)])
        cols = [0.5 + (o - base[:, None] - tails[None, :]) / normal[k] for o in offsets]
        return np.concatenate(cols, axis=1)

    return breaks


def sphere_breaks(center, radius, k):
    """Breakpoints of coordinate k where it leaves the ball given the outer coordinates."""
    def breaks(P):
        rem = radius**2 - ((P - np.asarray(center[:k])) ** 2).sum(1)
        root = np.sqrt(np.where(rem > 0, rem, np.nan))
        return np.stack([center[k] - root, center[k] + root], axis=1)
    return breaks


def constant_breaks(values):
    return lambda P: np.tile(np.asarray(values, dtype=float), (len(P), 1))


def _hemisphere(p):
    theta, phi = p[:, 0] * (math.pi / 2), p[:, 1] * (2 * math.pi)
    pts = torch.stack((theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()), -1)
    return pts, theta.sin() * (math.pi / 2) * (2 * math.pi)


def _polar(p):  # p = (t, rho): phi = 2 pi t
    phi, rho = p[:, 0] * (2 * math.pi), p[:, 1]
    return torch.stack((rho * phi.cos(), rho * phi.sin()), -1), rho * (2 * math.pi)


def _smooth(f):
    return [("gl", None)] * f.dim, None


def _ball_levels(dim, radius):
    # the integral over coordinates k+1.. is proportional to (r^2 - rho^2)^((dim-k-1)/2):
    # a polynomial (Gauss) for even powers, square-root ends (tanh-sinh) for odd ones
    centre = [0.5] * dim
    rules = ["mid" if k == dim - 1 else ("gl" if (dim - k - 1) % 2 == 0 else "ts") for k in range(dim)]
    return [(rule, sphere_breaks(centre, radius, k)) for k, rule in enumerate(rules)]


def _disk_levels(cx, cy, r):
    level0 = [cx - r, cx + r]
    for yb in (0.0, 1.0):
        rem = r * r - (cy - yb) ** 2
        if rem > 0:
            level0 += [cx - math.sqrt(rem), cx + math.sqrt(rem)]
    return [("ts", constant_breaks(level0)), ("mid", sphere_breaks((cx, cy), r, 1))]


def _disk_light(f):
    k = f._cut
    if k is None:
        return [("gl", None), ("gl", None)], _polar
    t0 = math.acos(k) / (2 * math.pi)

    def rho_breaks(P):
        c = np.cos(2 * math.pi * P[:, 0])
        with np.errstate(divide="ignore"):
            return (k / c)[:, None]

    return [("gl", constant_breaks([t0, 1 - t0])), ("gl", rho_breaks)], _polar


#: name -> f -> (levels, transform): an iterated quadrature of f itself
QUADRATURE = {
    "genz_oscillatory": _smooth,
    "genz_product_peak": lambda f: ([("gl", constant_breaks([u])) for u in f.u], None),  # poles u +- i/a
    "genz_corner_peak": _smooth,
    "genz_gaussian": _smooth,
    "sum_squared": _smooth,
    "sum_exp": _smooth,
    "periodic_product": _smooth,
    "product_exp": _smooth,
    "bilinear": _smooth,
    "genz_continuous": lambda f: ([("gl", constant_breaks([u])) for u in f.u], None),
    "genz_discontinuous": lambda f: ([("gl", constant_breaks([f.u[i]]) if i < 2 else None)
                                      for i in range(f.dim)], None),
    "ball": lambda f: (_ball_levels(f.dim, f.radius), None),
    "halfspace": lambda f: ([("gl8", linear_breaks(f.unit_normal, [f.offset], k)) for k in range(f.dim - 1)]
                            + [("mid", linear_breaks(f.unit_normal, [f.offset], f.dim - 1))], None),
    "pixel_edge": lambda f: ([("gl8", linear_breaks(f._n, [f.offset], 0)),
                              ("mid", linear_breaks(f._n, [f.offset], 1))], None),
    "pixel_disk": lambda f: (_disk_levels(f.center[0], f.center[1], f.radius), None),
    "image_disk": lambda f: (_disk_levels(f.center[0], f.center[1], f.radius), None),
    "singular_product": lambda f: ([("ts", None)] * f.dim, None),
    "cosine_lobe": lambda f: ([("ts", None), ("gl", None)], _hemisphere),
    "disk_light": _disk_light,
    "keister": lambda f: ([("ts", None)] * f.dim, None),  # Phi^-1 at both ends
    "sobol_g": lambda f: ([("gl", constant_breaks([0.5]))] * f.dim, None),  # kinks at 1/2
    "morokoff_caflisch": lambda f: ([("ts" if f.variant == "power" else "gl", None)] * f.dim,
                                    None),  # x^(1/d): infinite slope at 0
    "ishigami": _smooth,
    "asian_geometric": lambda f: ([("ts", constant_breaks([_asian_kink(f)]))], None),
}


def _asian_kink(f):
    """The u of dim 1 where the payoff's kink G = K lies (from the model, not f.exact)."""
    drift = math.log(f.s0) + (f.rate - f.volatility ** 2 / 2) * f.maturity
    z = (math.log(f.strike) - drift) / (f.volatility * math.sqrt(f.maturity))
    return float(stats.norm.cdf(z))


@pytest.mark.parametrize("name, case", cases_for("quadrature", keep=lambda c: c.dim <= 3))
def test_exact_matches_independent_quadrature(name, case):
    need(case, name, "quadrature")
    assert name in QUADRATURE, f"add {name!r} to QUADRATURE (or EXEMPT) in tests/test_integrands.py"
    f = case.build(name)
    levels, transform = QUADRATURE[name](f)
    value = iterated_quadrature(f, levels, transform)
    scale = f.abs_exact if f.abs_exact is not None else abs(value)
    assert abs(value - f.exact) <= QUAD_RTOL * scale, (value, f.exact)


def _oscillatory_abs_levels(f):
    phase0 = 2 * math.pi * f.u[0] + sum(f.a) / 2  # cos(phase0 + a.(x - 1/2))
    spread = sum(f.a) / 2
    ms = range(math.floor((phase0 - spread) / math.pi) - 1, math.ceil((phase0 + spread) / math.pi) + 1)
    offsets = [math.pi / 2 + m * math.pi - phase0 for m in ms]
    return [("gl", linear_breaks(f.a, offsets, k)) for k in range(f.dim)]


@pytest.mark.parametrize("params", [{"a": 5.0}, {"a": 0.7, "u": 0.1}, {"a": [3.0, 7.5], "u": [0.2, 0.9]},
                                    {"a": [12.0, 0.4], "u": 0.65}])
def test_oscillatory_abs_exact_matches_quadrature(params):
    dim = len(params["a"]) if isinstance(params["a"], list) else 1
    f = sb.integrands.get("genz_oscillatory", dim=dim, **params)
    value = iterated_quadrature(lambda x: f(x).abs(), _oscillatory_abs_levels(f))
    assert abs(value - f.abs_exact) <= QUAD_RTOL * value
    assert f.abs_exact >= abs(f.exact) * (1 - 1e-12)


def test_pixel_lens_time_factors():
    """The 5D product scene against quadratures of its 2D and 1D slices."""
    f = sb.integrands.get("pixel_lens_time", dim=5, center=[0.3, 0.9], radius=0.5)
    lens_centre, t_half = [0.5, 0.5], 0.5

    def pixel_slice(x):
        fixed = torch.tensor(lens_centre + [t_half], dtype=x.dtype).expand(len(x), 3)
        return f(torch.cat([x, fixed], -1)) / 1.5

    def lens_slice(x):
        fixed = torch.tensor(list(f.center), dtype=x.dtype).expand(len(x), 2)
        return f(torch.cat([fixed, x, torch.full((len(x), 1), t_half, dtype=x.dtype)], -1)) / 1.5

    def time_slice(x):
        fixed = torch.tensor(list(f.center) + lens_centre, dtype=x.dtype).expand(len(x), 4)
        return f(torch.cat([fixed, x], -1))

    pixel = iterated_quadrature(pixel_slice, _disk_levels(f.center[0], f.center[1], f.radius))
    lens = iterated_quadrature(lens_slice, [("ts", sphere_breaks([0.5, 0.5], 0.5, 0)),
                                            ("mid", sphere_breaks([0.5, 0.5], 0.5, 1))])
    shutter = iterated_quadrature(time_slice, [("gl8", None)])
    assert abs(pixel * lens * shutter - f.exact) <= QUAD_RTOL * f.exact
    g = sb.integrands.get("pixel_disk", dim=2, center=[0.3, 0.9], radius=0.5)
    assert f.exact == pytest.approx(g.exact * math.pi / 4, rel=1e-15)


# ----------------------------------------------------------------------------- Monte Carlo
JITTER_CELLS = {1: 1024, 2: 32, 3: 10, 4: 6, 5: 4, 6: 3}


@pytest.mark.parametrize("name, case", cases_for("mc"))
def test_stratified_estimate_is_unbiased(name, case):
    need(case, name, "mc")
    f = case.build(name)
    warp = f.domain.default_warp
    if warp not in sb.warps.names():
        pytest.skip(f"warp {warp!r} (the {f.domain.name}'s default) is not registered yet")
    n = JITTER_CELLS.get(case.dim, 2) ** case.dim
    res = sb.run_trials(f, "jittered", dim=case.dim, n=n, trials=MC_TRIALS, seed=0)
    mean = float(res.estimates.mean())
    stderr = float(res.estimates.std()) / math.sqrt(MC_TRIALS)
    # plus the float64 rounding of n-term sums, for zero-variance cases (a constant f * weight)
    rounding = n * np.finfo(np.float64).eps * abs(f.abs_exact or f.exact)
    assert abs(mean - f.exact) <= MC_Q * stderr + rounding, (
        f"{name} {case!r}: mean {mean!r} vs exact {f.exact!r}, stderr {stderr:.3g}"
    )


# ----------------------------------------------------------------------------- corner peak
def _mp_vertex_sum(a, dps=80):
    with mpmath.workdps(dps):
        A = [mpmath.mpf(v) for v in a]
        total = mpmath.fsum((-1) ** sum(v) / (1 + mpmath.fsum(x * y for x, y in zip(A, v)))
                            for v in itertools.product((0, 1), repeat=len(A)))
        return total / (mpmath.factorial(len(A)) * mpmath.fprod(A))


def _mp_laplace(a, dps=30):
    """I = (1/d!) int_0^inf t^d e^-t prod (1 - e^(-t a_i)) / (t a_i) dt: no cancellation."""
    with mpmath.workdps(dps):
        A = [mpmath.mpf(v) for v in a]
        d = len(A)
        g = lambda t: t**d * mpmath.exp(-t) * mpmath.fprod(-mpmath.expm1(-t * v) / (t * v) for v in A)
        return mpmath.quad(g, [0, 1, d, 4 * d, mpmath.inf]) / mpmath.factorial(d)


def _naive_vertex_sum(a):
    d = len(a)
    total = sum((-1) ** sum(v) / (1.0 + sum(x * y for x, y in zip(a, v)))
                for v in itertools.product((0, 1), repeat=d))
    return total / (math.factorial(d) * math.prod(a))


CORNER_A = {
    "default": lambda d: 5.0,
    "spread": lambda d: [0.3 + 0.45 * i for i in range(d)],
    "small": lambda d: [0.05 * (1 + i / 10) for i in range(d)],
}


@pytest.mark.parametrize("kind", sorted(CORNER_A))
@pytest.mark.parametrize("dim", [8, 9, 10])
def test_corner_peak_exact_to_1e12_where_float64_sum_cancels(dim, kind):
    a = CORNER_A[kind](dim)
    f = sb.integrands.get("genz_corner_peak", dim=dim, a=a)
    reference = _mp_vertex_sum(f.a)
    error = float(abs(mpmath.mpf(f.exact) - reference) / reference)
    assert error <= 1e-12
    other = _mp_laplace(f.a)  # a different formula
    assert float(abs(other - reference) / reference) <= 1e-20
    if kind == "small":  # the float64 alternating sum loses most digits to cancellation
        naive = float(abs(mpmath.mpf(_naive_vertex_sum(f.a)) - reference) / reference)
        assert naive > 1e-12 and naive > 1e3 * max(error, 1e-17)


def test_corner_peak_laplace_fallback_matches_vertex_sum():
    a = tuple(0.3 + 0.45 * i for i in range(12))
    vertex = genz.corner_peak_integral(a, "vertex")
    laplace = genz.corner_peak_integral(a, "laplace")
    assert abs(vertex - laplace) <= 1e-12 * vertex
    a = tuple(0.1 + 0.05 * i for i in range(20))  # 2^20 grouped terms: auto takes the fallback
    f = sb.integrands.get("genz_corner_peak", dim=20, a=list(a))
    reference = _mp_laplace(a)
    assert float(abs(mpmath.mpf(f.exact) - reference) / reference) <= 1e-12


def test_corner_peak_grouped_equal_slopes_in_high_dim():
    f = sb.integrands.get("genz_corner_peak", dim=40, a=0.5)  # 41 grouped terms
    reference = _mp_laplace(f.a)
    assert float(abs(mpmath.mpf(f.exact) - reference) / reference) <= 1e-12


# ----------------------------------------------------------------------------- half-space
def test_halfspace_volume_symmetry_and_reflection():
    for normal, t in [((1.0, 2.0, 3.0), 0.4), ((0.6, -0.8), 0.1), ((1.0, 0.0, -1.0, 2.0), -0.5)]:
        f = sb.integrands.get("halfspace", dim=len(normal), normal=list(normal), offset=t)
        g = sb.integrands.get("halfspace", dim=len(normal), normal=list(normal), offset=-t)
        assert f.exact + g.exact == pytest.approx(1.0, abs=1e-15)
        flipped = sb.integrands.get("halfspace", dim=len(normal), normal=[-v for v in normal], offset=-t)
        assert flipped.exact == pytest.approx(g.exact, rel=1e-15)


def test_halfspace_corner_simplex_closed_form_in_2d_and_3d():
    """Where the plane cuts off a single corner, the region is a simplex: c^d / (d! prod w)."""
    for normal, t in [((0.6, 0.8), 0.6), ((1.0, 2.0, 2.5), 0.7), ((-1.0, 2.0, 0.5), -0.7)]:
        f = sb.integrands.get("halfspace", dim=len(normal), normal=list(normal), offset=t)
        with mpmath.workdps(40):
            w = [abs(mpmath.mpf(v)) for v in f.unit_normal]
            c = sum(w) / 2 - abs(mpmath.mpf(f.offset))
            assert 0 < c < min(w)
            corner = c ** len(w) / (mpmath.factorial(len(w)) * mpmath.fprod(w))
            expected = corner if t > 0 else 1 - corner
        assert f.exact == pytest.approx(float(expected), rel=1e-15)


def test_halfspace_refuses_too_many_vertex_terms():
    with pytest.raises(ValueError, match="offset"):
        sb.integrands.get("halfspace", dim=24, normal=[1.0 + 0.01 * i for i in range(24)], offset=0.1)
    # offset 0 needs no vertex sum; equal weights group into dim + 1 terms
    assert sb.integrands.get("halfspace", dim=24, normal=[1.0 + 0.01 * i for i in range(24)]).exact == 0.5
    assert 0 < sb.integrands.get("halfspace", dim=64, offset=0.5).exact < 0.5


# ----------------------------------------------------------------------------- scenes
def test_pixel_edge_exact_cases():
    # edge through the centre: half the pixel; axis-aligned edge: a rectangle
    edge = lambda angle, offset: sb.integrands.get("pixel_edge", dim=2, angle=angle, offset=offset)
    assert edge(0.7, 0.0).exact == pytest.approx(0.5, abs=1e-15)
    assert edge(0.0, 0.25).exact == pytest.approx(0.75, abs=1e-15)
    # diagonal normal, corner triangle: (x-1/2 + y-1/2)/sqrt2 < -sqrt2/2 + s  => x + y < s sqrt2
    s = 0.3
    f = sb.integrands.get("pixel_edge", dim=2, angle=math.pi / 4, offset=-math.sqrt(0.5) + s)
    assert f.exact == pytest.approx((s * math.sqrt(2)) ** 2 / 2, rel=1e-12)


def test_pixel_disk_exact_cases():
    assert sb.integrands.get("pixel_disk", dim=2).exact == pytest.approx(math.pi * 0.45**2, rel=1e-15)
    # centred on a corner with radius < 1: a quarter disk
    assert sb.integrands.get("pixel_disk", dim=2, center=[0.0, 0.0], radius=0.8).exact == pytest.approx(
        math.pi * 0.64 / 4, rel=1e-14)
    # centred on an edge: half disk
    assert sb.integrands.get("pixel_disk", dim=2, center=[0.5, 1.0], radius=0.3).exact == pytest.approx(
        math.pi * 0.09 / 2, rel=1e-14)


def test_disk_light_occluder_limits():
    plain = sb.integrands.get("disk_light", dim=2, radius=0.8, height=1.3)
    assert plain.exact == pytest.approx(math.pi * 0.64 / (0.64 + 1.69), rel=1e-15)
    # an occluder edge through the axis hides exactly half of the symmetric light
    light = dict(dim=2, radius=0.8, height=1.3, occluder_height=0.4)
    half = sb.integrands.get("disk_light", **light, occluder_edge=0.0)
    assert half.exact == pytest.approx(plain.exact / 2, rel=1e-13)
    assert half.smoothness == "discontinuous"
    # an occluder whose shadow misses the light changes nothing
    miss = sb.integrands.get("disk_light", **light, occluder_edge=0.3)
    assert miss.exact == plain.exact and miss.smoothness == "smooth"


def test_instance_smoothness_follows_parameters():
    assert sb.integrands.get("singular_product", dim=2, alpha=0.0).smoothness == "smooth"
    assert sb.integrands.get("singular_product", dim=2, alpha=-2.0).smoothness == "smooth"
    assert sb.integrands.get("singular_product", dim=2, alpha=0.3).smoothness == "singular"
    assert sb.integrands.get("genz_discontinuous", dim=2, u=1.0).smoothness == "smooth"
    assert sb.integrands.get("genz_discontinuous", dim=2, u=[1.0, 0.5]).smoothness == "discontinuous"


# ----------------------------------------------------------------------------- validation
BAD = [
    # (name, dim, params, exception, text the message must contain)
    ("genz_gaussian", 2, {"a": -1.0}, ValueError, "a"),
    ("genz_gaussian", 2, {"a": 0.0}, ValueError, "a"),
    ("genz_gaussian", 2, {"a": float("nan")}, ValueError, "a"),
    ("genz_gaussian", 2, {"a": [1.0, float("inf")]}, ValueError, "a[1]"),
    ("genz_gaussian", 2, {"a": [1.0, 2.0, 3.0]}, ValueError, "a"),
    ("genz_gaussian", 2, {"a": "five"}, TypeError, "a"),
    ("genz_gaussian", 2, {"a": True}, TypeError, "a"),
    ("genz_gaussian", 2, {"u": 1.5}, ValueError, "u"),
    ("genz_oscillatory", 2, {"u": [0.1, -0.1]}, ValueError, "u[1]"),
    ("genz_oscillatory", 1, {"a": float("-inf")}, ValueError, "a"),
    ("genz_product_peak", 2, {"a": [1.0]}, ValueError, "a"),
    ("genz_product_peak", 2, {"u": [0.5, None]}, TypeError, "u[1]"),
    ("genz_corner_peak", 3, {"a": -2.0}, ValueError, "a"),
    ("genz_corner_peak", 3, {"u": 0.5}, TypeError, "u"),
    ("genz_continuous", 2, {"u": 2.0}, ValueError, "u"),
    ("genz_continuous", 2, {"a": {"x": 1}}, TypeError, "a"),
    ("genz_discontinuous", 2, {"a": 0.0}, ValueError, "a"),
    ("genz_discontinuous", 0, {}, ValueError, "dim"),
    ("genz_discontinuous", 3, {"u": [0.5, 0.5]}, ValueError, "u"),
    ("ball", 2, {"radius": 0.6}, ValueError, "radius"),
    ("ball", 2, {"radius": 0.0}, ValueError, "radius"),
    ("ball", 2, {"radius": float("nan")}, ValueError, "radius"),
    ("ball", 2, {"radius": "big"}, TypeError, "radius"),
    ("halfspace", 2, {"normal": [0.0, 0.0]}, ValueError, "normal"),
    ("halfspace", 2, {"normal": [1.0, 2.0, 3.0]}, ValueError, "normal"),
    ("halfspace", 2, {"normal": [1.0, float("nan")]}, ValueError, "normal[1]"),
    ("halfspace", 2, {"normal": 1.0}, TypeError, "normal"),
    ("halfspace", 2, {"offset": float("nan")}, ValueError, "offset"),
    ("halfspace", 2, {"offset": 0.75}, ValueError, "offset"),
    ("singular_product", 2, {"alpha": 1.0}, ValueError, "alpha"),
    ("singular_product", 2, {"alpha": 1.5}, ValueError, "alpha"),
    ("singular_product", 2, {"alpha": float("-inf")}, ValueError, "alpha"),
    ("singular_product", 2, {"alpha": "half"}, TypeError, "alpha"),
    ("sum_squared", 2, {"scale": 1.0}, TypeError, "scale"),
    ("sum_exp", 1.5, {}, TypeError, "dim"),
    ("product_exp", 0, {}, ValueError, "dim"),
    ("periodic_product", 2, {"c": 1.5}, ValueError, "c"),
    ("periodic_product", 2, {"c": "big"}, TypeError, "c"),
    ("product_exp", 2, {"offset": float("nan")}, ValueError, "offset"),
    ("disk_light", 2, {"radius": 7.6e153}, ValueError, "radius"),
    ("disk_light", 2, {"height": 1e-300}, ValueError, "height"),
    ("genz_gaussian", 1, {"a": 2.2e-311}, ValueError, "a"),
    ("genz_gaussian", 1, {"a": 1e200}, ValueError, "a"),
    ("product_exp", 2, {"offset": "big"}, TypeError, "offset"),
    ("product_exp", 2, {"centered": "yes"}, TypeError, "centered"),
    ("pixel_edge", 2, {"offset": 1.0}, ValueError, "offset"),
    ("pixel_edge", 2, {"angle": float("inf")}, ValueError, "angle"),
    ("pixel_edge", 3, {}, ValueError, "dim"),
    ("pixel_disk", 2, {"center": [0.5]}, ValueError, "center"),
    ("pixel_disk", 2, {"center": [0.5, float("nan")]}, ValueError, "center[1]"),
    ("pixel_disk", 2, {"radius": 0.0}, ValueError, "radius"),
    ("pixel_disk", 2, {"radius": 2.0}, ValueError, "radius"),
    ("pixel_disk", 2, {"center": [3.0, 3.0], "radius": 0.5}, ValueError, "center"),
    ("pixel_lens_time", 5, {"radius": -1.0}, ValueError, "radius"),
    ("pixel_lens_time", 4, {}, ValueError, "dim"),
    ("image_disk", 2, {"radius": 0.0}, ValueError, "radius"),
    ("image_disk", 2, {"center": [0.5]}, ValueError, "center"),
    ("image_disk", 3, {}, ValueError, "dim"),
    ("pixel_lens_time", 5, {"center": "middle"}, TypeError, "center"),
    ("cosine_lobe", 2, {"exponent": -1.0}, ValueError, "exponent"),
    ("cosine_lobe", 2, {"exponent": float("nan")}, ValueError, "exponent"),
    ("cosine_lobe", 3, {}, ValueError, "dim"),
    ("disk_light", 2, {"radius": 0.0}, ValueError, "radius"),
    ("disk_light", 2, {"height": -1.0}, ValueError, "height"),
    ("disk_light", 2, {"radiance": float("nan")}, ValueError, "radiance"),
    ("disk_light", 2, {"occluder_height": 0.5}, ValueError, "occluder_edge"),
    ("disk_light", 2, {"occluder_edge": 0.5}, ValueError, "occluder_height"),
    ("disk_light", 2, {"occluder_height": 1.5, "occluder_edge": 0.0}, ValueError, "occluder_height"),
    ("disk_light", 2, {"occluder_height": 0.5, "occluder_edge": -5.0}, ValueError, "occluder_edge"),
    ("disk_light", 2, {"occluder_height": 0.5, "occluder_edge": float("nan")}, ValueError, "occluder_edge"),
    ("keister", 0, {}, ValueError, "dim"),
    ("sobol_g", 2, {"a": -1.0}, ValueError, "a"),
    ("sobol_g", 2, {"a": [1.0, 2.0, 3.0]}, ValueError, "a"),
    ("morokoff_caflisch", 2, {"variant": "powr"}, ValueError, "variant"),
    ("ishigami", 2, {}, ValueError, "dim"),
    ("ishigami", 3, {"a": float("nan")}, ValueError, "a"),
    ("ishigami", 3, {"b": "big"}, TypeError, "b"),
    ("asian_geometric", 4, {"s0": 0.0}, ValueError, "s0"),
    ("asian_geometric", 4, {"strike": -1.0}, ValueError, "strike"),
    ("asian_geometric", 4, {"rate": float("inf")}, ValueError, "rate"),
    ("asian_geometric", 4, {"volatility": 0.0}, ValueError, "volatility"),
    ("asian_geometric", 4, {"maturity": "1y"}, TypeError, "maturity"),
    ("asian_geometric", 4, {"construction": "bridge"}, ValueError, "construction"),
]


@pytest.mark.parametrize("name, dim, params, error, text", BAD,
                         ids=[f"{b[0]}-{'-'.join(b[2]) or 'dim'}-{i}" for i, b in enumerate(BAD)])
def test_bad_parameters_raise_naming_the_parameter(name, dim, params, error, text):
    with pytest.raises(error) as info:
        sb.integrands.get(name, dim=dim, **params)
    assert isinstance(info.value, sb.StratbenchError)
    assert text in str(info.value), str(info.value)


@pytest.mark.parametrize("name", NAMES)
def test_every_parameter_has_a_bad_value_case(name):
    params = set(sb.integrands.parameters(name)) - {"dim"}
    covered = {key for n, _, p, _, _ in BAD if n == name for key in p}
    assert params <= covered, f"add BAD cases for {sorted(params - covered)} of {name!r}"


def test_parameter_tensors_are_built_once_per_dtype_and_device():
    """Integrands ask for their parameters on every block: the tensor is cached per values,
    dtype and device (on an accelerator a fresh one would be a copy from the host)."""
    from stratbench.core.params import as_tensor

    like64 = torch.zeros(1, dtype=torch.float64)
    like32 = torch.zeros(1, dtype=torch.float32)
    first = as_tensor((0.25, 0.5), like64)
    assert as_tensor([0.25, 0.5], like64) is first
    assert as_tensor((0.25, 0.5), like32) is not first
    assert as_tensor((0.25, 0.5), like32).dtype == torch.float32
    assert torch.equal(first, torch.tensor([0.25, 0.5], dtype=torch.float64))
    assert as_tensor((0.25, 0.75), like64) is not first
    f = sb.integrands.get("genz_gaussian", dim=3)
    x = torch.rand(2, 5, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    f(x)
    assert as_tensor(f.a, x) is as_tensor(f.a, x)
