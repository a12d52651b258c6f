"""The batch engine: unbiasedness, reproducibility, budgets, callables and failures."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

import stratbench as sb
from stratbench.engine.budget import parse_bytes, trial_bytes
from stratbench.engine.work_units import plan_run
from stratbench.core.errors import InadmissibleSampleCount, NonFiniteValueError
from stratbench.core.stats import Z
from sizes import scaled


def product_exp(x):
    return torch.exp(x).prod(-1)


@pytest.mark.parametrize("name", sb.samplers.buildable())
def test_every_layout_is_unbiased(name):
    """|mean - I| <= Z * stderr over independent trials (two-sided false alarm 1e-5)."""
    dim = 3
    n = sb.samplers.get(name).round_n(64, dim)
    res = sb.run_trials(product_exp, name, dim=dim, n=n, trials=scaled(name, 400, 40), seed=3)
    exact = (math.e - 1) ** dim
    stderr = math.sqrt(res.variance / res.trials)
    assert abs(res.mean - exact) <= Z * stderr, (res.mean, exact, stderr)


@pytest.mark.parametrize("name", sb.samplers.buildable())
def test_estimates_are_bit_identical_for_any_memory_budget(name):
    dim = 3
    n = sb.samplers.get(name).round_n(scaled(name, 128, 32), dim)
    trials = scaled(name, 13, 4)  # blocks of 3 trials straddle the end either way
    layout = sb.samplers.get(name)
    one_unit = (trial_bytes(layout.chunk_points(n, dim), dim, dim, 8) + layout.key_bytes(n, dim)
                + trials * 8 * (2 + layout.chunk_count(n, dim)))
    budgets = ["1GiB", 64 * 2**20, one_unit * 3, one_unit]
    assert plan_run(layout, n, dim, trials, dim, 8, one_unit, 2).block == 1
    for f in (product_exp, lambda x: (x ** -0.3).sum(-1), lambda x: torch.cos(7 * x).prod(-1)):
        runs = [sb.run_trials(f, name, dim=dim, n=n, trials=trials, seed=5, memory_budget=b)
                for b in budgets]
        for run in runs[1:]:
            assert torch.equal(run.estimates, runs[0].estimates)


def test_same_seed_same_estimates_and_seeds_differ():
    a = sb.run_trials(product_exp, "jittered", dim=2, n=64, trials=10, seed=1)
    b = sb.run_trials(product_exp, "jittered", dim=2, n=64, trials=10, seed=1)
    c = sb.run_trials(product_exp, "jittered", dim=2, n=64, trials=10, seed=2)
    assert torch.equal(a.estimates, b.estimates)
    assert not torch.equal(a.estimates, c.estimates)


def test_trial_stream_depends_only_on_seed_and_trial():
    """A trial's points do not depend on how many trials run (so chunking cannot matter)."""
    short = sb.run_trials(product_exp, "latin_hypercube", dim=2, n=2000, trials=3, seed=9)
    long = sb.run_trials(product_exp, "latin_hypercube", dim=2, n=2000, trials=40, seed=9)
    assert torch.equal(short.estimates, long.estimates[:3])


def test_result_record():
    res = sb.run_trials("genz_gaussian", "jittered", dim=2, n=64, trials=20, seed=0)
    assert res.estimates.shape == (20,) and res.estimates.dtype == torch.float64
    assert res.seconds > 0 and res.n == 64 and res.dim == 2 and res.trials == 20


def test_any_callable_and_float32_accumulates_in_float64():
    res = sb.run_trials(lambda x: x.sum(-1) ** 2, "latin_hypercube", dim=4, n=1000, trials=50, seed=1,
                        dtype=torch.float32)
    assert res.estimates.dtype == torch.float64 and res.dtype == "float32"
    exact = 4 / 3 + 4 * 3 / 4
    assert abs(res.mean - exact) <= Z * math.sqrt(res.variance / res.trials)


def test_nan_fails_naming_integrand_trial_and_point():
    def spiky(x):
        out = x.sum(-1)
        return torch.where(x[..., 0] > 0.999, torch.nan, out)

    with pytest.raises(NonFiniteValueError, match=r"integrand spiky .* in trial \d+ at point \d+: u = \["):
        sb.run_trials(spiky, "independent", dim=2, n=4096, trials=5, seed=0)


def test_inf_fails_too():
    with pytest.raises(NonFiniteValueError, match="inf"):
        sb.run_trials(lambda x: 1 / (x[..., 0] - x[..., 0]), "jittered", dim=1, n=8, trials=2)


def test_inadmissible_n_error():
    with pytest.raises(InadmissibleSampleCount, match="nearest: 9, 16"):
        sb.run_trials(product_exp, "jittered", dim=2, n=10, trials=2)
    with pytest.raises(InadmissibleSampleCount, match="sobol needs n = 2\\^m"):
        sb.run_trials(product_exp, "sobol", dim=2, n=100, trials=2)


def test_bad_arguments_are_clear():
    with pytest.raises(TypeError, match="dim must be an int"):
        sb.run_trials(product_exp, "jittered", dim=2.5, n=16, trials=2)
    with pytest.raises(TypeError, match="n must be an int"):
        sb.run_trials(product_exp, "jittered", dim=2, n="16", trials=2)
    with pytest.raises(TypeError, match="dtype must be"):
        sb.run_trials(product_exp, "jittered", dim=2, n=16, trials=2, dtype="float16")
    with pytest.raises(ValueError, match="trials must be >= 1"):
        sb.run_trials(product_exp, "jittered", dim=2, n=16, trials=0)
    with pytest.raises(ValueError, match="memory budget"):
        sb.run_trials(product_exp, "jittered", dim=2, n=16, trials=2, memory_budget="lots")
    with pytest.raises(ValueError, match="more than the memory budget"):
        sb.run_trials(product_exp, "orthogonal_array", dim=8, n=1021**2, trials=2,
                      memory_budget="16MiB")


def test_parse_bytes():
    assert parse_bytes("256MiB") == 256 * 2**20
    assert parse_bytes("1.5 GB") == 1_500_000_000
    assert parse_bytes(1e6) == 1_000_000
    for bad in ("-3MB", "ten", 0, float("nan"), True):
        with pytest.raises((ValueError, TypeError)):
            parse_bytes(bad)


def test_api_takes_what_yaml_takes():
    """Integer-valued floats (YAML's 1e3) and dtype names are accepted, as in configs."""
    by_float = sb.run_trials(product_exp, "jittered", dim=2.0, n=1.6e1, trials=4e0, seed=1,
                             dtype="float32")
    by_int = sb.run_trials(product_exp, "jittered", dim=2, n=16, trials=4, seed=1,
                           dtype=torch.float32)
    assert torch.equal(by_float.estimates, by_int.estimates) and by_float.n == 16


def test_a_result_prints_a_summary_not_every_estimate():
    res = sb.run_trials(product_exp, "jittered", dim=2, n=16, trials=500, seed=1)
    text = repr(res)
    assert text.startswith("TrialResult(jittered on ") and "500 trials" in text
    assert "mean=" in text and "variance=" in text and len(text) < 300


_MALLOPT_PROBE = """
import ctypes, sys
calls = []
real = ctypes.CDLL
class Probe:
    def __init__(self, *args, **kwargs):
        self._lib = real(*args, **kwargs)
    def __getattr__(self, name):
        if name == "mallopt":
            calls.append(name)
        return getattr(self._lib, name)
ctypes.CDLL = Probe
import stratbench as sb
sb.run_trials("product_exp", "jittered", dim=2, n=64, trials=4, seed=0)
sb.sweep("product_exp", "sobol", dim=2, ns=[16, 64], trials=4, seed=0)
library = len(calls)
from stratbench.cli import main
main(["report", "no_such_results_dir"])  # any command but the quick list sets it first
print(library, len(calls) - library)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_library_calls_leave_the_allocator_alone_and_the_command_sets_it():
    """run_trials and sweep never call mallopt (a process-wide setting is the caller's
    choice); the stratbench command then does, at start-up (M_MMAP_THRESHOLD and
    M_TRIM_THRESHOLD), but for ``list``, which answers without importing torch."""
    out = subprocess.run([sys.executable, "-c", _MALLOPT_PROBE], capture_output=True,
                         text=True, check=True, cwd=Path(__file__).parents[1],
                         env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])})
    assert list(map(int, out.stdout.split()[-2:])) == [0, 2]
