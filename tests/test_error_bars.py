"""Error bars: replicate intervals, their measured coverage, integration to a tolerance, the
cells' interval and coverage columns, and assert_coverage.

Statistical checks use fixed seeds and tolerances of Z standard errors (core.stats: a 1e-5
two-sided false-alarm rate per check); one-sided coverage calls use the rule of
stratbench.analysis.coverage (1e-5 one-sided).
"""

from __future__ import annotations

import math

import pandas as pd
import pytest
import torch
from scipy import stats

import stratbench as sb
from stratbench.analysis.coverage import block_coverage, coverage_limit
from stratbench.analysis.integrate import first_within, next_n
from stratbench.analysis.intervals import (bootstrap_t_intervals, mean_interval, t_intervals,
                                           t_quantile)
from stratbench.core.errors import StratbenchValueError
from stratbench.core.stats import Z
from stratbench.report import style
from stratbench.testing import CoverageAssertionError, assert_coverage


def test_t_intervals_are_scipys():
    values = torch.randn(7, 6, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    center, half = t_intervals(values, 0.9)
    for row, c, h in zip(values.numpy(), center, half):
        low, high = stats.t.interval(0.9, len(row) - 1, loc=row.mean(), scale=stats.sem(row))
        assert float(c - h) == pytest.approx(low, rel=1e-12)
        assert float(c + h) == pytest.approx(high, rel=1e-12)
    low, high = mean_interval(values[0], 0.9)
    assert (low, high) == pytest.approx((float(center[0] - half[0]), float(center[0] + half[0])))
    assert t_quantile(0.95, 10) == pytest.approx(stats.t.isf(0.025, 9), rel=1e-12)


def test_plain_monte_carlo_t_intervals_cover_at_the_nominal_level():
    # independent points on a smooth integrand: each replicate is a mean of 64 iid values, so
    # with R = 30 the t interval is accurate; the count of covering blocks is binomial
    level, repeats = 0.95, 2000
    ci = sb.coverage("genz_gaussian", "independent", dim=2, n=64, replicates=30,
                     repeats=repeats, level=level, seed=5)
    nominal = math.sqrt(level * (1 - level) / repeats)
    assert ci.nominal_stderr == pytest.approx(nominal)
    assert abs(ci.coverage - level) <= Z * nominal, ci
    assert ci.stderr == pytest.approx(math.sqrt(ci.coverage * (1 - ci.coverage) / repeats))


def test_intervals_shrunk_by_two_are_caught():
    # the same replicates pulled halfway to their block's mean: each interval half as wide
    estimates = sb.run_trials("genz_gaussian", "independent", dim=2, n=64, trials=30 * 1000,
                              seed=6).estimates
    exact = sb.integrands.get("genz_gaussian", dim=2).exact
    blocks = estimates.reshape(-1, 30)
    shrunk = (blocks.mean(1, keepdim=True) + (blocks - blocks.mean(1, keepdim=True)) / 2).reshape(-1)
    honest = block_coverage(estimates, exact, 30, 0.95)
    broken = block_coverage(shrunk, exact, 30, 0.95)
    assert honest.coverage >= coverage_limit(0.95, honest.blocks)
    assert broken.coverage < coverage_limit(0.95, broken.blocks)  # about P(|T_29| < 1.02) = 0.68
    assert broken.half_width == pytest.approx(honest.half_width / 2)


def test_assert_coverage_passes_an_honest_layout_and_names_a_biased_one():
    assert_coverage("genz_gaussian", "jittered", dim=2, n=64, replicates=10, repeats=400,
                    at_least=0.93, seed=2)
    f = sb.integrands.get("genz_gaussian", dim=2)
    offset = 1e-2  # a constant offset: 2 of jittered's standard errors at R = 10
    with pytest.raises(CoverageAssertionError) as caught:
        assert_coverage(lambda x: f(x) + offset, "jittered", dim=2, n=64, replicates=10,
                        repeats=400, at_least=0.93, seed=2, exact=f.exact)
    message = str(caught.value)
    for part in ("jittered", "n 64", "R 10", "coverage 0.", " ± ", "at least 0.93"):
        assert part in message, message
    assert caught.value.result.coverage < coverage_limit(0.93, 400)


def test_bootstrap_t_is_equivariant_and_reproducible():
    values = torch.randn(50, 10, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    low, high = bootstrap_t_intervals(values, 0.95, torch.Generator().manual_seed(9))
    low2, high2 = bootstrap_t_intervals(3 * values + 7, 0.95, torch.Generator().manual_seed(9))
    torch.testing.assert_close(low2, 3 * low + 7)
    torch.testing.assert_close(high2, 3 * high + 7)
    again = bootstrap_t_intervals(values, 0.95, torch.Generator().manual_seed(9))
    assert torch.equal(again[0], low) and torch.equal(again[1], high)
    center = values.mean(1)
    assert bool(((low < center) & (center < high)).all())  # T* = 0 lies inside its quantiles
    with pytest.raises(StratbenchValueError, match="resamples"):
        bootstrap_t_intervals(values, 0.95, torch.Generator(), resamples=10)


def test_coverage_needs_an_exact_value_and_a_valid_interval():
    with pytest.raises(StratbenchValueError, match="exact"):
        sb.coverage(lambda x: x.sum(-1), "independent", dim=2, n=16, replicates=5, repeats=4)
    with pytest.raises(StratbenchValueError, match="did you mean 'bootstrap_t'"):
        sb.coverage("genz_gaussian", "independent", dim=2, n=16, replicates=5, repeats=4,
                    interval="bootstrap")
    with pytest.raises(StratbenchValueError, match="level"):
        sb.coverage("genz_gaussian", "independent", dim=2, n=16, replicates=5, repeats=4,
                    level=1.0)


def test_integrate_stops_at_the_tolerance_or_says_it_did_not():
    r = sb.integrate("genz_gaussian", "sobol", dim=2, abs_tol=1e-5, seed=0)
    assert r.converged and r.half_width <= 1e-5
    assert r.ci_low == pytest.approx(r.estimate - r.half_width)
    assert [s.n for s in r.steps] == [64 * 2**k for k in range(len(r.steps))]
    assert r.evaluations == sum(s.n for s in r.steps) * r.replicates and r.seconds > 0
    assert all(s.half_width > 1e-5 for s in r.steps[:-1])
    looser = sb.integrate("genz_gaussian", "sobol", dim=2, abs_tol=1e-3, seed=0)
    assert looser.steps == r.steps[:len(looser.steps)]  # a stage's stream ignores the tolerance
    assert first_within(r.steps, abs_tol=1e-3) == len(looser.steps) - 1
    capped = sb.integrate("genz_gaussian", "independent", dim=2, abs_tol=1e-6, max_n=1024)
    assert not capped.converged and capped.n == 1024 and capped.half_width > 1e-6
    assert "NOT converged" in repr(capped)
    relative = sb.integrate("genz_gaussian", "jittered", dim=2, rel_tol=1e-3, seed=1)
    assert relative.converged and relative.half_width <= 1e-3 * abs(relative.estimate)
    with pytest.raises(StratbenchValueError, match="abs_tol"):
        sb.integrate("genz_gaussian", "sobol", dim=2)


def test_next_n_is_the_layouts_next_admissible_count():
    jittered = sb.samplers.get("jittered")
    assert next_n(jittered, 64, 2) == 144 and jittered.admits(144, 2)
    assert next_n(sb.samplers.get("sobol"), 64, 3) == 128
    assert next_n(sb.samplers.get("independent"), 100, 3) == 200


def _experiment(tmp_path, **changes):
    config = {"name": "bars", "seed": 4, "trials": 60, "dims": [2], "ns": [16, 64],
              "integrands": [{"name": "genz_gaussian"}],
              "layouts": [{"name": "independent"}, {"name": "sobol"}],
              "coverage": {"replicates": [5, 30]}}
    config.update(changes)
    return sb.run_experiment(config, tmp_path / "bars"), tmp_path / "bars"


def test_cells_carry_their_interval_and_coverage_and_the_report_shows_them(tmp_path):
    run, out = _experiment(tmp_path, confidence=0.9)
    cells = run.cells
    assert {"ci_low", "ci_high", "ci_flag", "coverage_r5", "coverage_r5_stderr",
            "half_width_r30", "coverage_r30_blocks"} <= set(cells)
    assert (cells["coverage_r5_blocks"] == 12).all() and (cells["coverage_r30_blocks"] == 2).all()
    assert (cells["ci_low"] < cells["mean"]).all() and (cells["mean"] < cells["ci_high"]).all()
    half = cells["ci_high"] - cells["mean"]
    expected = stats.t.isf(0.05, 59) * cells["stderr"]
    assert list(half) == pytest.approx(list(expected), rel=1e-9)
    for p, m, se in zip(cells["coverage_r5"], cells["coverage_r5_blocks"],
                        cells["coverage_r5_stderr"]):
        assert (p * m) == pytest.approx(round(p * m)) and se == pytest.approx(
            math.sqrt(p * (1 - p) / m))
    stored = pd.read_csv(out / "cells.csv")
    assert list(stored["coverage_r5"]) == pytest.approx(list(cells["coverage_r5"]))
    text = (out / "report.md").read_text()
    assert "## Error bars" in text and "### Coverage of 95% Student-t" in text
    assert "| R = 5 | R = 30 |" in text
    assert (out / "plots" / "coverage_genz_gaussian.png").exists() == style.available()


def test_coverage_keys_are_validated_by_key_path(tmp_path):
    base = {"name": "bars", "trials": 20, "dims": [2], "ns": [16],
            "integrands": ["genz_gaussian"], "layouts": ["independent"]}
    cases = [({"coverage": {"replicates": [5, 40]}}, "coverage.replicates[1]"),
             ({"coverage": {"replicates": [1]}}, "coverage.replicates[0]"),
             ({"coverage": {"replicates": [5], "interval": "boot"}}, "coverage.interval"),
             ({"coverage": {"replicate": [5]}}, "coverage.replicate"),
             ({"confidence": 1.5}, "confidence")]
    for change, path in cases:
        with pytest.raises(sb.ConfigError) as caught:
            sb.load_config({**base, **change})
        assert path in str(caught.value), (change, str(caught.value))
