"""Convergence slopes against THEORY.md, each at a two-sided false-alarm rate of 1e-4.

The interval of every fit is a 99.99% interval (weighted least squares on log variance, the
weights from the fourth-moment standard errors, widened by the residual scatter when the
points do not follow a line), so each test has a false-alarm rate of at most 1e-4 when the
theory holds over the fitted range of N.
"""

from __future__ import annotations

import pytest

import stratbench as sb
from stratbench.selfcheck import CASES, measure
from stratbench.testing import ConvergenceAssertionError, assert_convergence

SEED_HALVING = {1: 1.26, 2: 1.41, 3: 1.52, 4: 1.59, 5: 1.64, 6: 1.68}


@pytest.mark.parametrize("case", CASES, ids=[c.label for c in CASES])
def test_slope_matches_theory(case):
    row = measure(case)
    assert row["passed"], (
        f"{case.label}: slope {row['slope']:.3f} CI [{row['ci_low']:.3f}, {row['ci_high']:.3f}], "
        f"expected {row['expected']}\n{row['table'][['n', 'variance', 'variance_stderr']]}"
    )


@pytest.mark.parametrize("dim", range(1, 7))
def test_halving_factors_reproduce_the_seed_table(dim):
    assert round(sb.halving_factor(sb.expected_slope("jittered", "smooth", dim)), 2) == SEED_HALVING[dim]
    assert sb.halving_factor(sb.expected_slope("independent", "smooth", dim)) == 2.0


def test_assertion_fails_readably_on_a_wrong_expectation():
    with pytest.raises(ConvergenceAssertionError, match=r"fitted slope -?\d\.\d+ .* expected -3\.0000 \(slower\)") as err:
        assert_convergence(lambda x: x.exp().prod(-1), "independent", dim=2, ns=[16, 64, 256, 1024],
                           trials=100, expected=-3.0)
    assert "variance" in str(err.value) and len(err.value.table) == 4


def test_assertion_accepts_a_user_sampler():
    import torch

    class MyStrata(sb.samplers.Sampler):
        """A user's own layout: one uniform point in each of n equal intervals of [0, 1)."""

        max_dim = 1

        def _sample(self, n, dim, trials, generator):
            cells = torch.arange(n, dtype=torch.float64).view(1, n, 1)
            return (cells + torch.rand(trials, n, 1, generator=generator, dtype=torch.float64)) / n

    fit = assert_convergence(lambda x: torch.exp(x[..., 0]), MyStrata(), dim=1,
                             ns=[16, 64, 256, 1024], trials=100, expected=-3.0)
    assert fit.n_max == 1024
