"""The scipy adapters both ways, with the real library: a layout as a
``scipy.stats.qmc.QMCEngine`` (discrepancy, scale, qmc_quad take it) and any scipy engine as
the ``scipy`` layout, run through the conformance suite."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from scipy.integrate import qmc_quad
from scipy.stats import qmc

import stratbench as sb
from stratbench.adapters import scipy_engine
from stratbench.core.errors import InadmissibleSampleCount, StratbenchTypeError
from stratbench.core.stats import FALSE_ALARM, normal_isf, student_t_isf
from stratbench.testing import check_sampler

#: float64 rounding, absolute: each discrepancy is a difference of means of kernel terms of
#: size at most 1.5^d (d = 3 here), summed in different orders by scipy and stratbench
ROUNDING = 1e-12


@pytest.mark.parametrize("name", ["jittered", "sobol", "latin_hypercube"])
def test_discrepancy_through_scipy_equals_stratbenchs(name):
    engine = scipy_engine(name, 3, seed=7)
    assert isinstance(engine, qmc.QMCEngine)
    x = engine.random(64)
    ours = sb.samplers.get(name).sample_range(64, 3, 0, 64, seed=7)[0]
    assert np.array_equal(x, ours.numpy())  # trial 0 of seed 7, as a run draws it
    for method, kind in (("L2-star", "l2_star"), ("CD", "centered"), ("WD", "wrap_around")):
        theirs = qmc.discrepancy(x, method=method)
        assert math.isclose(theirs, float(sb.quality.discrepancy(ours, kind)),
                            rel_tol=0.0, abs_tol=ROUNDING), method


def test_random_reset_and_fast_forward_follow_the_trials():
    engine = scipy_engine("jittered", 2, seed=3)
    first, second = engine.random(16), engine.random(16)
    assert engine.num_generated == 32 and engine.trial == 2
    assert not np.array_equal(first, second)  # each call a fresh randomized set
    engine.reset()
    assert np.array_equal(engine.random(16), first) and engine.trial == 1
    engine.reset().fast_forward(16)  # = random(16) thrown away
    assert np.array_equal(engine.random(16), second)
    assert engine.random(0).shape == (0, 2)


def test_inadmissible_n_and_bad_arguments_are_refused():
    with pytest.raises(InadmissibleSampleCount, match="nearest: 8, 16"):
        scipy_engine("sobol", 2, seed=0).random(10)
    with pytest.raises(InadmissibleSampleCount):
        scipy_engine("sobol", 2, seed=0).fast_forward(10)
    with pytest.raises(StratbenchTypeError, match="seed"):
        scipy_engine("sobol", 2, seed=-1)
    with pytest.raises(sb.UnknownNameError, match="did you mean 'sobol'"):
        scipy_engine("sobl", 2)


def test_scale_maps_the_sets_onto_the_box():
    x = scipy_engine("jittered", 2, seed=1).random(64)
    box = qmc.scale(x, [-1.0, 2.0], [1.0, 6.0])
    assert np.allclose(qmc.scale(box, [-1.0, 2.0], [1.0, 6.0], reverse=True), x)
    assert (box[:, 0] > -1).all() and (box[:, 1] < 6).all()


def test_qmc_quad_estimate_covers_the_integral():
    """qmc_quad rebuilds the engine per estimate (``_init_quad``, spawned seeds): its
    estimates are independent sets, so the t interval of its standard error covers the exact
    integral of prod exp(x) at the suite's false-alarm rate."""
    dim, estimates = 3, 16
    exact = (math.e - 1.0) ** dim
    result = qmc_quad(lambda x: np.exp(x).prod(axis=0), np.zeros(dim), np.ones(dim),
                      n_points=64, n_estimates=estimates, qrng=scipy_engine("sobol", dim, seed=2))
    assert result.standard_error > 0
    bound = student_t_isf(FALSE_ALARM / 2, estimates - 1) * result.standard_error
    assert abs(result.integral - exact) <= bound


def test_qmc_quad_standard_error_shrinks_with_a_better_layout():
    """Scrambled Sobol' beats independent points on a smooth f by far more than the noise of
    16 estimates' standard errors (their ratio's log has sd about 1/sqrt(2 * 15) each)."""
    f = lambda x: np.exp(x).prod(axis=0)  # noqa: E731
    errors = {name: qmc_quad(f, np.zeros(2), np.ones(2), n_points=256, n_estimates=16,
                             qrng=scipy_engine(name, 2, seed=4)).standard_error
              for name in ("independent", "sobol")}
    noise = normal_isf(FALSE_ALARM) * math.sqrt(2 / 30)
    assert math.log(errors["independent"] / errors["sobol"]) > noise


#: the exact contract checks, each well under a second on these engines
CONTRACT = ["shape_dtype_open_cube", "determinism", "own_generator", "stream_consistency",
            "admissible_n", "theory"]
#: engine -> (params, checks run here). The default engine (Sobol, scrambled) runs the whole
#: suite in tests/test_samplers.py, as every registered layout does; the statistical battery
#: on the others costs 15-40 s each (a fresh scipy engine per set), so they run the contract
#: and, for Halton, the trial-independence test. PoissonDisk: declared_stratification is
#: exempt (a minimum distance, no partition); its shape check draws dims up to 8, where
#: scipy's dart throwing takes about 30 s, so it runs the checks that draw in low dims.
ENGINES = {
    "Halton": ({"engine": "Halton"}, CONTRACT + ["trial_independence"]),
    "LatinHypercube strength 2": ({"engine": "LatinHypercube", "strength": 2}, CONTRACT),
    "PoissonDisk": ({"engine": "PoissonDisk"},
                    ["determinism", "own_generator", "admissible_n", "theory"]),
    "Sobol unscrambled": ({"engine": "Sobol", "scramble": False}, CONTRACT),
}


@pytest.mark.parametrize("engine", list(ENGINES))
def test_every_scipy_engine_passes_the_conformance_suite(engine):
    """Each engine passes the checks of :data:`ENGINES` (its exemptions are its twin's:
    unscrambled Sobol' is exempt from the randomized checks)."""
    params, checks = ENGINES[engine]
    report = check_sampler(sb.samplers.get("scipy", **params), checks=checks)
    assert report.passed and set(report.passed) | set(report.exempt) == set(checks)


def test_the_scipy_layout_draws_each_trial_from_its_own_stream():
    layout = sb.samplers.get("scipy", engine="Halton")
    both = layout.sample_range(32, 2, 0, 32, seed=9, trials=2)
    alone = layout.sample_range(32, 2, 0, 32, seed=9, first_trial=1)
    assert torch.equal(both[1], alone[0]) and not torch.equal(both[0], both[1])


def test_the_scipy_layout_validates_engine_and_options():
    with pytest.raises(sb.StratbenchValueError, match="engine"):
        sb.samplers.get("scipy", engine="Sobl")
    with pytest.raises(StratbenchTypeError, match="did you mean 'scramble'"):
        sb.samplers.get("scipy", engine="Sobol", scrambel=False)
    with pytest.raises(StratbenchTypeError, match="set by the layout"):
        sb.samplers.get("scipy", engine="Sobol", rng=0)
    with pytest.raises(sb.StratbenchValueError, match="rejects"):
        sb.samplers.get("scipy", engine="LatinHypercube", strength=5)
