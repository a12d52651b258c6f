"""The QMCPy adapters both ways, with the real library (skipped where the ``qmcpy`` extra is
not installed): a layout as a QMCPy discrete distribution, and QMCPy's distributions as the
``qmcpy`` layout through the conformance checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

qmcpy = pytest.importorskip("qmcpy", reason="the qmcpy extra is not installed "
                                            "(pip install 'stratbench[qmcpy]')")

import stratbench as sb  # noqa: E402
from stratbench.adapters import qmcpy_distribution  # noqa: E402
from stratbench.core.stats import FALSE_ALARM, student_t_isf  # noqa: E402
from stratbench.testing import check_sampler  # noqa: E402


def test_the_distribution_draws_the_runs_trials():
    dist = qmcpy_distribution("jittered", 2, seed=5, replications=3)
    x = dist(64)
    assert x.shape == (3, 64, 2)
    assert np.array_equal(x, sb.samplers.get("jittered").sample_range(64, 2, 0, 64, seed=5,
                                                                      trials=3).numpy())
    assert qmcpy_distribution("sobol", 2, seed=5)(16).shape == (16, 2)
    tail = qmcpy_distribution("sobol", 2, seed=5)(n_min=16, n_max=32)
    assert np.array_equal(tail, qmcpy_distribution("sobol", 2, seed=5)(32)[16:])


def test_keister_through_qmcpy_covers_the_exact_value():
    """16 replications of a 1024-point scrambled Sobol' set on QMCPy's Keister integrand: the
    t interval of their mean covers the exact value at the suite's false-alarm rate."""
    dim, reps = 3, 16
    keister = qmcpy.Keister(qmcpy_distribution("sobol", dim, seed=2, replications=reps))
    estimates = keister.f(keister.discrete_distrib(1024)).mean(axis=-1)
    exact = keister.get_exact_value(dim) if hasattr(keister, "get_exact_value") else \
        keister.exact_integ(dim)
    bound = student_t_isf(FALSE_ALARM / 2, reps - 1) * estimates.std(ddof=1) / math.sqrt(reps)
    assert 0 < bound and abs(estimates.mean() - exact) <= bound


def test_a_qmcpy_stopping_criterion_runs_on_a_layout():
    keister = qmcpy.Keister(qmcpy_distribution("sobol", 3, seed=1, replications=16))
    solution, data = qmcpy.CubQMCRepStudentT(keister, abs_tol=1e-2).integrate()
    assert data.comb_bound_low <= solution <= data.comb_bound_high


CONTRACT = ["shape_dtype_open_cube", "determinism", "own_generator", "stream_consistency",
            "admissible_n", "theory"]


@pytest.mark.parametrize("distribution", ["Lattice", "Halton", "IIDStdUniform"])
def test_every_qmcpy_distribution_passes_the_contract(distribution):
    """The default (DigitalNetB2) runs the whole suite in tests/test_samplers.py."""
    report = check_sampler(sb.samplers.get("qmcpy", distribution=distribution),
                           checks=CONTRACT)
    assert report.passed == CONTRACT


def test_the_qmcpy_layout_validates_its_options():
    with pytest.raises(sb.StratbenchValueError, match="distribution"):
        sb.samplers.get("qmcpy", distribution="Sobol")
    with pytest.raises(sb.StratbenchTypeError, match="did you mean 'randomize'"):
        sb.samplers.get("qmcpy", randomise="LMS DS")
    with pytest.raises(sb.StratbenchTypeError, match="set by the layout"):
        sb.samplers.get("qmcpy", seed=1)
    owen = sb.samplers.get("qmcpy", randomize="NUS")  # another scramble: no twin, no strata
    assert owen.strata(64, 2) == [] and "declared_stratification" in owen.exemptions
