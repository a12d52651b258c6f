"""Techniques beside layouts and warps: the registry, the engine's guarantees on every
technique, and the known variance factors reproduced within their statistical error.

Statistical assertions use z = ``Z`` (two-sided false-alarm rate ``FALSE_ALARM`` = 1e-5 each)
on a standard error: for a mean, its estimated standard error; for a ratio of two variances
of independent runs, the delta-method standard error of its logarithm,
``sqrt((k1 - 1) / R1 + (k2 - 1) / R2)`` with ``k`` each run's sample kurtosis (normal
estimates: k = 3, the chi-square result ``2 / R``).
"""

from __future__ import annotations

import math

import pytest
import torch

import stratbench as sb
from stratbench.core.errors import InadmissibleSampleCount
from stratbench.core.stats import Z
from stratbench.techniques import Technique
from stratbench.techniques.base import Part

E = math.e
#: f = e^x on [0, 1]: its variance, Cov(e^U, e^(1-U)) and Cov(e^U, U)
VAR_F = (E * E - 1) / 2 - (E - 1) ** 2
COV_ANTI = E - (E - 1) ** 2
COV_X = 1 - (E - 1) / 2
#: the closed-form factors: Var f / (Var f + Cov) and 1 / (1 - rho^2), rho^2 = Cov^2 / (Var f / 12)
ANTITHETIC_FACTOR = VAR_F / (VAR_F + COV_ANTI)
CONTROL_FACTOR = 1 / (1 - COV_X ** 2 / (VAR_F / 12))
BETA_OPTIMAL = 12 * COV_X


def exp_x(x):
    return x[..., 0].exp()


def identity_x(x):
    return x[..., 0]


def log_ratio_stderr(a, b) -> float:
    """Delta-method standard error of log(var(a) / var(b)) for independent samples."""
    def term(e):
        c = e - e.mean()
        kurtosis = float((c ** 4).mean() / (c ** 2).mean() ** 2)
        return (kurtosis - 1) / len(e)
    return math.sqrt(term(a) + term(b))


def factor_interval(plain, other):
    ratio = plain.variance / other.variance
    se = log_ratio_stderr(plain.estimates, other.estimates)
    return ratio, ratio * math.exp(-Z * se), ratio * math.exp(Z * se)


# ----------------------------------------------------------------------------- registry
def test_names_and_did_you_mean():
    assert {"plain", "antithetic", "control_variate", "mis"} <= set(sb.techniques.names())
    with pytest.raises(sb.StratbenchError, match="did you mean 'antithetic'"):
        sb.techniques.get("antithetc")
    with pytest.raises(TypeError, match="heuristc"):
        sb.techniques.get("mis", warps=["identity", "power"], heuristc="power")


def test_a_plugin_technique_runs_through_the_engine():
    """A technique written outside the package (half the points, weight 2 each, of two
    streams) registers like a layout and keeps the engine's contract."""

    class TwoHalves(Technique):
        def _parts(self, n, layout, dim):
            return [Part(n // 2, dim, layout), Part(n - n // 2, dim, layout, stream=1)]

        def _statistics(self, index, f, warp, u):
            x = warp.forward(u)
            return f(x), x

        def _combine(self, means):
            return (means[0][:, 0] + means[1][:, 0]) / 2

    sb.techniques.register("two_halves_test")(TwoHalves)
    try:
        res = sb.run_trials(exp_x, "independent", dim=1, n=64, trials=500, seed=0,
                            technique="two_halves_test")
        assert abs(res.mean - (E - 1)) <= Z * res.stderr
        assert res.technique == "two_halves_test"
    finally:
        del sb.techniques.registry._classes["two_halves_test"]


def test_plain_is_the_engine_without_a_technique_bit_for_bit():
    for layout in ("jittered", "sobol"):
        a = sb.run_trials("sum_exp", layout, dim=2, n=64, trials=6, seed=3)
        b = sb.run_trials("sum_exp", layout, dim=2, n=64, trials=6, seed=3, technique="plain")
        assert torch.equal(a.estimates, b.estimates)


def test_bad_parameters_name_the_parameter():
    with pytest.raises(ValueError, match="beta"):
        sb.techniques.get("control_variate", function="sum_exp", beta="pilott")
    with pytest.raises(ValueError, match="mean"):
        sb.techniques.get("control_variate", function=["sum_exp", "sum_squared"], mean=[1.0])
    with pytest.raises(ValueError, match="counts"):
        sb.techniques.get("mis", warps=["identity", "power"], counts=[1, 0])
    with pytest.raises(ValueError, match="warps"):
        sb.techniques.get("mis", warps=["identity"])
    with pytest.raises(ValueError, match="warp"):
        sb.run_trials(exp_x, "independent", dim=1, n=8, trials=2, warp="power",
                      technique=sb.techniques.get("mis", warps=["identity", "power"]))
    with pytest.raises(ValueError, match="mean is needed"):
        sb.run_trials(exp_x, "independent", dim=1, n=8, trials=2,
                      technique=sb.techniques.get("control_variate", function=identity_x))


# ----------------------------------------------------------------------------- admissible n
def test_antithetic_needs_an_even_n_whose_half_the_layout_admits():
    anti = sb.techniques.get("antithetic")
    with pytest.raises(InadmissibleSampleCount, match=r"nearest: 32, 50") as info:
        sb.run_trials(exp_x, "jittered", dim=2, n=46, trials=2, technique=anti)
    assert info.value.nearest == [32, 50]  # 2 x 16 and 2 x 25 (jittered: M^2)
    with pytest.raises(InadmissibleSampleCount, match="n = 2 m"):
        sb.run_trials(exp_x, "sobol", dim=2, n=63, trials=2, technique=anti)
    assert anti.round_n(1000, sb.samplers.get("sobol"), 2) == 1024


def test_pilot_and_mis_counts_are_admissible_counts():
    sobol = sb.samplers.get("sobol")
    pilot = sb.techniques.get("control_variate", function="sum_exp", beta="pilot", pilot=64)
    assert pilot.admits(1024 + 64, sobol, 1) and not pilot.admits(1024, sobol, 1)
    assert pilot.nearest(1024, sobol, 1) == [576, 1088]
    mis = sb.techniques.get("mis", warps=["identity", "power"], counts=[1, 3])
    with pytest.raises(InadmissibleSampleCount, match="nearest: none"):
        mis.parts(1024, sobol, 1)  # n/4 and 3n/4 are never both powers of 2
    assert [p.n for p in mis.parts(1024, sb.samplers.get("independent"), 1)] == [256, 768]
    assert [p.n for p in sb.techniques.get("mis", warps=["identity", "power"])
            .parts(1024, sobol, 1)] == [512, 512]


# ----------------------------------------------------------------------------- engine contract
TECHNIQUES = {
    "antithetic": dict(),
    "control_variate": dict(function="sum_exp", beta="same"),
    "control_variate_pilot": dict(function=["sum_exp", "sum_squared"], beta="pilot", pilot=16),
    "mis": dict(warps=["identity", {"name": "power", "alpha": 0.3}]),
    "mis_one_sample": dict(warps=["identity", {"name": "power", "alpha": 0.3}],
                           heuristic="power", one_sample=True),
}


def _technique(key):
    return sb.techniques.get(key.removesuffix("_pilot").removesuffix("_one_sample"),
                             **TECHNIQUES[key])


@pytest.mark.parametrize("key", TECHNIQUES)
def test_estimates_do_not_depend_on_chunks_or_shards(key):
    """A trial's estimate is a function of (seed, trial): the same for any memory budget
    (one chunk or many) and for trial ranges run apart."""
    technique = _technique(key)
    layout = sb.samplers.get("independent")
    small = technique.round_n(256, layout, 2)
    runs = [sb.run_trials("product_exp", layout, dim=2, n=small, trials=13, seed=4,
                          technique=technique, memory_budget=b) for b in ("1GiB", "64KiB")]
    assert runs[0].block > runs[1].block
    assert torch.equal(runs[0].estimates, runs[1].estimates)
    tail = sb.run_trials("product_exp", layout, dim=2, n=small, trials=4, seed=4,
                         technique=technique, first_trial=9)
    assert torch.equal(tail.estimates, runs[0].estimates[9:])
    # a set cut into chunks (2^17 points each in dim 2) against the same trials in blocks
    big = technique.round_n(2 ** 18 + 4, layout, 2)
    chunked = sb.run_trials("product_exp", layout, dim=2, n=big, trials=2, seed=4,
                            technique=technique)
    assert chunked.chunks > 1
    alone = [sb.run_trials("product_exp", layout, dim=2, n=big, trials=1, seed=4,
                           technique=technique, first_trial=t).estimates for t in range(2)]
    assert torch.equal(torch.cat(alone), chunked.estimates)


@pytest.mark.parametrize("key", TECHNIQUES)
@pytest.mark.parametrize("layout", ["jittered", "sobol"])
def test_every_technique_is_unbiased(key, layout):
    technique = _technique(key)
    n = technique.round_n(256, sb.samplers.get(layout), 2)
    res = sb.run_trials("product_exp", layout, dim=2, n=n, trials=400, seed=11,
                        technique=technique)
    assert abs(res.mean - (E - 1) ** 2) <= Z * res.stderr, (res.mean, res.stderr)


# ----------------------------------------------------------------------------- known factors
TRIALS, N = 4000, 64


def _factor_runs():
    plain = sb.run_trials(exp_x, "independent", dim=1, n=N, trials=TRIALS, seed=1)
    anti = sb.run_trials(exp_x, "independent", dim=1, n=N, trials=TRIALS, seed=2,
                         technique="antithetic")
    control = sb.run_trials(exp_x, "independent", dim=1, n=N, trials=TRIALS, seed=3,
                            technique=sb.techniques.get("control_variate", function=identity_x,
                                                        mean=0.5, beta=BETA_OPTIMAL))
    return plain, anti, control


def test_closed_forms():
    assert ANTITHETIC_FACTOR == pytest.approx(30.931, abs=5e-4)
    assert CONTROL_FACTOR == pytest.approx(61.427, abs=5e-4)


def test_antithetic_and_control_variate_factors_on_exp():
    """e^x on [0, 1], independent points: antithetic 30.93x, control x with beta* 61.43x."""
    plain, anti, control = _factor_runs()
    for run, closed in ((anti, ANTITHETIC_FACTOR), (control, CONTROL_FACTOR)):
        ratio, low, high = factor_interval(plain, run)
        assert low <= closed <= high, (run.technique, ratio, low, high, closed)
    # the plain variance itself against Var f / n
    ratio, low, high = factor_interval(plain, plain)
    se = log_ratio_stderr(plain.estimates, plain.estimates) / math.sqrt(2)
    assert abs(math.log(plain.variance * N / VAR_F)) <= Z * se


def test_the_factor_check_can_fail(monkeypatch):
    """A broken antithetic that pairs each point with itself (factor 1/2) is rejected."""
    from stratbench.techniques import antithetic

    monkeypatch.setattr(antithetic, "reflect", lambda u: u)
    plain = sb.run_trials(exp_x, "independent", dim=1, n=N, trials=TRIALS, seed=1)
    broken = sb.run_trials(exp_x, "independent", dim=1, n=N, trials=TRIALS, seed=2,
                           technique="antithetic")
    _, low, high = factor_interval(plain, broken)
    assert not low <= ANTITHETIC_FACTOR <= high and high < 1


def test_pilot_beta_is_unbiased_and_same_beta_is_close():
    cv = dict(function=identity_x, mean=0.5)
    pilot = sb.run_trials(exp_x, "independent", dim=1, n=32 + 32, trials=5000, seed=5,
                          technique=sb.techniques.get("control_variate", beta="pilot",
                                                      pilot=32, **cv))
    assert abs(pilot.mean - (E - 1)) <= Z * pilot.stderr
    # several controls at once: g = x and x^2 (least squares) beat g = x alone
    two = sb.run_trials(exp_x, "independent", dim=1, n=256, trials=2000, seed=6,
                        technique=sb.techniques.get(
                            "control_variate", function=[identity_x, lambda x: x[..., 0] ** 2],
                            mean=[0.5, 1 / 3], beta="same"))
    one = sb.run_trials(exp_x, "independent", dim=1, n=256, trials=2000, seed=7,
                        technique=sb.techniques.get("control_variate", beta="same", **cv))
    _, low, _ = factor_interval(one, two)
    assert low > 1
    assert abs(two.mean - (E - 1)) <= Z * two.stderr + 1e-6  # bias O(1/n), far below 1e-6


# ----------------------------------------------------------------------------- MIS
MIS_WARPS = [{"name": "power", "alpha": -2.0}, {"name": "power", "alpha": 0.5}]


def veach(x):
    """3 x^2 + x^(-1/2) / 2: the sum of the two warps' densities, integral 2."""
    return 3 * x[..., 0] ** 2 + 0.5 * x[..., 0] ** -0.5


@pytest.mark.parametrize("one_sample", [False, True])
def test_balance_heuristic_is_exact_where_f_is_the_sum_of_the_densities(one_sample):
    """With equal counts f / (p1/2 + p2/2) = 2 at every point: zero variance."""
    mis = sb.techniques.get("mis", warps=MIS_WARPS, one_sample=one_sample)
    res = sb.run_trials(veach, "jittered", dim=1, n=64, trials=20, seed=0, technique=mis)
    torch.testing.assert_close(res.estimates, torch.full((20,), 2.0, dtype=torch.float64),
                               rtol=1e-13, atol=0)


def test_power_heuristic_and_unequal_counts_are_unbiased():
    for params in (dict(heuristic="power"), dict(counts=[1, 3]),
                   dict(heuristic="power", one_sample=True, counts=[3, 1])):
        mis = sb.techniques.get("mis", warps=MIS_WARPS, **params)
        res = sb.run_trials(veach, "independent", dim=1, n=256, trials=500, seed=2,
                            technique=mis)
        assert abs(res.mean - 2.0) <= Z * res.stderr, (params, res.mean, res.stderr)


def test_balance_beats_each_warp_alone():
    """Veach's example: power(alpha=-2) alone has infinite variance (f/p ~ x^(-5/2)/6 with
    density 3x^2: the second moment diverges), power(alpha=0.5) a finite one; the balance
    heuristic (zero variance here, see above) with the power heuristic beats both."""
    alone = sb.run_trials(veach, "independent", dim=1, n=256, trials=500, seed=3,
                          warp=sb.warps.get("power", alpha=0.5))
    power = sb.run_trials(veach, "independent", dim=1, n=256, trials=500, seed=4,
                          technique=sb.techniques.get("mis", warps=MIS_WARPS, heuristic="power"))
    _, low, _ = factor_interval(alone, power)
    assert low > 1


# ----------------------------------------------------------------------------- reflection
def _net_counts(points, m_bits):
    """Points per elementary interval of every shape 2^-a x 2^-(m-a) in 2D, (shapes, cells)."""
    counts = []
    for a in range(m_bits + 1):
        i = (points[..., 0] * 2 ** a).floor().long()
        j = (points[..., 1] * 2 ** (m_bits - a)).floor().long()
        cell = i * 2 ** (m_bits - a) + j
        counts.append(torch.stack([torch.bincount(c, minlength=2 ** m_bits) for c in cell]))
    return torch.stack(counts)


def test_reflection_of_a_net_is_a_net_but_the_union_is_not_always_a_finer_one():
    pts = sb.samplers.get("sobol", scramble="owen").sample(
        64, 2, trials=8, generator=torch.Generator().manual_seed(0))
    reflected = 1 - pts
    assert bool((_net_counts(pts, 6) == 1).all())
    assert bool((_net_counts(reflected, 6) == 1).all())  # still a (0, 6, 2)-net
    union = _net_counts(torch.cat([pts, reflected], 1), 7)
    is_net = (union == 1).flatten(2).all(-1).all(0)  # per trial
    assert not bool(is_net.all())  # some unions are not (0, 7, 2)-nets


# ----------------------------------------------------------------------------- Asian option
def test_bridge_and_pca_beat_the_standard_construction_under_sobol():
    runs = {c: sb.run_trials(sb.integrands.get("asian_geometric", dim=16, construction=c),
                             "sobol", dim=16, n=1024, trials=64, seed=0)
            for c in ("standard", "brownian_bridge", "pca")}
    for construction in ("brownian_bridge", "pca"):
        _, low, _ = factor_interval(runs["standard"], runs[construction])
        assert low > 2, (construction, low)
        assert abs(runs[construction].mean - runs[construction].exact) <= \
            Z * runs[construction].stderr


# ----------------------------------------------------------------------------- configs
def test_config_techniques_cross_with_layouts_and_keep_plain_cells_as_they_were():
    from stratbench.experiment.cells import expand_cells
    from stratbench.experiment.config import parse_config
    from stratbench.experiment.rows import run_cell

    base = {"name": "t", "trials": 4, "dims": [2], "ns": {"min": 60, "max": 250, "count": 2},
            "integrands": ["sum_exp"], "layouts": ["independent", "sobol"]}
    plain_only = parse_config(base)
    crossed = parse_config({**base, "techniques": ["plain", "antithetic",
                                                   {"name": "control_variate", "label": "cv",
                                                    "function": "sum_squared"}]})
    before = expand_cells(plain_only)
    after = expand_cells(crossed)
    assert len(after) == 3 * len(before)
    plain = [c for c in after if c.plain]
    assert [c.id for c in plain] == [c.id for c in before]  # ids and seeds as without techniques
    assert [c.seed(0) for c in plain] == [c.seed(0) for c in before]
    anti = [c for c in after if c.technique.key == "antithetic"]
    assert {c.n for c in anti if c.layout.name == "sobol"} == {64, 256}
    assert all(c.n % 2 == 0 for c in anti)
    assert len({c.id for c in after}) == len(after)
    row = run_cell(next(c for c in after if c.technique.key == "cv"), crossed)
    assert row["technique"] == "control_variate" and row["technique_label"] == "cv"
    assert "techniques" not in plain_only.to_dict()
    assert parse_config(crossed.to_dict()) == crossed


def test_same_point_beta_has_the_leading_order_bias_of_a_regression_estimator():
    """beta from the trial's own points: bias = -E[eps (g - mu)^2] / (n Var g) + O(1/n^2),
    eps = f - I - beta* (g - mu) (for e^x and g = x: -8.6e-4 at n = 64, the O(1/n^2) part
    some 1e-5); the pilot's beta, independent of the points, has none."""
    beta = BETA_OPTIMAL
    import numpy as np

    # E[eps (x - 1/2)^2] by Gauss-Legendre (exact to rounding for this smooth integrand)
    nodes, weights = np.polynomial.legendre.leggauss(40)
    x = (nodes + 1) / 2
    eps = np.exp(x) - (E - 1) - beta * (x - 0.5)
    leading = -float((weights / 2 * eps * (x - 0.5) ** 2).sum()) * 12 / N
    same = sb.run_trials(exp_x, "independent", dim=1, n=N, trials=10000, seed=4,
                         technique=sb.techniques.get("control_variate", function=identity_x,
                                                     mean=0.5, beta="same"))
    assert abs(same.mean - (E - 1) - leading) <= Z * same.stderr, (same.mean - (E - 1), leading)
    assert abs(leading) > 2 * Z * same.stderr  # the bias is there to be found


def test_mis_takes_warp_objects_and_names():
    warps = [sb.warps.get("power", alpha=-2.0), "identity"]
    mis = sb.techniques.get("mis", warps=warps, heuristic="balance")
    res = sb.run_trials(veach, "sobol", dim=1, n=256, trials=200, seed=0, technique=mis)
    assert abs(res.mean - 2.0) <= Z * res.stderr


def test_sweep_takes_a_technique_and_its_admissible_counts():
    """A sweep with a technique rounds each n to the counts the technique admits on the layout
    and each row is the engine's run of that technique at that n's stream."""
    from stratbench.core.streams import derive_seed
    frame = sb.sweep("genz_gaussian", "jittered", dim=2, ns=[16, 64], trials=20, seed=3,
                     technique="antithetic", diagnose_tails=False)
    antithetic = sb.techniques.get("antithetic")
    for n, variance in zip(frame["n"], frame["variance"]):
        assert antithetic.admits(n, sb.samplers.get("jittered"), 2)
        run = sb.run_trials("genz_gaussian", "jittered", dim=2, n=n, trials=20,
                            seed=derive_seed(3, n), technique=antithetic)
        assert variance == pytest.approx(float(run.estimates.var()), rel=1e-12)
