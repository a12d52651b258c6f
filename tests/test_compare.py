"""``stratbench compare``: a plugin layout written in a tmp folder runs beside the baselines of
a suite, and the leaderboard ranks every layout within each smoothness class and dim."""

from __future__ import annotations

import pandas as pd
import pytest
import yaml

from stratbench import compare
from stratbench.cli import main
from stratbench.report import plots
from test_plugins import TOY

#: the toy plugin under a name of its own (a name registers once per process)
COMPARED = TOY.replace("toy_rows", "compared_rows")


@pytest.fixture()
def quick_subset(tmp_path):
    """The quick suite cut to two baselines, dim 2 and three n (its integrands kept: one per
    smoothness class), so the test runs in seconds."""
    suite = yaml.safe_load(compare.SUITES["quick"].read_text())
    suite.update(dims=[2], ns=[64, 128, 256], trials=16,
                 layouts=[{"name": "independent"}, {"name": "sobol"}])
    path = tmp_path / "suite.yaml"
    path.write_text(yaml.safe_dump(suite))
    return path


def test_compare_a_plugin_layout_writes_a_leaderboard(tmp_path, quick_subset, monkeypatch,
                                                      capsys):
    (tmp_path / "compared_layouts.py").write_text(COMPARED)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(plots, "write_plots", lambda *args, **kwargs: ([], "no plots"))
    assert main(["compare", "compared_rows", "--plugin", "compared_layouts.py", "--suite",
                 str(quick_subset), "--out", "out", "--quiet"]) == 0
    board = pd.read_csv(tmp_path / "out" / "leaderboard.csv")
    groups = board.groupby(["smoothness", "dim"])
    assert set(board["smoothness"]) == {"smooth", "discontinuous", "singular"}
    for _, group in groups:
        assert sorted(group["layout"]) == ["compared_rows", "independent", "sobol"]
        # ranks order n x variance, 1 the smallest
        ordered = group.sort_values("rank")
        assert list(ordered["rank"]) == [1, 2, 3]
        assert ordered["n_variance"].is_monotonic_increasing
        fitted = group.dropna(subset=["slope"])
        assert len(fitted) >= 2, group  # a layout may have no fit where its variance is 0
        assert ((fitted["ci_low"] <= fitted["slope"]) & (fitted["slope"] <= fitted["ci_high"])).all()
    assert board.loc[board["layout"] == "compared_rows", "yours"].all()
    assert not board.loc[board["layout"] != "compared_rows", "yours"].any()
    markdown = (tmp_path / "out" / "leaderboard.md").read_text()
    assert "**compared_rows**" in markdown and "## smooth: product_exp, dim 2" in markdown
    # the stored config names the plugin by absolute path: it runs again from anywhere
    manifest = (tmp_path / "out" / "manifest.json").read_text()
    assert str(tmp_path / "compared_layouts.py") in manifest
    assert "leaderboard" in capsys.readouterr().out


def test_compare_refuses_a_baseline_name_and_an_unknown_suite(tmp_path):
    with pytest.raises(compare.UsageError, match="baseline of the suite already"):
        compare.suite_config("quick", ["sobol"])
    with pytest.raises(compare.UsageError, match="looked for"):
        compare.suite_config(str(tmp_path / "nope.yaml"), ["x"])
    entry = compare.suite_config("quick", ["sobol:scramble=owen,label=owen"])["layouts"][-1]
    assert entry == {"name": "sobol", "scramble": "owen", "label": "owen"}


def test_the_shipped_suites_hold_the_baselines_and_every_class():
    for path in compare.SUITES.values():
        suite = yaml.safe_load(path.read_text())
        names = {entry["name"] for entry in suite["layouts"]}
        assert {"independent", "jittered", "latin_hypercube", "sobol", "halton", "lattice",
                "pmj02"} <= names
        assert min(suite["dims"]) == 2 and len(suite["integrands"]) >= 3
