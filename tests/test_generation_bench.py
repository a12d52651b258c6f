"""The bench's generation part at tiny sizes: its tables, targets and report section.

No timing assertions: the figures are the bench's own (``results/bench/``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from stratbench.bench import generation
from stratbench.bench import settings as bench_config
from stratbench.bench._measurement import grouped
from stratbench.bench.part import Context
from stratbench.bench.summary import build_report, load


@pytest.fixture(scope="module")
def quick_out(tmp_path_factory):
    cfg = bench_config.quick(bench_config.load())
    out = tmp_path_factory.mktemp("generation")
    generation.PART.run(cfg.generation, Context(seed=3, say=lambda _: None), out)
    return cfg.generation, out


def test_every_layout_both_dtypes_beside_both_bounds(quick_out):
    cfg, out = quick_out
    table = pd.read_csv(out / generation.FILE)
    assert list(table.columns) == generation.COLUMNS
    layouts = table[table["kind"] == "layout"]
    assert set(layouts["case"]) == set(cfg.layouts) | set(cfg.variants)
    assert set(zip(layouts["case"], layouts["dtype"])) == {
        (case, bits) for case in set(layouts["case"]) for bits in cfg.dtypes}
    assert {generation.FILL, generation.RAND} <= set(table["case"])
    for column in ("ns_per_coordinate", "vs_write", "vs_rng"):
        values = layouts[column].to_numpy(dtype=float)
        assert np.all(np.isfinite(values) & (values > 0)), column
    assert (layouts["ns_min"] <= layouts["ns_max"]).all()
    float32 = layouts[layouts["dtype"] == "float32"]
    assert np.all(float32["float32_speedup"] > 0)
    peers = table[table["kind"] == "peer"]
    assert {"scipy:Sobol", "torch:SobolEngine"} <= set(peers["case"])
    assert np.all(peers["peer_vs_ours"] > 0) and peers["peer_of"].notna().all()


def test_the_breakdown_has_every_stage_per_layout(quick_out):
    cfg, out = quick_out
    table = pd.read_csv(out / generation.BREAKDOWN)
    assert list(table.columns) == generation.BREAKDOWN_COLUMNS
    assert set(table["layout"]) == set(cfg.layouts) | set(cfg.variants)
    for stage in ("streams", "keys", "generation", "integrand", "reduction", "fresh_memory"):
        assert (table[f"{stage}_ms"] >= 0).all(), stage
    assert (table["engine_ms"] > 0).all() and (table["units"] >= 1).all()


def test_targets_and_section_come_from_the_stored_files(quick_out):
    _, out = quick_out
    stored = load(out)
    limits = bench_config.load().targets.model_dump()
    checks = generation.PART.targets(stored, limits)
    assert any(c.target.startswith("forming sobol_none (float64)") for c in checks)
    assert any("float32 speedup forming jittered" == c.target and c.limit == 1.3
               for c in checks)
    text = build_report(stored)
    assert "## Forming points against memory" in text and "bound:fill_" in text


def test_grouped_ratios_come_from_one_run_of_each_member():
    calls = []
    cases = {name: (lambda name=name: calls.append(name)) for name in "abc"}
    times, ratios = grouped(cases, [(("a", "b", "c"), [("a", "b"), ("a", "c")])], repeats=3,
                            warmup=0)
    assert {k: len(v) for k, v in times.items()} == {"a": 3, "b": 3, "c": 3}
    assert {k: len(v) for k, v in ratios.items()} == {("a", "b"): 3, ("a", "c"): 3}
    assert calls == ["a", "b", "c", "c", "b", "a", "a", "b", "c"]
