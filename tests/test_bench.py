"""Smoke tests of ``stratbench bench`` at tiny sizes: tables, fits, report, config.

No timing assertions: speed is measured by the bench itself (``results/bench/``), not by tests.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from stratbench.core.stats import Z

from stratbench.bench import add_arguments, run
from stratbench.bench import settings as bench_config
from stratbench.bench import efficiency, growth, memory, point_cost, precision, throughput
from stratbench.bench._measurement import interleaved, paired
from stratbench.bench.part import Check, Context, Part
from stratbench.bench.summary import PARTS, build_report, load
from stratbench.cli import main as cli_main
from stratbench.core.errors import ConfigError
from stratbench.core.files import atomic_write_text
from stratbench.core.strict_yaml import read_yaml


def main(argv):
    """``stratbench bench ARGS``: the CLI's exit status."""
    return cli_main(["bench", *argv])

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def quick():
    return bench_config.quick(bench_config.load())


@pytest.fixture(scope="module")
def bench_dir(tmp_path_factory):
    """One quick run of every part but the memory subprocess (tested on its own)."""
    out = tmp_path_factory.mktemp("bench")
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["--quick", "--no-memory", "--quiet", "--out", str(out),
                              "--config", str(ROOT / "configs" / "bench.yaml")])
    assert run(args) == 0
    return out


def _stored(bench_dir, name):
    return load(bench_dir)[name]


def _finite_positive(series) -> bool:
    values = np.asarray(series, dtype=float)
    return bool(np.all(np.isfinite(values)) and np.all(values > 0))


# --- config -------------------------------------------------------------------------------

def test_the_committed_config_states_every_key_and_a_config_overrides_some(monkeypatch, tmp_path):
    full = read_yaml(ROOT / "configs" / "bench.yaml")
    assert bench_config.BenchConfig.model_validate(full) == bench_config.load()
    changed = bench_config.load({"growth": {"n": 64}, "efficiency": {"by_dim": {"repeats": 5}},
                                 "throughput": {"variants": {"owen": {"name": "sobol"}}}})
    assert changed.growth.n == 64 and changed.growth.dims == full["growth"]["dims"]
    assert changed.efficiency.by_dim.repeats == 5 and changed.efficiency.by_dim.threshold == 1.05
    assert list(changed.throughput.variants) == ["owen"]  # a value replaced, not merged
    monkeypatch.setattr(bench_config, "SHIPPED", tmp_path / "absent.yaml")  # not a checkout
    assert bench_config.load(full) == bench_config.BenchConfig.model_validate(full)
    del full["growth"]["dim"]
    with pytest.raises(ConfigError, match="growth.dim: required key is missing"):
        bench_config.load(full)


@pytest.mark.parametrize("data, key", [
    ({"throughput": {"n": 64, "sizes": 3}}, "throughput.sizes"),
    ({"colour": "red"}, "colour"),
    ({"efficiency": {"by_dim": {"dimz": [1, 2]}}}, "efficiency.by_dim.dimz"),
])
def test_config_rejects_unknown_keys(data, key):
    with pytest.raises(ConfigError) as info:
        bench_config.load(data)
    assert f"{key}: unknown key" in str(info.value)


def test_config_rejects_unknown_layouts_and_short_sweeps():
    with pytest.raises(ConfigError, match="growth.layouts.*jitered"):
        bench_config.load({"growth": {"layouts": ["jitered"]}})
    with pytest.raises(ConfigError, match="growth.ns"):
        bench_config.load({"growth": {"ns": [64, 128]}})
    with pytest.raises(ConfigError, match="throughput.n"):
        bench_config.load({"throughput": {"n": 0}})


def test_config_file_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("throughput: {n: 64, sizes: 3}\n")
    assert main(["--config", str(bad), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    with pytest.raises(ConfigError, match="parts"):
        run(argparse.Namespace(config=None, out=str(tmp_path / "o"), parts="speed",
                               no_memory=True, quick=True, threads=None, quiet=True,
                               device="cpu"))
    with pytest.raises(ConfigError, match="threads"):
        bench_config.load({"threads": True})
    assert bench_config.load({"throughput": {"n": 1e3}}).throughput.n == 1000


# --- parts --------------------------------------------------------------------------------

def test_throughput_table(bench_dir, quick):
    table = pd.read_csv(bench_dir / "throughput.csv")
    assert list(table.columns) == throughput.COLUMNS
    layouts = set(table.loc[table["kind"] == "engine", "layout"])
    assert layouts == set(quick.throughput.layouts) | set(quick.throughput.variants)
    for case in ("torch:rand", "torch:naive", "numpy:plain", "numpy:jittered",
                 "scipy:LatinHypercube", "scipy:Sobol", "scipy:Halton"):
        assert case in set(table["case"])
    for column in ("seconds", "points_per_s", "coords_per_s", "vs_engine_independent"):
        assert _finite_positive(table[column]), column
    with_peer = table[table["peer"].notna() & (table["kind"] == "engine")]
    assert set(with_peer["layout"]) == set(throughput.PEERS) | {
        label for label, entry in quick.throughput.variants.items()
        if entry["name"] in throughput.PEER_OF_LAYOUT}
    assert {"torch:SobolEngine", "tiny:independent", "tiny:sobol"} <= set(table["case"])
    assert {f"engine:{label}" for label in quick.throughput.variants} <= set(table["case"])
    assert _finite_positive(with_peer["vs_peer"])
    assert math.isfinite(throughput._ratio(table, "engine:independent", "torch:rand"))


def test_growth_tables_have_exponents(bench_dir, quick):
    points = pd.read_csv(bench_dir / "growth_points.csv")
    fits = pd.read_csv(bench_dir / "growth.csv")
    assert list(points.columns) == growth.POINT_COLUMNS
    assert list(fits.columns) == growth.FIT_COLUMNS
    assert _finite_positive(points["seconds"]) and _finite_positive(points["fitted_seconds"])
    assert len(fits) == 3 * len(quick.growth.layouts)
    assert set(fits["axis"]) == set(growth.AXES)
    assert np.all(np.isfinite(fits["exponent"])) and np.all(np.isfinite(fits["ci_low"]))
    assert np.all(fits["ci_low"] <= fits["exponent"]) and np.all(fits["exponent"] <= fits["ci_high"])


def test_growth_flag_rule():
    xs = np.array([1024, 2048, 4096, 8192, 16384], dtype=float)
    wobble = np.array([1.0, 1.01, 0.99, 1.0, 1.01])
    points = pd.DataFrame({
        "layout": ["linear"] * 5 + ["quadratic"] * 5, "axis": ["n"] * 10,
        "value": np.concatenate([xs, xs]),
        "fitted_seconds": np.concatenate([1e-6 * xs * wobble, 1e-9 * xs**1.5 * wobble]),
    })
    fits = growth._fit(points, margin=0.15).set_index("layout")
    assert fits.loc["linear", "exponent"] == pytest.approx(1.0, abs=0.02)
    assert not fits.loc["linear", "flagged"]
    assert fits.loc["quadratic", "exponent"] == pytest.approx(1.5, abs=0.02)
    assert fits.loc["quadratic", "flagged"]


def test_precision_tables(bench_dir, quick):
    speed = pd.read_csv(bench_dir / "precision.csv")
    accuracy = pd.read_csv(bench_dir / "precision_accuracy.csv")
    assert list(speed.columns) == precision.SPEED_COLUMNS
    assert list(accuracy.columns) == precision.ACCURACY_COLUMNS
    assert _finite_positive(speed[["seconds_float64", "seconds_float32", "speedup"]].to_numpy())
    assert len(accuracy) == len(quick.precision.accuracy_layouts) * quick.precision.accuracy_trials
    # float32 draws its own uniforms: the two estimates differ by their statistical error
    assert np.all(np.abs(accuracy["z"]) <= Z)
    assert _finite_positive(accuracy["relative_error_float64"])


def test_families_table_and_targets(bench_dir, quick):
    table = pd.read_csv(bench_dir / "families.csv")
    cbc = table[table["case"] == "lattice fast CBC"].iloc[0]
    assert cbc["n"] == 2**quick.families.cbc_log2_n and cbc["seconds"] > 0
    poisson = table[table["case"] == "poisson_disk vs scipy PoissonDisk"].iloc[0]
    assert poisson["ratio"] > 0 and poisson["n"] == quick.families.poisson_n
    acceptance = table[table["case"] == "poisson_disk acceptance"]
    assert list(acceptance["n"]) == quick.families.acceptance_ns
    assert (acceptance["candidates_per_point"] >= 1).all()
    report = (bench_dir / "report.md").read_text()
    assert "## Layout families with their own costs" in report
    assert "lattice fast CBC, n = 256, 4 components [s]" in report
    assert "poisson_disk / scipy PoissonDisk per set" in report


def test_memory_subprocess(tmp_path, quick):
    cfg = quick.memory.model_copy(update={"n": 256, "trials": 8})
    report = memory.MEMORY.measure(cfg, Context())["memory.json"]
    assert report["max_rss_bytes"] >= report["max_rss_before_run_bytes"] > 0
    assert report["peak_bytes"] > 0 and report["peak_gib"] == report["peak_bytes"] / 2**30
    assert report["seconds"] > 0 and report["pass"] in (True, False)
    assert report["coordinates"] == 256 * quick.memory.dim * 8


def test_efficiency_tables_and_plot(bench_dir, quick):
    table = pd.read_csv(bench_dir / "efficiency.csv")
    for column in ("mse", "seconds_per_trial", "efficiency"):
        assert column in table.columns
        assert _finite_positive(table[column]), column
    assert set(table["sampler"]) == set(quick.efficiency.layouts)
    fits = pd.read_csv(bench_dir / "efficiency_fits.csv")
    assert list(fits.columns) == efficiency.FIT_COLUMNS
    ratios = pd.read_csv(bench_dir / "efficiency_by_dim.csv")
    assert list(ratios.columns) == efficiency.BY_DIM_COLUMNS
    assert set(ratios["dim"]) == set(quick.efficiency.by_dim.dims)
    fitted = ratios["efficiency_ratio"].notna()  # NaN: times too close to fit (a loaded machine)
    assert fitted.any() and _finite_positive(ratios.loc[fitted, "efficiency_ratio"])
    assert ratios.loc[~fitted, "pays"].isna().all()
    pytest.importorskip("matplotlib")
    assert (bench_dir / "error_vs_time.png").stat().st_size > 0


def test_by_dim_ratio_at_matched_time():
    t = np.array([1e-4, 1e-3, 1e-2])
    points = pd.DataFrame({
        "sampler": ["jittered"] * 3 + ["independent"] * 3, "dim": [5] * 6,
        "seconds_per_trial": np.concatenate([t, t]),
        "mse": np.concatenate([2e-9 / t**1.5, 1e-6 / t]),
    })
    ratios = efficiency._by_dim_ratios(points, [1e-3], threshold=1.05)
    row = ratios.iloc[0]
    assert row["efficiency_ratio"] == pytest.approx((1e-6 / 1e-3) / (2e-9 / 1e-3**1.5))
    assert not row["extrapolated"] and row["pays"]
    assert efficiency._stops_paying(ratios, 1e-3) is None
    points.loc[points["sampler"] == "jittered", "mse"] *= 1e6
    assert efficiency._stops_paying(efficiency._by_dim_ratios(points, [1e-3], 1.05), 1e-3) == 5


def test_by_dim_ratio_needs_times_that_grow_and_survives_far_extrapolation():
    """Times within a factor 2 are overhead: no fit, NaN ratio, ``pays`` empty. Steep fits far
    outside their range give a ratio from logs (inf here), not a division by an MSE of 0."""
    t = np.array([1e-4, 1.2e-4, 1.4e-4])
    points = pd.DataFrame({
        "sampler": ["jittered"] * 3 + ["independent"] * 3, "dim": [1] * 6,
        "seconds_per_trial": np.concatenate([t, t * 100 ** np.arange(3)]),
        "mse": np.concatenate([1e-6 * (t / 1e-4) ** -400, 1e-6 / t]),
    })
    row = efficiency._by_dim_ratios(points, [1e-2], threshold=1.05).iloc[0]
    assert math.isnan(row["efficiency_ratio"]) and row["extrapolated"] and row["pays"] is None
    points.loc[points["sampler"] == "jittered", "seconds_per_trial"] = t * 2.0 ** np.arange(3)
    points.loc[points["sampler"] == "jittered", "mse"] = 1e-6 * 2.0 ** (-400.0 * np.arange(3))
    row = efficiency._by_dim_ratios(points, [1e-1], threshold=1.05).iloc[0]
    assert row["efficiency_ratio"] == math.inf and row["extrapolated"] and row["pays"]


# --- report and files ---------------------------------------------------------------------

def test_tolerance_table_costs_rise_as_the_tolerance_tightens(bench_dir, quick):
    table = _stored(bench_dir, "tolerance.csv")
    cfg = quick.tolerance
    assert len(table) == len(cfg.integrands) * len(cfg.layouts) * len(cfg.tolerances)
    assert ((0 <= table["reached"]) & (table["reached"] <= cfg.runs)).all()
    reached = table[table["reached"] > 0]
    assert ((reached["covered"] <= reached["reached"]) & (reached["n"] <= cfg.max_n)).all()
    for _, rows in table.groupby(["integrand", "layout"]):
        rows = rows.sort_values("abs_tol", ascending=False)
        # a run meets a looser tolerance no later than a tighter one
        assert list(rows["reached"]) == sorted(rows["reached"], reverse=True)
    assert "## Integration to a tolerance" in (bench_dir / "report.md").read_text()


def test_report_and_manifest(bench_dir):
    text = (bench_dir / "report.md").read_text()
    for heading in ("## Targets", "## Engine throughput", "## Cost growth",
                    "## float32 against float64", "## Speed against error",
                    "Where stratification stops paying", "## Discrepancy against scipy.stats.qmc"):
        assert heading in text
    manifest = json.loads((bench_dir / "manifest.json").read_text())
    for key in ("torch", "numpy", "scipy", "torch_threads", "machine", "date", "config"):
        assert manifest[key] is not None
    assert set(manifest["parts"]) == {"throughput", "generation", "point_cost", "growth",
                                      "precision", "efficiency", "discrepancy", "families",
                                      "tolerance", "set_cost"}
    stored, limits = load(bench_dir), manifest["config"]["targets"]
    checks = [c for part in PARTS.values() if part.targets for c in part.targets(stored, limits)]
    assert checks and all(c.passed in (True, False, None) for c in checks)
    assert sum("| pass |" in line or "| **miss** |" in line
               for line in text.splitlines()) == sum(c.passed is not None for c in checks)
    assert not list(bench_dir.glob(".*.tmp"))  # no temporary files left behind


def test_discrepancy_part_times_both_and_agrees_with_scipy(bench_dir):
    table = pd.read_csv(bench_dir / "discrepancy.csv")
    assert set(table["kind"]) == {"l2_star", "centered", "wrap_around", "mixture"}
    assert _finite_positive(table["vs_scipy"]) and _finite_positive(table["seconds_per_set"])
    assert (table["max_relative_difference"] <= 1e-10).all()


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path, monkeypatch):
    path = tmp_path / "report.md"
    atomic_write_text(path, "old")

    def broken(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError):
        atomic_write_text(path, "new")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]


def test_interleaved_runs_every_case_each_repeat():
    calls = []
    times = interleaved({"a": lambda: calls.append("a"), "b": lambda: calls.append("b")},
                        repeats=3, warmup=1)
    assert {k: len(v) for k, v in times.items()} == {"a": 3, "b": 3}
    assert calls.count("a") == calls.count("b") == 4


def test_paired_ratios_come_from_adjacent_runs():
    calls = []
    cases = {"a": lambda: calls.append("a"), "b": lambda: calls.append("b"),
             "c": lambda: calls.append("c")}
    times, ratios = paired(cases, [("a", "b"), ("c", "b")], repeats=4, warmup=0)
    assert {k: len(v) for k, v in ratios.items()} == {("a", "b"): 4, ("c", "b"): 4}
    assert len(times["b"]) == 8 and len(times["a"]) == 4
    assert all(r > 0 for values in ratios.values() for r in values)
    pairs = [tuple(calls[i:i + 2]) for i in range(0, len(calls), 2)]
    assert all(set(p) in ({"a", "b"}, {"c", "b"}) for p in pairs)


def test_point_cost_table_and_plot(bench_dir, quick):
    table = pd.read_csv(bench_dir / "point_cost.csv")
    assert list(table.columns) == point_cost.COLUMNS
    assert set(table["layout"].dropna()) == set(quick.point_cost.layouts)
    assert (table["case"] == point_cost.RNG).sum() == len(quick.point_cost.ns)
    assert _finite_positive(table[["ns_per_point", "rng_ns_per_point", "vs_rng"]].to_numpy())
    assert (bench_dir / "point_cost.png").stat().st_size > 0
    assert "## Cost of one point" in (bench_dir / "report.md").read_text()


def test_streaming_subprocess_and_thread_scaling(quick):
    cfg = quick.streaming.model_copy(update={"layouts": ["jittered", "latin_hypercube"],
                                             "n": 2**18})
    tables = memory.STREAMING.measure(cfg, Context(say=lambda message: None))
    big, scaling = tables["streaming.csv"], tables["thread_scaling.csv"]
    assert list(big.columns) == memory.COLUMNS and len(big) == 2
    assert bool(big["pass_memory"].all()) and bool(big["pass_error"].all())
    assert (big["chunks"] > 1).all()
    assert sorted(scaling["threads"]) == [1, cfg.scaling_threads]
    assert _finite_positive(scaling[["seconds", "speedup"]].to_numpy())


# --- device -------------------------------------------------------------------------------

def test_a_device_runs_the_engine_parts_only_and_is_checked_first(tmp_path, capsys):
    """``--device cuda``: the parts that measure the CPU (host memory, subprocesses, peers)
    are refused by name; an unusable device is refused by name (exit 2, nothing written)."""
    import torch

    out = tmp_path / "o"
    assert main(["--device", "cuda", "--parts", "memory,throughput", "--out", str(out),
                 "--quiet"]) == 2
    assert "memory: these parts measure the CPU" in capsys.readouterr().err
    assert main(["--device", "no_such_device", "--out", str(out), "--quiet"]) == 2
    assert "--device" in capsys.readouterr().err
    if not torch.cuda.is_available():
        assert main(["--device", "cuda", "--parts", "throughput", "--out", str(out),
                     "--quiet", "--quick"]) == 2
        assert "not usable" in capsys.readouterr().err
    assert not out.exists()


def test_the_device_path_of_the_bench_runs_on_the_cpu(tmp_path):
    """``--device cpu`` through the device code (generators, draws and synchronization on the
    named device): the tables are written and the manifest names the device."""
    out = tmp_path / "cpu"
    assert main(["--device", "cpu", "--quick", "--quiet", "--parts", "throughput,precision",
                 "--out", str(out), "--config", str(ROOT / "configs" / "bench.yaml")]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["device"] == "cpu" and manifest["device_name"]
    table = pd.read_csv(out / "throughput.csv")
    assert {"torch:rand", "engine:independent"} <= set(table["case"])
    assert "- device: cpu" in (out / "report.md").read_text()


def test_a_device_writes_beside_the_cpu_bench_by_default(monkeypatch, tmp_path):
    """Without ``--out``, ``--device cuda`` writes ``results/bench-cuda/`` (the CPU's tables
    stay where they are)."""
    import dataclasses

    import torch

    import stratbench.bench as bench

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(bench, "_parts", lambda args: (torch.device("meta"), ["throughput"]))
    monkeypatch.setitem(bench.PARTS, "throughput", dataclasses.replace(
        bench.PARTS["throughput"], measure=lambda section, context: {}))
    assert main(["--device", "meta", "--quiet", "--quick"]) == 0
    assert (Path("results") / "bench-meta" / "manifest.json").exists()
    assert not (Path("results") / "bench").exists()


# --- the shared part shape -----------------------------------------------------------------

def test_a_check_passes_misses_or_is_not_measured():
    assert Check("a", 0.4, "<=", 0.5).passed is True
    assert Check("a", 0.6, "<=", 0.5).passed is False
    assert Check("a", 1.5, "<", 1.5).passed is False
    assert Check("a", float("nan"), ">=", 1.4).passed is None
    assert Check("a", None, ">=", 1.4).passed is None
    assert Check("a", 2.0, ">=", 1.4, "faster").rule == ">= 1.4 (faster)"


def test_a_section_switches_its_part_or_its_figures_off(tmp_path):
    import types

    part = Part("x", "X", ("x.json", "x.png"), lambda section, context: {
        "x.json": {"a": 1}, "x.png": lambda: 1 / 0}, ())  # the figure is never drawn
    part.run(types.SimpleNamespace(enabled=False), Context(), tmp_path)
    assert not list(tmp_path.iterdir())
    part.run(types.SimpleNamespace(plot=False), Context(), tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]


def test_the_report_is_rebuilt_from_the_stored_files_alone(bench_dir):
    """Every part with files has its section; rebuilding gives the same text."""
    text = (bench_dir / "report.md").read_text()
    assert build_report(load(bench_dir)) == text
    for part in PARTS.values():
        if any((bench_dir / name).exists() for name in part.files):
            assert f"## {part.heading}" in text, part.name
    assert build_report({}).startswith("# stratbench bench")


def test_the_committed_results_render_to_the_committed_report():
    """Every stored table in ``results/bench`` (cluster.json included) is read by the current
    parts, and ``report.md`` is what they render."""
    committed = ROOT / "results" / "bench"
    text = build_report(load(committed))
    assert text == (committed / "report.md").read_text(encoding="utf-8")
    assert all(f"## {part.heading}" in text for part in PARTS.values())
