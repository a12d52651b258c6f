"""Reports render stored data only: the pixel picture per layout, plot style, verdicts at the
slope confidence, log factors, heavy-tailed errors, one table writer, references."""

from __future__ import annotations

import ast
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from scipy import stats

import stratbench as sb
from stratbench.analysis import group_fits as report_fits
from stratbench.analysis.group_fits import LOG_FACTOR_VERDICT, finite_n_slope
from stratbench.analysis.moments import kurtosis_z
from stratbench.bench import efficiency
from stratbench.bench.summary import build_report
from stratbench.core.errors import StratbenchValueError
from stratbench.core.stats import SLOPE_CONFIDENCE, Z
from stratbench.experiment import pictures, store
from stratbench.report import markdown, plots, style
from stratbench.core import markdown_table as core_tables
from stratbench.report.formatting import frame_table
from stratbench.samplers.base import Sampler

PACKAGE = Path(sb.__file__).resolve().parent
mpl = pytest.importorskip("matplotlib")

#: a layout whose admissible n in 2D excludes 16^2 = 256 (multiples of 9: 252, 261)
GRID3 = {"name": "grid", "strata": 3, "label": "grid3"}


def small(**changes) -> dict:
    config = {"name": "small", "seed": 5, "trials": 20, "dims": [2],
              "ns": {"min": 16, "max": 256, "count": 3},
              "integrands": [{"name": "product_exp"}],
              "layouts": [{"name": "independent"}, GRID3, {"name": "sobol"}]}
    config.update(changes)
    return config


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "small"
    return sb.run_experiment(small(), out), out


def _copy(out: Path, folder: Path, names=("cells.csv", "manifest.json")) -> Path:
    folder.mkdir()
    for name in names:
        (folder / name).write_bytes((out / name).read_bytes())
    return folder


# --------------------------------------------------------------------- the pixel picture

def test_pixels_are_stored_for_exactly_the_configs_layouts(stored):
    run, out = stored
    pixels = json.loads((out / store.PIXELS_JSON).read_text())
    assert [p["layout"] for p in pixels["panels"]] == [e.key for e in run.experiment.layouts]
    panels = {p["layout"]: p for p in pixels["panels"]}
    target = pixels["n_target"]
    assert target == pixels["m"] ** 2
    grid = sb.samplers.get("grid", strata=3)
    assert panels["grid3"]["n"] == grid.round_n(target, 2) != target
    assert "nearest" in panels["grid3"]["note"]
    for label in ("independent", "sobol"):
        assert panels[label]["n"] == target and panels[label]["note"] is None
    for panel in pixels["panels"]:
        points = np.asarray(panel["points"])
        assert points.shape == (panel["n"], 2)
        assert ((points > 0) & (points < 1)).all()
        black = float(pictures.black_fraction(torch.tensor(points)[None], pixels["m"])[0])
        assert black == panel["black_first"]
    # a (0, m, 2)-net in base 2 puts one point in each 16 x 16 square: no pixel is black
    assert panels["sobol"]["black_mean"] == 0.0


class _OnlyThreeDimensions(Sampler):
    name = "only_3d"

    def _sample(self, n, dim, trials, generator):
        raise ValueError("only_3d samples dim 3 only")


def test_a_layout_that_cannot_draw_the_square_gets_a_note():
    picture = pictures.pixel_coverage(0, {"only_3d": _OnlyThreeDimensions(),
                                          "jittered": sb.samplers.get("jittered")}, trials=4)
    broken, fine = picture["panels"]
    assert broken["n"] is None and broken["note"].startswith("not shown: ValueError")
    assert fine["n"] == 256 and fine["note"] is None


def test_report_renders_one_panel_per_layout(stored):
    _, out = stored
    text = (out / "report.md").read_text()
    section = text[text.index("## Dots into pixels"):]
    for label in ("independent", "grid3", "sobol"):
        assert f"| {label} |" in section
    assert "grid3: n = 252, the admissible count nearest to 256" in section
    assert (out / "plots" / plots.PIXELS_PNG).stat().st_size > 0


def test_report_of_an_old_directory_omits_the_picture(stored, tmp_path):
    _, out = stored
    old = _copy(out, tmp_path / "old")
    (old / "plots").mkdir()
    (old / "plots" / plots.PIXELS_PNG).write_bytes(b"stale")
    text = markdown.write_report(old).read_text()
    assert "Dots into pixels" not in text and plots.PIXELS_PNG not in text
    assert not (old / "plots" / plots.PIXELS_PNG).exists()
    assert (old / "plots" / "variance_product_exp.png").exists()


def _imports(path: Path) -> set[str]:
    """Absolute module names imported by one file of the package."""
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            base = base[:len(base) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            names.add(module)
            names |= {f"{module}.{alias.name}" for alias in node.names}
    return names


def test_report_modules_import_nothing_that_samples():
    sampling = ("torch", "stratbench.samplers", "stratbench.engine", "stratbench.integrands",
                "stratbench.warps", "stratbench.experiment.pictures", "stratbench.experiment.run")
    for path in sorted((PACKAGE / "report").glob("*.py")):
        bad = sorted(name for name in _imports(path)
                     if any(name == s or name.startswith(s + ".") for s in sampling))
        assert not bad, f"{path.name} imports {bad}"


# --------------------------------------------------------------------------- plot style

def test_no_pyplot_anywhere_in_the_package():
    global_state = re.compile(r"matplotlib\.pyplot|from matplotlib import pyplot|matplotlib\.use\(")
    for path in PACKAGE.rglob("*.py"):
        assert not global_state.search(path.read_text(encoding="utf-8")), path


def _check_layout(fig) -> None:
    """The figure legend overlaps no axes; no axes has a legend of its own; every title and
    axis label lies inside the figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    whole = fig.bbox
    axes = [ax for ax in fig.axes if ax.get_visible()]
    for legend in fig.legends:
        box = legend.get_window_extent(renderer)
        for ax in axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), "legend covers a panel"
        assert whole.x0 <= box.x0 and box.x1 <= whole.x1 and whole.y0 <= box.y0
    for ax in axes:
        assert ax.get_legend() is None
        for text in (ax.title, ax.xaxis.label, ax.yaxis.label):
            if text.get_text():
                box = text.get_window_extent(renderer)
                assert (whole.x0 - 0.5 <= box.x0 and box.x1 <= whole.x1 + 0.5
                        and whole.y0 - 0.5 <= box.y0 and box.y1 <= whole.y1 + 0.5), \
                    f"clipped: {text.get_text()!r}"


def test_figures_keep_legends_off_the_data_and_titles_inside(stored):
    run, out = stored
    long = "a_label_long_enough_to_overflow_a_panel_title_of_three_and_a_half_inches"
    cells = pd.concat([run.cells, run.cells.assign(dim=4)], ignore_index=True)
    cells["integrand_label"] = long
    fits = run.fits.assign(integrand_label=long)
    _check_layout(plots.variance_figure(cells, fits, long))
    _check_layout(plots.speed_figure(cells, long))
    _check_layout(plots.pixels_figure(store.read_pixels(out)))


def test_a_line_keeps_its_colour_in_every_panel(stored):
    run, _ = stored
    cells = pd.concat([run.cells, run.cells.assign(dim=4)], ignore_index=True)
    fig = plots.variance_figure(cells, run.fits, "product_exp")
    colours = [{label: handle.lines[0].get_color()
                for handle, label in zip(*ax.get_legend_handles_labels())} for ax in fig.axes]
    assert colours[0] and colours[0] == colours[1]


def test_bench_error_figure_in_the_same_style():
    rows = [{"sampler": s, "dim": d, "n": n, "seconds_per_trial": n * k * 1e-8,
             "rmse": n ** -1.0 / k, "exact": 2.0, "integrand": "product_exp"}
            for s, k in (("independent", 1.0), ("jittered", 2.0)) for d in (2, 4)
            for n in (16, 64, 256)]
    _check_layout(efficiency._figure(pd.DataFrame(rows), 1e-3))


# -------------------------------------------------------------- bench timing at small n

def test_bench_times_each_point_for_at_least_min_timing_seconds():
    cells = [(layout, 2, [16, 64, 256], 4) for layout in ("independent", "jittered")]
    table = efficiency._sweeps(cells, "product_exp", repeats=2, seed=0, min_seconds=0.01)
    assert len(table) == 2 * 3 and (table["repeats"] == 2).all()
    assert (table["timed_seconds"] >= 0.01).all()
    assert (table["timed_calls"] >= 1).all()
    assert np.allclose(table["efficiency"], 1 / (table["mse"] * table["seconds_per_trial"]))


def test_a_point_shorter_than_min_timing_seconds_is_timed_again():
    f = sb.integrands.get("product_exp", dim=2)
    frame = sb.sweep(f, "jittered", dim=2, ns=[16, 64], trials=4, seed=0,
                     diagnose_tails=False).assign(seconds=0.0)  # as if the call took no time
    out = efficiency._retime(frame, f, "jittered", 2, 4, 0, 0.01)
    assert (out["timed_calls"] >= 2).all() and (out["timed_seconds"] >= 0.01).all()
    np.testing.assert_allclose(out["seconds_per_trial"],
                               out["timed_seconds"] / (out["timed_calls"] * 4))
    np.testing.assert_array_equal(out["mse"], frame["mse"])  # timing leaves the errors alone


# ------------------------------------------------------------ verdicts at one confidence

def test_report_intervals_are_at_the_slope_confidence(stored):
    run, out = stored
    fitted = run.fits[np.isfinite(run.fits["slope"])]
    assert len(fitted) and (fitted["confidence"] == SLOPE_CONFIDENCE).all()
    q = stats.norm.isf((1 - SLOPE_CONFIDENCE) / 2)
    np.testing.assert_allclose(fitted["ci_high"] - fitted["slope"], q * fitted["stderr"],
                               rtol=1e-12)
    text = (out / "report.md").read_text()
    assert "slope ± se [99.99% CI]" in text
    assert "Intervals are 99.99%" in text and "Bonferroni" in text
    slopes = text.split("## Error bars")[0]  # the error-bar section's intervals are 95%
    assert "95%" not in slopes and "## Error bars" in text


# ------------------------------------------------------------------------- log factors

def _cells(variance, ns=(16, 64, 256, 1024, 4096, 16384), log_power=1.0, expected=-3.0,
           relative_se=0.01, kurtosis=None, trials=200) -> pd.DataFrame:
    ns = np.asarray(ns, dtype=float)
    var = np.asarray(variance(ns), dtype=float)
    return pd.DataFrame({
        "integrand": "f", "integrand_label": "f", "dim": 2, "sampler": "sobol",
        "layout_label": "sobol", "warp": "identity", "warp_label": "default",
        "smoothness": "smooth", "additive": False, "n": ns.astype(int), "mean": 1.0,
        "variance": var, "variance_stderr": relative_se * var, "seconds": ns * 1e-7,
        "max_share": 0.02, "trials": trials, "tail_variance": "finite",
        "kurtosis": 3.0 if kurtosis is None else kurtosis,
        "expected_slope": expected, "log_power": log_power})


def test_finite_n_slope_is_the_least_squares_slope_of_the_theory():
    ns = np.array([16, 64, 256, 1024, 4096, 16384], dtype=float)
    for a, b in ((-3.0, 1.0), (-3.0, 3.0), (-2.0, 0.5)):
        x = np.log(ns)
        assert finite_n_slope(a, b, ns) == pytest.approx(np.polyfit(x, a * x + b * np.log(x), 1)[0],
                                                         rel=1e-12)
        assert a < finite_n_slope(a, b, ns)
    assert finite_n_slope(-3.0, 0.0, ns) == -3.0
    assert finite_n_slope(None, 1.0, ns) is None


def test_log_factor_verdict_on_a_synthetic_table():
    exact_theory = report_fits.fit_group(_cells(lambda n: 1e-2 * n**-3.0 * np.log(n)))
    assert exact_theory["ci_low"] > -3.0  # the interval excludes the asymptotic slope ...
    assert exact_theory["slope"] == pytest.approx(exact_theory["finite_n_slope"], abs=1e-9)
    assert exact_theory["verdict"] == LOG_FACTOR_VERDICT  # ... and is not called slower
    no_log = report_fits.fit_group(_cells(lambda n: 1e-2 * n**-3.0 * np.log(n), log_power=0.0))
    assert no_log["verdict"] == "slower"
    too_slow = report_fits.fit_group(_cells(lambda n: 1e-2 * n**-2.0))
    assert too_slow["ci_low"] > too_slow["finite_n_slope"] and too_slow["verdict"] == "slower"
    plain = report_fits.fit_group(_cells(lambda n: 1e-2 * n**-3.0))
    assert plain["verdict"] == "consistent"
    steeper = report_fits.fit_group(_cells(lambda n: 1e-2 * n**-3.5))
    assert steeper["verdict"] == "faster"


@pytest.fixture(scope="module")
def sobol_2d():
    """Scrambled Sobol' on a smooth 2D integrand, N = 16 ... 16384, 200 trials."""
    config = {"name": "sobol2d", "seed": 4, "trials": 200, "dims": [2],
              "ns": {"min": 16, "max": 16384, "count": 6},
              "integrands": [{"name": "genz_oscillatory"}],
              "layouts": [{"name": "sobol"}, {"name": "jittered"}]}
    return sb.run_experiment(config)


def test_scrambled_sobol_in_2d_is_pre_asymptotic_not_slower(sobol_2d):
    cells = sobol_2d.cells[sobol_2d.cells["layout_label"] == "sobol"]
    assert (cells["expected_slope"] == -3.0).all() and (cells["log_power"] == 1.0).all()
    fit = sobol_2d.fits.set_index("layout_label").loc["sobol"]
    assert fit["finite_n_slope"] == pytest.approx(finite_n_slope(-3.0, 1.0, cells["n"]))
    assert -3.0 < fit["ci_low"] <= fit["finite_n_slope"]
    assert fit["verdict"] == LOG_FACTOR_VERDICT


# ------------------------------------------------------------------ heavy-tailed errors

def test_kurtosis_z_is_scipys_kurtosistest():
    rng = np.random.default_rng(0)
    for trials in (20, 200, 2000):
        for x in (rng.standard_normal(trials), rng.standard_t(3, trials)):
            b2 = stats.kurtosis(x, fisher=False)
            assert kurtosis_z(b2, trials) == pytest.approx(stats.kurtosistest(x).statistic,
                                                           rel=1e-10)
    assert math.isnan(kurtosis_z(50.0, 10))


def test_heavy_tailed_errors_warn_on_the_fit():
    cube = lambda n: n**-3.0  # noqa: E731
    light = report_fits.fit_group(_cells(cube, kurtosis=[3.1, 2.9, 3.2, 3.0, 3.3, 2.8]))
    assert not light["heavy_errors"] and light["warning"] is None
    heavy = report_fits.fit_group(_cells(cube, kurtosis=[3.1, 2.9, 3.2, 60.0, 3.3, 2.8]))
    assert heavy["heavy_errors"] and heavy["kurtosis"] == 60.0 and heavy["kurtosis_n"] == 1024
    assert heavy["warning"] == "heavy-tailed errors (kurtosis 60 at N = 1024)"
    assert heavy["verdict"] == "consistent"  # a warning, not a different verdict
    few = report_fits.fit_group(_cells(cube, kurtosis=60.0, trials=10))
    assert not few["heavy_errors"]


def test_linear_scrambles_get_the_warning_and_jittered_does_not(sobol_2d):
    fits = sobol_2d.fits.set_index("layout_label")
    assert fits.loc["sobol", "heavy_errors"]
    assert fits.loc["sobol", "warning"].startswith("heavy-tailed errors (kurtosis ")
    assert not fits.loc["jittered", "heavy_errors"]


def test_report_states_the_heavy_tail_rule_once_and_marks_fits(stored):
    run, out = stored
    text = (out / "report.md").read_text()
    assert text.count(report_fits.HEAVY_ERRORS_RULE) == 1
    rows = markdown._slope_rows(run.fits.assign(heavy_errors=True))
    assert rows["verdict"].str.endswith(markdown.HEAVY_MARK).all()


# --------------------------------------------------------------- one table writer

def test_frame_tables_go_through_the_one_writer(monkeypatch):
    table = pd.DataFrame({"case": ["a|b"], "value": [0.000123456], "n": [np.int64(4096)],
                          "ok": [np.bool_(True)]})
    assert frame_table(table, headers=["case", "value", "n", "ok"]).splitlines() == [
        "| case | value | n | ok |", "|---|---|---|---|", "| a\\|b | 1.23e-04 | 4096 | yes |"]
    with pytest.raises(StratbenchValueError, match="headers"):
        frame_table(table, headers=["one"])
    calls = []
    writer = core_tables.markdown_table
    monkeypatch.setattr(sys.modules["stratbench.report.formatting"], "markdown_table",
                        lambda header, rows: calls.append(header) or writer(header, rows))
    frame_table(table)
    assert calls == [["case", "value", "n", "ok"]]


def test_no_other_module_writes_a_markdown_table_by_hand():
    for path in PACKAGE.rglob("*.py"):
        if path.relative_to(PACKAGE).as_posix() in ("core/markdown_table.py", "report/formatting.py"):
            continue
        text = path.read_text(encoding="utf-8")
        assert "|---" not in text and '"---"' not in text and '"---|"' not in text, path


# ------------------------------------------------------------------------- references

def test_report_references_resolve_inside_the_repository(stored):
    _, out = stored
    text = (out / "report.md").read_text()
    assert markdown.THEORY_DOC in text and "Mitchell" in text and "CGAFaq" in text
    root = Path(__file__).resolve().parents[1]
    assert "theory-table:start" in (root / markdown.THEORY_DOC).read_text(encoding="utf-8")
    for shown in (text, build_report({})):
        assert "THEORY.md" not in shown and "../shared" not in shown
        assert "seed text" not in shown.lower() and "issue" not in shown.lower()


def test_report_sources_name_no_issue_or_seed_text():
    files = [*(PACKAGE / "report").glob("*.py"), PACKAGE / "analysis" / "group_fits.py",
             PACKAGE / "experiment" / "pictures.py", PACKAGE / "bench" / "summary.py",
             PACKAGE / "bench" / "efficiency.py"]
    for path in files:
        text = path.read_text(encoding="utf-8")
        assert "THEORY.md" not in text and "../shared" not in text, path.name
        assert "seed text" not in text.lower() and "issue" not in text.lower(), path.name
